//! Starting the whole station: token, simulator (or real drone), link, the pursuit
//! loop ([`PursuitTask`]) with its telemetry [`Publisher`], HTTP listener
//! (architecture.md "The `pursuit` binary"). Used by `pursuit serve` and by the
//! end-to-end tests, so both run the same code.
//!
//! With the simulator (the default) it is spawned in-process on 127.0.0.1 with
//! OS-assigned ports and the link connects to it over the real wire protocol —
//! there is no shortcut around the wire (issue 3).

use std::net::{IpAddr, Ipv4Addr, SocketAddr, UdpSocket};
use std::sync::Arc;

use pursuit_drone::link::{Link, LinkConfig};
use pursuit_drone::sim::{SimConfig, SimHandle, SimPorts};
use tokio::sync::oneshot;
use tokio::task::JoinHandle;

use crate::app::{self, AppSettings, AppState, WebUi};
use crate::auth::{resolve_token, Auth, ResolvedToken};
use crate::channels::{telemetry_channels, AppSide, Publisher};
use crate::config::Config;
use crate::pursuit::task::PursuitTask;
use crate::pursuit::{CoreError, PursuitCore};

/// Why the station could not start.
#[derive(Debug, thiserror::Error)]
pub enum LaunchError {
    /// No usable access token.
    #[error(transparent)]
    Auth(#[from] crate::auth::AuthError),
    /// The in-process simulator did not start.
    #[error("simulator: {0}")]
    Sim(#[from] pursuit_drone::sim::SimError),
    /// The link did not start.
    #[error("drone link: {0}")]
    Link(#[from] pursuit_drone::link::LinkError),
    /// The pursuit loop could not be built (e.g. the detector's data files are missing).
    #[error("pursuit loop: {0}")]
    Core(#[from] CoreError),
    /// The email trigger's configuration is unusable (gcs.md §3).
    #[error(transparent)]
    Mail(#[from] crate::mail::MailError),
    /// The HTTP listener could not be bound.
    #[error("cannot listen on {addr}: {err}")]
    Listen {
        /// The address asked for.
        addr: SocketAddr,
        /// The OS error.
        err: std::io::Error,
    },
}

/// A running station.
pub struct Running {
    /// The address the HTTP server listens on (with the real port when 0 was asked).
    pub local_addr: SocketAddr,
    /// The access token in use and where it came from.
    pub token: ResolvedToken,
    /// The simulator's address and ports, when it runs in-process.
    pub sim: Option<(IpAddr, SimPorts)>,
    server: JoinHandle<std::io::Result<()>>,
    stop_server: oneshot::Sender<()>,
    publisher: Publisher,
    pursuit: PursuitTask,
    sim_handle: Option<SimHandle>,
    mail: Option<crate::mail::MailHandle>,
}

/// Starts everything `cfg` asks for; `token` is `--token` / `PURSUIT_TOKEN`.
pub async fn launch(cfg: Config, token: Option<String>) -> Result<Running, LaunchError> {
    let token = resolve_token(token, &cfg.server.data_dir)?;
    let core = PursuitCore::new(cfg.pursuit.clone())?;
    let (sim_handle, link_cfg) = drone_side(&cfg).await?;
    let sim = sim_handle.as_ref().map(|s| (s.addr(), s.ports()));
    let link = Link::connect(link_cfg).await?;
    let frames = link.frames();
    let mut task_cfg = cfg.task;
    if cfg.sim.enabled {
        // The loop clock runs on the in-process simulator's time scale.
        task_cfg.time_scale = cfg.sim.time_scale;
    }
    let (pursuit, loop_side) = PursuitTask::spawn(link, core, task_cfg, cfg.station.command_queue);
    let stale_ms = cfg.pursuit.flight.failsafe.navdata_stale_ms;
    let (telemetry_out, telemetry, latest) = telemetry_channels();
    let (mail_status, mail_rx) = tokio::sync::watch::channel(crate::mail::MailTelemetry::default());
    let publisher = Publisher::spawn(
        pursuit.link().clone(),
        loop_side.status.clone(),
        telemetry_out,
        cfg.station.telemetry_hz,
        stale_ms,
        mail_rx,
    );
    let app_side = AppSide {
        video: loop_side.video,
        telemetry,
        latest,
        commands: loop_side.commands,
        core: loop_side.core,
        frames,
    };

    let listen = cfg.server.listen;
    let listener = tokio::net::TcpListener::bind(listen)
        .await
        .map_err(|err| LaunchError::Listen { addr: listen, err })?;
    let local_addr = listener
        .local_addr()
        .map_err(|err| LaunchError::Listen { addr: listen, err })?;
    let settings = AppSettings {
        stale_ms,
        trajectory_ms: cfg.station.trajectory_period_ms,
        upload: cfg.server.upload,
        depth: cfg.calibration.clone(),
    };
    let state = AppState::new(
        Arc::new(Auth::new(token.token.clone())),
        app_side.clone(),
        settings,
    );
    let mail = start_mail(&cfg.mail, &cfg.server, &state, app_side, mail_status)?;
    let web = cfg
        .server
        .web_dir
        .clone()
        .map_or(WebUi::Embedded, WebUi::Dir);
    let router = app::router(state, web, &cfg.server);
    let (stop_server, stopped) = oneshot::channel();
    let server = tokio::spawn(async move {
        let service = router.into_make_service_with_connect_info::<SocketAddr>();
        axum::serve(listener, service)
            .with_graceful_shutdown(async move { drop(stopped.await) })
            .await
    });
    Ok(Running {
        local_addr,
        token,
        sim,
        server,
        stop_server,
        publisher,
        pursuit,
        sim_handle,
        mail,
    })
}

/// The email trigger beside the loop when `mail.enabled` (gcs.md §3); a mail target sets the
/// app's target source to `email` with the sender.
fn start_mail(
    mail: &crate::mail::MailConfig,
    server: &crate::config::ServerConfig,
    state: &AppState,
    station: AppSide,
    status: tokio::sync::watch::Sender<crate::mail::MailTelemetry>,
) -> Result<Option<crate::mail::MailHandle>, LaunchError> {
    if !mail.enabled {
        return Ok(None);
    }
    let app = state.clone();
    let hook: crate::mail::SourceHook = Arc::new(move |from| app.set_email_source(from));
    let handle = crate::mail::spawn(
        mail.clone(),
        &server.data_dir,
        station,
        hook,
        server.upload,
        status,
    )?;
    Ok(Some(handle))
}

/// The simulator (when enabled) and the link configuration pointing at the drone.
async fn drone_side(cfg: &Config) -> Result<(Option<SimHandle>, LinkConfig), LaunchError> {
    if !cfg.sim.enabled {
        return Ok((None, cfg.link.clone()));
    }
    let sim_cfg = SimConfig {
        bind: IpAddr::V4(Ipv4Addr::LOCALHOST),
        ports: SimPorts::ANY,
        scenario: cfg.sim.scenario.clone(),
        persons_dir: cfg.sim.persons_dir.clone(),
        time_scale: cfg.sim.time_scale,
        seed: cfg.sim.seed,
        ..SimConfig::default()
    };
    let sim = pursuit_drone::sim::spawn(sim_cfg).await?;
    let p = sim.ports();
    let link = LinkConfig {
        addr: sim.addr(),
        at_port: p.at,
        navdata_port: p.navdata,
        video_port: p.video,
        control_port: p.control,
        ..cfg.link.clone()
    };
    Ok((Some(sim), link))
}

impl Running {
    /// The URLs to open: loopback, plus this machine's LAN address when
    /// listening on all interfaces (gcs.md §5 "print the URL(s) to open").
    pub fn urls(&self) -> Vec<String> {
        let port = self.local_addr.port();
        let url = |ip: IpAddr| match ip {
            IpAddr::V6(v6) => format!("http://[{v6}]:{port}/"),
            IpAddr::V4(v4) => format!("http://{v4}:{port}/"),
        };
        if !self.local_addr.ip().is_unspecified() {
            return vec![url(self.local_addr.ip())];
        }
        let mut urls = vec![url(IpAddr::V4(Ipv4Addr::LOCALHOST))];
        urls.extend(lan_address().map(url));
        urls
    }

    /// Stops the HTTP server, the telemetry, the loop and link, then the simulator.
    pub async fn shutdown(self) {
        if let Some(mail) = self.mail {
            mail.shutdown().await;
        }
        let _ = self.stop_server.send(()); // the server may already be gone
        match self.server.await {
            Ok(Err(e)) => tracing::error!("http server: {e}"),
            Err(e) => tracing::error!("http server task: {e}"),
            Ok(Ok(())) => {}
        }
        self.publisher.shutdown().await;
        self.pursuit.shutdown().await;
        if let Some(sim) = self.sim_handle {
            sim.shutdown().await;
        }
    }
}

/// The address of the interface that would carry traffic to a private
/// network. Connecting a UDP socket sends nothing; it only selects a route.
fn lan_address() -> Option<IpAddr> {
    let socket = UdpSocket::bind((Ipv4Addr::UNSPECIFIED, 0)).ok()?;
    socket.connect((Ipv4Addr::new(10, 255, 255, 255), 9)).ok()?;
    Some(socket.local_addr().ok()?.ip()).filter(|ip| !ip.is_loopback() && !ip.is_unspecified())
}
