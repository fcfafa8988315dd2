//! The built-in AR.Drone 2.0 simulator (drone.md §3): a separate protocol peer
//! with flight dynamics, a simulated clock and a rendered world, speaking the
//! exact wire protocol of §1 over real sockets, so the link (and any existing
//! AR.Drone client) cannot tell it from the real drone.
//!
//! Structure: [`spawn`] binds the five ports and starts one task per port plus
//! a render/encode thread; all share one [`drone::SimDrone`] whose physics
//! advances lazily, in fixed 5 ms steps, to the simulated time of each event.

pub mod clock;
mod config;
pub mod drone;
pub mod dynamics;
mod feed;
pub mod flight;
mod net;
pub mod render;
pub mod settings;
mod shared;
pub mod world;

pub use clock::{ClockMode, SimClock};
pub use config::{ClockSetting, SimConfig, SimError, SimPorts};

use drone::{NavdataMode, SimCounters, SimDrone};
use dynamics::Body;
use flight::{Flight, Phase};
use rand::SeedableRng;
use serde::Serialize;
use shared::Shared;
use std::net::IpAddr;
use std::sync::atomic::Ordering;
use std::sync::Arc;

/// What the simulator knows and the protocol only approximates: the true pose,
/// flight state and clock (for tests and ground truth).
#[derive(Debug, Clone, Serialize)]
pub struct SimSnapshot {
    /// Simulated time, s.
    pub time: f64,
    /// True body state (world frame).
    pub body: Body,
    /// Flight phase.
    pub phase: Phase,
    /// Navdata ctrl_state (major, minor).
    pub ctrl_state: (u16, u16),
    /// Emergency (motors cut).
    pub emergency: bool,
    /// Lost-communication hover.
    pub lost_com: bool,
    /// Battery, %.
    pub battery_pct: f64,
    /// Navdata mode.
    pub navdata_mode: NavdataMode,
    /// Last navdata sequence number sent.
    pub navdata_sequence: u32,
    /// Latest video frame number.
    pub frame_number: u32,
    /// Receive counters.
    pub counters: SimCounters,
}

/// A running simulator.
pub struct SimHandle {
    shared: Arc<Shared>,
    addr: IpAddr,
    ports: SimPorts,
    tasks: Vec<tokio::task::JoinHandle<()>>,
    feed: Option<std::thread::JoinHandle<()>>,
}

/// Bind the ports and start the simulator.
pub async fn spawn(cfg: SimConfig) -> Result<SimHandle, SimError> {
    let clock = SimClock::new(match cfg.clock {
        ClockSetting::Scaled => ClockMode::Scaled(checked_scale(cfg.time_scale)?),
        ClockSetting::Manual => ClockMode::Manual,
    });
    let ip = cfg.bind;
    let p = cfg.ports;
    let at = net::bind_udp(ip, p.at, "AT (UDP)").await?;
    let nav = net::bind_udp(ip, p.navdata, "navdata (UDP)").await?;
    let video = net::bind_tcp(ip, p.video, "video (TCP)").await?;
    let control = net::bind_tcp(ip, p.control, "control (TCP)").await?;
    let ftp = net::bind_tcp(ip, p.ftp, "FTP (TCP)").await?;
    let port_of = |a: std::io::Result<std::net::SocketAddr>| a.map(|a| a.port()).unwrap_or(0);
    let ports = SimPorts {
        at: port_of(at.local_addr()),
        navdata: port_of(nav.local_addr()),
        video: port_of(video.local_addr()),
        control: port_of(control.local_addr()),
        ftp: port_of(ftp.local_addr()),
    };
    let scenario = match &cfg.scenario {
        Some(path) => world::Scenario::load(path).map_err(|e| SimError::Scene(e.to_string()))?,
        None => world::Scenario::default_scene(),
    };
    let renderer = render::Renderer::new(&scenario, cfg.persons_dir.as_deref())
        .map_err(|e| SimError::Scene(e.to_string()))?;
    let flight = initial_flight(&cfg, &scenario.drone);
    let shared = Shared::new(clock.clone(), SimDrone::new(flight, clock.now()));
    let feed = feed::spawn(shared.clone(), cfg.video, renderer)?;
    let tasks = vec![
        tokio::spawn(net::at::serve(at, shared.clone())),
        tokio::spawn(net::navdata::serve(nav, shared.clone())),
        tokio::spawn(net::video::serve(video, shared.clone())),
        tokio::spawn(net::control::serve(control, shared.clone())),
        tokio::spawn(net::ftp::serve(ftp, shared.clone())),
    ];
    tracing::info!(%ip, ?ports, "simulated AR.Drone 2.0 up");
    Ok(SimHandle {
        shared,
        addr: ip,
        ports,
        tasks,
        feed: Some(feed),
    })
}

fn checked_scale(s: f64) -> Result<f64, SimError> {
    if s.is_finite() && s > 0.0 && s <= 1000.0 {
        Ok(s)
    } else {
        Err(SimError::Config(format!(
            "time_scale must be in (0, 1000], got {s}"
        )))
    }
}

fn initial_flight(cfg: &SimConfig, s: &world::scenario::DroneStart) -> Flight {
    let body = Body {
        x: s.x,
        y: s.y,
        z: s.z.max(0.0),
        yaw: dynamics::wrap_pi(s.yaw_deg.to_radians()),
        ..Body::default()
    };
    Flight::new(
        cfg.flight,
        body,
        rand_chacha::ChaCha8Rng::seed_from_u64(cfg.seed),
    )
}

impl SimHandle {
    /// The bound ports (OS-assigned ones resolved).
    pub fn ports(&self) -> SimPorts {
        self.ports
    }

    /// The bound address.
    pub fn addr(&self) -> IpAddr {
        self.addr
    }

    /// The simulated clock.
    pub fn clock(&self) -> &SimClock {
        &self.shared.clock
    }

    /// Advance a manual clock by `dt` simulated seconds (in-process stepping).
    pub fn step(&self, dt: f64) {
        self.shared.clock.advance(dt);
        drop(self.shared.drone());
    }

    /// True state now.
    pub fn snapshot(&self) -> SimSnapshot {
        let d = self.shared.drone();
        let f = &d.flight;
        SimSnapshot {
            time: d.time(),
            body: f.body,
            phase: f.phase,
            ctrl_state: f.ctrl_state(),
            emergency: f.emergency,
            lost_com: f.lost_com,
            battery_pct: f.battery_pct,
            navdata_mode: d.mode,
            navdata_sequence: d.sequence(),
            frame_number: d.frame_index,
            counters: d.counters,
        }
    }

    /// Stop every task and the render thread, and close the ports.
    pub async fn shutdown(mut self) {
        self.stop_all();
        for t in self.tasks.drain(..) {
            let _ = t.await;
        }
        if let Some(feed) = self.feed.take() {
            let _ = tokio::task::spawn_blocking(move || feed.join()).await;
        }
    }

    fn stop_all(&self) {
        self.shared.stop.store(true, Ordering::SeqCst);
        let _ = self.shared.shutdown.send(true);
    }
}

impl Drop for SimHandle {
    fn drop(&mut self) {
        self.stop_all();
        for t in &self.tasks {
            t.abort();
        }
    }
}
