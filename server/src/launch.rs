//! Starting the whole station: token, simulator (or real drone), link, the pursuit
//! loop ([`PursuitTask`]) with its telemetry [`Publisher`], HTTP listener
//! (architecture.md "The `pursuit` binary"). Used by `pursuit serve` and by the
//! end-to-end tests, so both run the same code.
//!
//! With the simulator (the default) it is spawned in-process on 127.0.0.1 with
//! OS-assigned ports and the link connects to it over the real wire protocol —
//! there is no shortcut around the wire.
//!
//! Stopping (gcs.md §5): open streams are told to end, a flying drone gets the configured
//! order (land by default) on the priority path and the station waits until navdata shows it
//! landing or landed (or `confirm_ms`), then the HTTP server drains for `drain_ms` and the loop,
//! link and simulator stop. With the defaults a stop takes at most ≈ 2.5 s whatever the
//! clients do.

use std::net::{IpAddr, Ipv4Addr, SocketAddr, UdpSocket};
use std::sync::Arc;
use std::time::{Duration, Instant};

use pursuit_drone::command::{Command, FlightAction};
use pursuit_drone::link::LinkCommand;
use pursuit_drone::link::{Link, LinkConfig};
use pursuit_drone::sim::{SimConfig, SimHandle, SimPorts};
use tokio::sync::watch;
use tokio::task::JoinHandle;

use crate::app::{self, AppSettings, AppState, WebUi};
use crate::auth::{resolve_token, Auth, ResolvedToken};
use crate::channels::{telemetry_channels, AppSide, Publisher};
use crate::config::{Config, ShutdownConfig, WhenFlying};
use crate::pursuit::priority::PrioritySlot;
use crate::pursuit::record::FrameRecord;
use crate::pursuit::task::PursuitTask;
use crate::pursuit::{CoreError, PursuitCore};
use crate::recorder::Recorder;
use crate::sim_place::SimPlacer;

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
    /// TLS could not be set up.
    #[error("TLS: {0}")]
    Tls(#[from] crate::tls::TlsError),
    /// The recorder thread did not start.
    #[error("recorder: {0}")]
    Recorder(std::io::Error),
    /// The HTTP listener could not be bound.
    #[error("cannot listen on {addr}: {err}")]
    Listen {
        /// The address asked for.
        addr: SocketAddr,
        /// The OS error.
        err: std::io::Error,
    },
}

/// The certificate of a station serving HTTPS.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Certificate {
    /// Its PEM file.
    pub path: std::path::PathBuf,
    /// Generated at this start (browsers will ask to trust it once).
    pub generated: bool,
}

/// A running station.
pub struct Running {
    /// The address the HTTP server listens on (with the real port when 0 was asked).
    pub local_addr: SocketAddr,
    /// The access token in use and where it came from.
    pub token: ResolvedToken,
    /// The simulator's address and ports, when it runs in-process.
    pub sim: Option<(IpAddr, SimPorts)>,
    /// The TLS certificate, when serving HTTPS.
    pub certificate: Option<Certificate>,
    server: JoinHandle<std::io::Result<()>>,
    stop: watch::Sender<bool>,
    priority: PrioritySlot,
    shutdown_cfg: ShutdownConfig,
    publisher: Publisher,
    pursuit: PursuitTask,
    recorder: Recorder,
    sim_handle: Option<SimHandle>,
    mail: Option<crate::mail::MailHandle>,
}

/// Starts everything `cfg` asks for; `token` is `--token` / `PURSUIT_TOKEN`.
pub async fn launch(cfg: Config, token: Option<String>) -> Result<Running, LaunchError> {
    launch_recorded(cfg, token, None).await
}

/// [`launch`], also sending the loop's [`FrameRecord`] of every processed frame to `records`
/// (end-to-end tests score the station against the simulator's truth, as missions do).
pub async fn launch_recorded(
    cfg: Config,
    token: Option<String>,
    records: Option<tokio::sync::mpsc::UnboundedSender<FrameRecord>>,
) -> Result<Running, LaunchError> {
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
    let recorder = spawn_recorder(&cfg)?;
    let (pursuit, loop_side) = PursuitTask::spawn_with(
        link,
        core,
        task_cfg,
        cfg.station.command_queue,
        records,
        Some(recorder.handle()),
    );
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
    let priority = loop_side.priority.clone();
    let app_side = AppSide {
        video: loop_side.video,
        telemetry,
        latest,
        commands: loop_side.commands,
        priority: loop_side.priority,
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
    let tls = if cfg.server.tls.enabled {
        let names: Vec<IpAddr> = [IpAddr::V4(Ipv4Addr::LOCALHOST), local_addr.ip()]
            .into_iter()
            .chain(lan_address())
            .filter(|ip| !ip.is_unspecified())
            .collect();
        Some(crate::tls::setup(
            &cfg.server.tls,
            &cfg.server.data_dir,
            &names,
        )?)
    } else {
        None
    };
    let certificate = tls.as_ref().map(|t| Certificate {
        path: t.cert_path.clone(),
        generated: t.generated,
    });
    let settings = AppSettings {
        stale_ms,
        trajectory_ms: cfg.station.trajectory_period_ms,
        upload: cfg.server.upload,
        depth: cfg.calibration.clone(),
        tls: tls.is_some(),
        ws_messages_per_s: cfg.server.ws_messages_per_s,
        map_max_px: cfg.server.map_max_px,
    };
    let placer = sim_handle
        .as_ref()
        .filter(|_| cfg.sim.place_target)
        .map(|s| {
            SimPlacer::new(s.world_control(), cfg.sim.lookalikes, cfg.sim.seed)
                .keeping(cfg.sim.keep_photos.then(|| kept_photos_dir(&cfg)))
        });
    let auth = Auth::with_policy(token.token.clone(), cfg.server.sessions.policy());
    let (stop, stopped) = watch::channel(false);
    let state = AppState::new(
        Arc::new(auth),
        app_side,
        settings,
        &cfg.server,
        stopped.clone(),
    )
    .with_recordings(recorder.handle())
    .with_sim(placer);
    let mail = start_mail(&cfg.mail, &cfg.server, &state, mail_status)?;
    let web = cfg
        .server
        .web_dir
        .clone()
        .map_or(WebUi::Embedded, WebUi::Dir);
    let router = app::router(state, web, &cfg.server);
    let listening = crate::http::Listening {
        listener,
        limits: cfg.server.limits,
        tls: tls.map(|t| t.acceptor),
        drain: Duration::from_millis(cfg.server.shutdown.drain_ms),
    };
    let server = tokio::spawn(crate::http::serve(listening, router, stopped));
    Ok(Running {
        local_addr,
        token,
        sim,
        certificate,
        server,
        stop,
        priority,
        shutdown_cfg: cfg.server.shutdown,
        publisher,
        pursuit,
        recorder,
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
    status: tokio::sync::watch::Sender<crate::mail::MailTelemetry>,
) -> Result<Option<crate::mail::MailHandle>, LaunchError> {
    if !mail.enabled {
        return Ok(None);
    }
    let handle = crate::mail::spawn(mail.clone(), &server.data_dir, state.clone(), status)?;
    Ok(Some(handle))
}

/// The recorder thread under `[recordings] dir` (gcs.md §4), with the effective config.
fn spawn_recorder(cfg: &Config) -> Result<Recorder, LaunchError> {
    let root = cfg.recordings.dir_in(&cfg.server.data_dir);
    let config_json = serde_json::to_vec_pretty(cfg).unwrap_or_default();
    let drone = if cfg.sim.enabled {
        "sim".to_owned()
    } else {
        cfg.link.addr.to_string()
    };
    Recorder::spawn(&cfg.recordings, root, config_json, drone).map_err(LaunchError::Recorder)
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
        given_dir: cfg.sim.keep_photos.then(|| kept_photos_dir(cfg)),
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

/// Where placed photos are kept (`sim.keep_photos`).
fn kept_photos_dir(cfg: &Config) -> std::path::PathBuf {
    cfg.server.data_dir.join("sim-people")
}

impl Running {
    /// The URLs to open: loopback, plus this machine's LAN address when
    /// listening on all interfaces (gcs.md §5 "print the URL(s) to open").
    pub fn urls(&self) -> Vec<String> {
        let port = self.local_addr.port();
        let scheme = if self.certificate.is_some() {
            "https"
        } else {
            "http"
        };
        let url = |ip: IpAddr| match ip {
            IpAddr::V6(v6) => format!("{scheme}://[{v6}]:{port}/"),
            IpAddr::V4(v4) => format!("{scheme}://{v4}:{port}/"),
        };
        if !self.local_addr.ip().is_unspecified() {
            return vec![url(self.local_addr.ip())];
        }
        let mut urls = vec![url(IpAddr::V4(Ipv4Addr::LOCALHOST))];
        urls.extend(lan_address().map(url));
        urls
    }

    /// The in-process simulator's true state (tests compare the UI's effect with it).
    pub fn sim_snapshot(&self) -> Option<pursuit_drone::sim::SimSnapshot> {
        self.sim_handle.as_ref().map(SimHandle::snapshot)
    }

    /// The in-process simulator, when it runs (tests read its ground truth).
    pub fn sim_handle(&self) -> Option<&SimHandle> {
        self.sim_handle.as_ref()
    }

    /// Lands (or hovers) a flying drone, stops the HTTP server (streams end, requests drain),
    /// the telemetry, the loop and link, then the simulator.
    pub async fn shutdown(self) {
        self.stop.send_replace(true);
        self.secure_the_drone().await;
        if let Some(mail) = self.mail {
            mail.shutdown().await;
        }
        match self.server.await {
            Ok(Err(e)) => tracing::error!("http server: {e}"),
            Err(e) => tracing::error!("http server task: {e}"),
            Ok(Ok(())) => {}
        }
        self.publisher.shutdown().await;
        self.pursuit.shutdown().await;
        // The loop is gone: the recorder closes every open file (gcs.md §4).
        let recorder = self.recorder;
        if tokio::task::spawn_blocking(move || recorder.finish())
            .await
            .is_err()
        {
            tracing::error!("recorder did not finish");
        }
        if let Some(sim) = self.sim_handle {
            sim.shutdown().await;
        }
    }
}

impl Running {
    /// When the drone flies: the configured order, then wait for navdata to show it landing
    /// (for land) or `confirm_ms`.
    async fn secure_the_drone(&self) {
        let link = self.pursuit.link();
        if !airborne(link) {
            return;
        }
        let cfg = self.shutdown_cfg;
        let deadline = Instant::now() + Duration::from_millis(cfg.confirm_ms);
        match cfg.when_flying {
            WhenFlying::Land => {
                tracing::warn!("stopping while flying: landing the drone");
                self.priority.raise(Command::flight(FlightAction::LandNow));
                // The loop may already be busy or gone: tell the link directly as well.
                link.send(LinkCommand::Land);
                while airborne(link) && Instant::now() < deadline {
                    tokio::time::sleep(Duration::from_millis(20)).await;
                }
                if airborne(link) {
                    tracing::error!("the drone did not confirm the landing in time");
                }
            }
            WhenFlying::Hover => {
                tracing::warn!("stopping while flying: the drone is left hovering");
                link.send(LinkCommand::Hover);
                tokio::time::sleep(Duration::from_millis(cfg.confirm_ms.min(200))).await;
            }
        }
    }
}

/// Whether navdata shows the drone flying and not (yet) landing.
fn airborne(link: &pursuit_drone::link::Link) -> bool {
    use pursuit_drone::protocol::navdata::ControlState;
    let nav = link.navdata().borrow().clone();
    nav.is_some_and(|n| {
        let major = n.demo().and_then(|d| d.ctrl_state.major_state());
        n.state.flying() && !matches!(major, Some(ControlState::Landing | ControlState::Landed))
    })
}

/// The address of the interface that would carry traffic to a private
/// network. Connecting a UDP socket sends nothing; it only selects a route.
fn lan_address() -> Option<IpAddr> {
    let socket = UdpSocket::bind((Ipv4Addr::UNSPECIFIED, 0)).ok()?;
    socket.connect((Ipv4Addr::new(10, 255, 255, 255), 9)).ok()?;
    Some(socket.local_addr().ok()?.ip()).filter(|ip| !ip.is_loopback() && !ip.is_unspecified())
}
