//! One mission run: simulator + link + loop task, on the simulated clock (see the module doc
//! of [`super`]).
//!
//! The run lasts `duration_s` of *simulated* time from arming; the loop task runs on the
//! simulator's clock too (`TaskConfig::time_scale`), so at `--time-scale 0.25` the same
//! flight takes four times the wall time and the loop processes more of its frames.

use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::time::Duration;

use pursuit_drone::command::{Command, Recording, Waypoint};
use pursuit_drone::link::{Link, LinkConfig, LinkError};
use pursuit_drone::sim::world::{Scenario, WorldError};
use pursuit_drone::sim::{self, SimConfig, SimError, SimHandle, SimPorts, TruthRecord};
use tokio::sync::{mpsc, watch};

use super::calibration::{self, CalibrationError};
use super::report::{FrameCounts, MissionReport};
use super::score::{self, Sample, ScoreContext};
use super::{MissionConfig, MissionMode};
use crate::bench::latency::{self, AtRelay};
use pursuit_server::pursuit::record::FrameRecord;
use pursuit_server::pursuit::task::{PursuitTask, TaskConfig};
use pursuit_server::pursuit::{CoreError, PursuitConfig, PursuitCore};
use pursuit_server::recorder::{Recorder, RecordingsConfig};
use pursuit_vision::acquire::xywh;

/// Wall time between progress reports while waiting for frames.
const POLL: Duration = Duration::from_millis(200);
/// Frame height of the stream, px (drone.md §1.3).
const FRAME_H: f64 = 360.0;

/// What to run.
#[derive(Debug, Clone, PartialEq)]
pub struct MissionOptions {
    /// Scenario file (TOML, drone/scenarios/README.md).
    pub scenario: PathBuf,
    /// Simulated seconds to run (default: the scenario's `duration_s`).
    pub duration_s: Option<f64>,
    /// Simulated seconds per wall second (below 1 on a slow machine; default: the
    /// scenario's `time_scale`).
    pub time_scale: Option<f64>,
    /// The mode (default: [`MissionMode::infer`]).
    pub mode: Option<MissionMode>,
    /// People photos laid out like `shared/data/persons/ccp` (generated looks without).
    pub persons_dir: Option<PathBuf>,
    /// Tunables.
    pub config: MissionConfig,
    /// Write one JSON line per processed frame here (what the loop did next to the truth).
    pub trace: Option<PathBuf>,
    /// Record video and blackbox into this folder with the station's recorder, from the
    /// start (what recording costs the loop: `pursuit bench latency --record`).
    pub record: Option<PathBuf>,
    /// Keep a viewer on the loop's video, as the station's MJPEG stream does: the loop then
    /// draws and encodes every frame (headless missions skip that).
    pub viewer: bool,
    /// Put this photo of `persons_dir` on the scenario's target
    /// ([`super::target_photo::set_target_photo`]).
    pub target_photo: Option<String>,
}

impl MissionOptions {
    /// The resolved time scale (set by [`run`]).
    fn scale(&self) -> f64 {
        self.time_scale.unwrap_or(1.0)
    }
}

/// Why a mission could not run.
#[derive(Debug, thiserror::Error)]
pub enum MissionError {
    /// A bad option value.
    #[error("{0}")]
    Option(String),
    /// The scenario could not be loaded or its world built.
    #[error(transparent)]
    World(#[from] WorldError),
    /// The scenario has no target person.
    #[error("the scenario has no person with role = \"target\"")]
    NoTarget,
    /// The simulator could not start.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The link or the AT relay could not start.
    #[error(transparent)]
    Link(#[from] LinkError),
    /// A local socket failed.
    #[error("socket: {0}")]
    Io(#[from] std::io::Error),
    /// The pursuit core refused the photo or could not be built.
    #[error(transparent)]
    Core(#[from] CoreError),
    /// The recorder of `--record` could not start.
    #[error("recorder: {0}")]
    Record(std::io::Error),
    /// The calibration mission failed.
    #[error(transparent)]
    Calibration(#[from] CalibrationError),
    /// The loop stopped before the end of the mission.
    #[error("the pursuit loop stopped after {0:.1} s of the mission")]
    LoopStopped(f64),
}

/// Runs the mission; `progress(done_s, total_s)` is called with simulated seconds.
pub async fn run(
    opts: &MissionOptions,
    mut progress: impl FnMut(f64, f64),
) -> Result<MissionReport, MissionError> {
    let mut scenario = Scenario::load(&opts.scenario)?;
    if let Some(id) = &opts.target_photo {
        super::target_photo::set_target_photo(&mut scenario, opts.persons_dir.as_deref(), id)?;
    }
    let scale = opts.time_scale.unwrap_or(scenario.time_scale);
    if !(scale.is_finite() && scale > 0.0 && scale <= 1000.0) {
        return Err(MissionError::Option(format!(
            "--time-scale must be in (0, 1000], got {scale}"
        )));
    }
    let opts = &MissionOptions {
        time_scale: Some(scale),
        ..opts.clone()
    };
    let mode = opts.mode.unwrap_or_else(|| MissionMode::infer(&scenario));
    let duration_s = opts
        .duration_s
        .or(scenario.duration_s)
        .unwrap_or(opts.config.default_duration_s);
    if !(duration_s.is_finite() && duration_s > 0.0) {
        return Err(MissionError::Option(format!(
            "--duration must be a positive number of seconds, got {duration_s}"
        )));
    }
    if mode == MissionMode::Calibration {
        return calibrate(opts, scenario, &mut progress).await;
    }
    pursue(opts, scenario, mode, duration_s, &mut progress).await
}

async fn calibrate(
    opts: &MissionOptions,
    scenario: Scenario,
    progress: &mut impl FnMut(f64, f64),
) -> Result<MissionReport, MissionError> {
    let persons = opts.persons_dir.clone();
    let cfg = opts.config.calibration.clone();
    let (tx, mut rx) = mpsc::unbounded_channel();
    let name = scenario.name.clone();
    let steps = scenario.calibration.as_ref().map_or(0, |c| c.flight.steps) + 1;
    let flight_s = scenario
        .calibration
        .as_ref()
        .map_or(0.0, |c| c.flight.duration_s());
    let work = tokio::task::spawn_blocking(move || {
        calibration::run(&scenario, persons.as_deref(), &cfg, |i| {
            let _ = tx.send(i);
        })
    });
    while let Some(i) = rx.recv().await {
        progress(f64::from(i), f64::from(steps));
    }
    let result = work
        .await
        .map_err(|e| MissionError::Option(format!("calibration thread failed: {e}")))??;
    Ok(MissionReport {
        scenario: name,
        mode: MissionMode::Calibration,
        duration_s: flight_s,
        time_scale: opts.scale(),
        score: None,
        frames: None,
        latency: None,
        calibration: Some(result),
    })
}

/// The loop's settings for this scenario: the fence is the world square less the margin.
fn pursuit_config(cfg: &MissionConfig, scenario: &Scenario) -> PursuitConfig {
    let mut p = cfg.pursuit.clone();
    let [north, east] = scenario.world.size_m;
    let half = (north.min(east) / 2.0 - cfg.fence_margin_m).max(1.0);
    p.flight.failsafe.fence_half_side_m = Some(half);
    p
}

/// The scenario's patrol as the loop's route.
fn patrol(cfg: &MissionConfig, scenario: &Scenario) -> Vec<Waypoint> {
    let origin = (scenario.drone.x, scenario.drone.y);
    scenario
        .mission
        .patrol
        .iter()
        .map(|&[x, y]| Waypoint {
            x: x - origin.0,
            y: y - origin.1,
            r: cfg.waypoint_radius_m,
        })
        .collect()
}

/// Everything that runs during a pursuit mission.
struct Rig {
    sim: SimHandle,
    relay: AtRelay,
    task: PursuitTask,
    commands: mpsc::Sender<Command>,
    records: mpsc::UnboundedReceiver<FrameRecord>,
    /// The viewer of [`MissionOptions::viewer`].
    _video: Option<watch::Receiver<Option<bytes::Bytes>>>,
    recorder: Option<Recorder>,
}

async fn start(opts: &MissionOptions, scenario: &Scenario) -> Result<Rig, MissionError> {
    if scenario.target_index().is_none() {
        return Err(MissionError::NoTarget);
    }
    let sim = sim::spawn(SimConfig {
        ports: SimPorts::ANY,
        scenario: Some(opts.scenario.clone()),
        persons_dir: opts.persons_dir.clone(),
        // The simulator runs at its config's scale × the scenario's: ask for the quotient so
        // the world runs at exactly `scale` (the loop's clock below uses the same).
        time_scale: opts.scale() / scenario.time_scale,
        seed: scenario.seed,
        ..SimConfig::default()
    })
    .await?;
    let mut core = PursuitCore::new(pursuit_config(&opts.config, scenario))?;
    core.set_target(sim.target_photo().ok_or(MissionError::NoTarget)?)?;
    let p = sim.ports();
    let relay = AtRelay::spawn(SocketAddr::new(sim.addr(), p.at)).await?;
    let link = Link::connect(LinkConfig {
        at_port: relay.port(),
        ..sim.link_config()
    })
    .await?;
    let task_cfg = TaskConfig {
        time_scale: opts.scale(),
        ..opts.config.task
    };
    let recorder = match &opts.record {
        Some(dir) => Some(start_recording(
            dir,
            pursuit_config(&opts.config, scenario),
        )?),
        None => None,
    };
    let (tx, records) = mpsc::unbounded_channel();
    let handle = recorder.as_ref().map(Recorder::handle);
    let (task, ch) = PursuitTask::spawn_with(link, core, task_cfg, 64, Some(tx), handle);
    Ok(Rig {
        sim,
        relay,
        task,
        commands: ch.commands,
        records,
        _video: opts.viewer.then_some(ch.video),
        recorder,
    })
}

/// The station's recorder writing into `dir` (the loop switches it on, see [`pursue`]).
/// Its configuration record is the station's, with the mission's pursuit settings: what
/// `pursuit replay` rebuilds the loop from.
fn start_recording(dir: &Path, pursuit: PursuitConfig) -> Result<Recorder, MissionError> {
    let station = pursuit_server::config::Config {
        pursuit,
        ..pursuit_server::config::Config::default()
    };
    let config_json = serde_json::to_vec(&station).unwrap_or_default();
    let recorder = Recorder::spawn(
        &RecordingsConfig::default(),
        dir.to_path_buf(),
        config_json,
        "sim".into(),
    )
    .map_err(MissionError::Record)?;
    Ok(recorder)
}

async fn pursue(
    opts: &MissionOptions,
    scenario: Scenario,
    mode: MissionMode,
    duration_s: f64,
    progress: &mut impl FnMut(f64, f64),
) -> Result<MissionReport, MissionError> {
    let mut rig = start(opts, &scenario).await?;
    let route = patrol(&opts.config, &scenario);
    let mut orders = Vec::new();
    if opts.record.is_some() {
        // Through the loop, as RECV/RECB are: it starts the blackbox with the target's photo
        // and the journal, so `pursuit replay` can re-run the flight.
        for what in [Recording::Video, Recording::Trajectory] {
            orders.push(Command::Record {
                what,
                on: Some(true),
            });
        }
    }
    if !route.is_empty() {
        orders.push(Command::Waypoints { waypoints: route });
    }
    orders.push(Command::Autopilot {
        armed: true,
        mode: mode.autopilot(),
    });
    for cmd in orders {
        if rig.commands.send(cmd).await.is_err() {
            return Err(MissionError::LoopStopped(0.0));
        }
    }
    let t0 = rig.sim.clock().now();
    let first_frame = rig.sim.snapshot().frame_number;
    let origin = [scenario.drone.x, scenario.drone.y, scenario.drone.z];
    let mut collected = Collected::new(opts.trace.as_deref())?;
    let stopped = loop {
        let done = rig.sim.clock().now() - t0;
        progress(done.min(duration_s), duration_s);
        if done >= duration_s {
            break None;
        }
        match tokio::time::timeout(POLL, rig.records.recv()).await {
            Ok(Some(r)) => collected.add(&rig.sim, r, origin),
            Ok(None) => break Some(done),
            Err(_) => {}
        }
    };
    let rendered = rig.sim.snapshot().frame_number.wrapping_sub(first_frame);
    let Rig {
        sim,
        relay,
        task,
        recorder,
        ..
    } = rig;
    task.shutdown().await;
    if let Some(r) = recorder {
        drop(tokio::task::spawn_blocking(move || r.finish()).await);
    }
    let arrivals = relay.shutdown().await;
    sim.shutdown().await;
    if let Some(done) = stopped {
        return Err(MissionError::LoopStopped(done));
    }
    let pursuit = pursuit_config(&opts.config, &scenario);
    let ctx = ScoreContext {
        cfg: opts.config.scoring,
        fence: pursuit.flight.failsafe,
        focal_px: pursuit.flight.control.focal_px,
        frame_h: FRAME_H,
    };
    Ok(MissionReport {
        scenario: scenario.name.clone(),
        mode,
        duration_s,
        time_scale: opts.scale(),
        score: Some(score::score(&collected.samples, &ctx)),
        frames: Some(FrameCounts {
            rendered,
            processed: collected.records.len(),
            scored: collected.samples.len(),
            without_truth: collected.records.len() - collected.samples.len(),
        }),
        latency: Some(latency::measure(&collected.records, &arrivals)),
        calibration: None,
    })
}

/// The processed frames and their scored samples.
struct Collected {
    records: Vec<FrameRecord>,
    samples: Vec<Sample>,
    trace: Option<std::io::BufWriter<std::fs::File>>,
}

/// One line of `--trace`.
#[derive(serde::Serialize)]
struct TraceLine<'a> {
    frame_number: u32,
    time_s: f64,
    phase: pursuit_drone::autopilot::Phase,
    order: &'static str,
    found: Option<[i32; 4]>,
    locked_on: Option<[i32; 4]>,
    distance_m: Option<f64>,
    drone: [f64; 3],
    target: Option<&'a pursuit_drone::sim::world::PersonTruth>,
}

impl Collected {
    fn new(trace: Option<&std::path::Path>) -> Result<Self, MissionError> {
        let trace = match trace {
            Some(p) => Some(std::io::BufWriter::new(std::fs::File::create(p)?)),
            None => None,
        };
        Ok(Self {
            records: Vec::new(),
            samples: Vec::new(),
            trace,
        })
    }

    fn write_trace(&mut self, r: &FrameRecord) {
        use std::io::Write;
        let (Some(out), Some(s)) = (&mut self.trace, self.samples.last()) else {
            return;
        };
        let line = TraceLine {
            frame_number: r.frame_number,
            time_s: s.time_s,
            phase: r.phase,
            order: pursuit_server::pursuit::status::order_name(&r.order),
            found: s.found.map(xywh),
            locked_on: s.locked_on.map(xywh),
            distance_m: s.distance_m,
            drone: s.drone,
            target: s.target.as_ref(),
        };
        let written = serde_json::to_writer(&mut *out, &line)
            .map_err(std::io::Error::from)
            .and_then(|()| out.write_all(b"\n"));
        if let Err(e) = written {
            tracing::warn!("trace not written: {e}");
            self.trace = None;
        }
    }

    /// Pairs a record with the truth of its frame (the simulator keeps the last ~600).
    fn add(&mut self, sim: &SimHandle, r: FrameRecord, origin: [f64; 3]) {
        if let Some(t) = sim.truth_for(r.frame_number) {
            self.samples.push(sample_of(&r, &t, origin));
            self.write_trace(&r);
        }
        self.records.push(r);
    }
}

/// The scored sample of one processed frame: what the loop did (`r`) next to the truth of
/// that frame (`t`); `origin` is the drone start (map frame origin).
pub fn sample_of(r: &FrameRecord, t: &TruthRecord, origin: [f64; 3]) -> Sample {
    let d = &t.truth.drone;
    Sample {
        time_s: t.time_s,
        found: r.tracked.filter(|k| k.found).map(|k| k.bbox),
        locked_on: r.locked_on,
        distance_m: r.distance_m,
        target: t.truth.target().cloned(),
        drone: [d.x - origin[0], d.y - origin[1], d.z - origin[2]],
    }
}
