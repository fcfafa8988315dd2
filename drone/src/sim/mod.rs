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
pub mod faults;
mod feed;
pub mod flight;
mod net;
pub mod render;
pub mod settings;
mod shared;
mod truth;
pub mod world;
mod world_control;

pub use clock::{ClockMode, SimClock};
pub use config::{ClockSetting, SimConfig, SimError, SimPorts};
pub use faults::FaultLogEntry;
pub use truth::{TruthRecord, TRUTH_RING};
pub use world::scenario::{Fault, FaultState};
pub use world_control::{WorldControl, WorldRequest};

use drone::{NavdataMode, SimCounters, SimDrone};
use dynamics::Body;
use faults::FaultControl;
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
    /// The streamed camera, `video:video_channel` (0 front, 1 bottom).
    pub video_channel: u8,
}

/// A running simulator.
pub struct SimHandle {
    shared: Arc<Shared>,
    scenario: Arc<world::Scenario>,
    photos: Vec<opencv::core::Mat>,
    world: WorldControl,
    addr: IpAddr,
    ports: SimPorts,
    tasks: Vec<tokio::task::JoinHandle<()>>,
    feed: Option<std::thread::JoinHandle<()>>,
}

/// Bind the ports and start the simulator. The clock runs at `cfg.time_scale` × the
/// scenario's `time_scale` (both default to 1, so either one slows or speeds the world).
pub async fn spawn(cfg: SimConfig) -> Result<SimHandle, SimError> {
    let mut scenario = match &cfg.scenario {
        Some(path) => world::Scenario::load(path).map_err(|e| SimError::Scene(e.to_string()))?,
        None => world::Scenario::default_scene(),
    };
    if let (None, Some(dir)) = (&cfg.persons_dir, &cfg.given_dir) {
        world::given::use_kept(&mut scenario, dir);
    }
    if let Some(photo) = &cfg.person_photo {
        scenario.set_target_photo(photo);
    }
    let clock = SimClock::new(match cfg.clock {
        ClockSetting::Scaled => {
            ClockMode::Scaled(checked_scale(cfg.time_scale * scenario.time_scale)?)
        }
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
    let renderer = render::Renderer::new(&scenario, cfg.persons_dir.as_deref())
        .map_err(|e| SimError::Scene(e.to_string()))?;
    let photos = person_photos(&renderer, scenario.people.len())?;
    let flight = initial_flight(&cfg, &scenario);
    // Fault decisions are seeded by both seeds: the same pair replays the same losses.
    let faults = FaultControl::new(
        scenario.faults.clone(),
        cfg.seed ^ scenario.seed.rotate_left(32),
    );
    let drone = SimDrone::new(flight, clock.now()).with_faults(faults);
    let shared = Shared::new(clock.clone(), drone);
    let (requests, inbox) = std::sync::mpsc::channel();
    let feed = feed::spawn(shared.clone(), cfg.video, renderer, inbox)?;
    let scenario = Arc::new(scenario);
    let tasks = vec![
        tokio::spawn(net::at::serve(at, shared.clone())),
        tokio::spawn(net::navdata::serve(nav, shared.clone())),
        tokio::spawn(net::video::serve(video, shared.clone())),
        tokio::spawn(net::control::serve(control, shared.clone())),
        tokio::spawn(net::ftp::serve(ftp, shared.clone())),
    ];
    tracing::info!(%ip, ?ports, scenario = %scenario.name, "simulated AR.Drone 2.0 up");
    Ok(SimHandle {
        shared,
        world: WorldControl::new(requests, scenario.clone()),
        scenario,
        photos,
        addr: ip,
        ports,
        tasks,
        feed: Some(feed),
    })
}

/// Copies of the photos the people were made from (the renderer moves to its thread).
fn person_photos(r: &render::Renderer, n: usize) -> Result<Vec<opencv::core::Mat>, SimError> {
    (0..n)
        .map_while(|i| r.world().person_photo(i))
        .map(|m| {
            opencv::prelude::MatTraitConst::try_clone(m).map_err(|e| SimError::Scene(e.to_string()))
        })
        .collect()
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

/// The landed drone at the scenario's start pose; the battery starts at the lower of
/// the flight config's and the scenario's `faults.battery_pct` (both 100 by default).
fn initial_flight(cfg: &SimConfig, scenario: &world::Scenario) -> Flight {
    let s = &scenario.drone;
    let mut flight_cfg = cfg.flight;
    flight_cfg.battery_start_pct = flight_cfg
        .battery_start_pct
        .min(scenario.faults.battery_pct);
    let body = Body {
        x: s.x,
        y: s.y,
        z: s.z.max(0.0),
        yaw: dynamics::wrap_pi(s.yaw_deg.to_radians()),
        ..Body::default()
    };
    Flight::new(
        flight_cfg,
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

    /// A link configuration for this simulator: its address and bound ports, the rest the
    /// link's defaults, so every client of a simulator reaches the ports it really bound.
    pub fn link_config(&self) -> crate::link::LinkConfig {
        let p = self.ports;
        crate::link::LinkConfig::local(self.addr, p.at, p.navdata, p.video, p.control)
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

    /// The scenario the world was built from (which person is the target, its path, the
    /// fault script, the mission section).
    pub fn scenario(&self) -> &world::Scenario {
        &self.scenario
    }

    /// The world channel: place people from a photo into the running world, or remove them.
    /// Cloneable; it outlives nothing (requests fail once the simulator stopped).
    pub fn world_control(&self) -> WorldControl {
        self.world.clone()
    }

    /// The photo person `index` of the scenario was made from (a generated look for
    /// people without a photo) — what a user would upload as the target photo.
    pub fn person_photo(&self, index: usize) -> Option<&opencv::core::Mat> {
        self.photos.get(index)
    }

    /// The target's photo, if the scenario has a target.
    pub fn target_photo(&self) -> Option<&opencv::core::Mat> {
        self.person_photo(self.scenario.target_index()?)
    }

    /// Ground truth of the frame with PaVE number `frame_number`, while it is among the
    /// last [`TRUTH_RING`] frames sent (front camera only; see [`TruthRecord`]).
    pub fn truth_for(&self, frame_number: u32) -> Option<Arc<TruthRecord>> {
        self.shared.truth.get(frame_number)
    }

    /// Every truth record from now on, one per front-camera frame sent, in frame order.
    pub fn truth_stream(&self) -> tokio::sync::broadcast::Receiver<Arc<TruthRecord>> {
        self.shared.truth.subscribe()
    }

    /// Start `fault` now on the simulated clock, for `duration_s` simulated seconds
    /// (`None` = until [`SimHandle::clear_faults`]). Invalid values are an error and
    /// change nothing.
    pub fn inject(&self, fault: Fault, duration_s: Option<f64>) -> Result<(), SimError> {
        let now = self.shared.clock.now();
        self.shared.drone().inject(fault, now, duration_s)
    }

    /// End every fault injected at run time; the scenario's `[faults]` script goes on.
    pub fn clear_faults(&self) {
        let now = self.shared.clock.now();
        self.shared.drone().clear_faults(now);
    }

    /// The faults in force now (script and injected).
    pub fn fault_state(&self) -> FaultState {
        *self.shared.drone().faults.state()
    }

    /// Every fault start and end so far, with simulated times.
    pub fn fault_log(&self) -> Vec<FaultLogEntry> {
        self.shared.drone().faults.log().to_vec()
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
            video_channel: d.video_channel,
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
        // `send_replace`: stores the value even before any task subscribed.
        self.shared.shutdown.send_replace(true);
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
