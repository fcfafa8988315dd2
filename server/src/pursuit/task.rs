//! The pursuit loop as a task between the link and the app (architecture.md data flow).
//!
//! All the work runs on ONE dedicated OS thread that owns the [`PursuitCore`] (vision never
//! runs on the executor). A small async forwarder turns the link's frame `watch`, the one
//! command `mpsc` and an idle timer into [`Job`]s on one std channel, so the thread sees every
//! input in arrival order: commands are never dropped; frames are latest-wins (a frame that
//! arrives while one is still queued is skipped, so a slow frame never delays the next order);
//! and when no frame arrived for `idle_tick_ms` the pilot still ticks on the navdata, so a
//! video stall cannot silence the failsafes (drone.md §4.7).
//!
//! Every tick sends exactly one order to the link (`Order` → `LinkCommand` 1:1), publishes the
//! annotated frame as JPEG into the video `watch` and the [`PursuitStatus`] into its `watch`.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc as std_mpsc, Arc};
use std::time::{Duration, Instant};

use bytes::Bytes;
use opencv::core::{Mat, Vector};
use opencv::imgcodecs;
use opencv::prelude::*;
use pursuit_drone::autopilot::{Effect, Order, TickOutput};
use pursuit_drone::command::Command;
use pursuit_drone::control::{FlightInputs, Motion};
use pursuit_drone::link::{Frame, Link, LinkCommand};
use pursuit_drone::protocol::navdata::Navdata;
use serde::{Deserialize, Serialize};
use tokio::sync::{mpsc, watch};

use super::core::{Acquirer, PursuitCore, Step};
use super::inputs;
use super::record::FrameRecord;
use super::status::{PursuitStatus, TickView};

/// Settings of the loop task.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct TaskConfig {
    /// Without a frame for this long the pilot ticks on navdata alone (ms; the link repeats
    /// the last order every 30 ms, so this only bounds how late a failsafe can act).
    pub idle_tick_ms: u64,
    /// JPEG quality of the published frames (0–100).
    pub jpeg_quality: i32,
    /// Drone-clock seconds per wall second: 1 for a real drone, the simulator's
    /// `--time-scale` for a scaled simulator. The loop clock, navdata ages and the idle
    /// tick are scaled by it, so the flight logic (dead reckoning, the 250 ms failsafe,
    /// the 4 s loss rule) runs on the drone's time whatever the machine's speed.
    pub time_scale: f64,
}

impl TaskConfig {
    /// The time scale, 1 when it is not a positive finite number.
    fn scale(&self) -> f64 {
        if self.time_scale.is_finite() && self.time_scale > 0.0 {
            self.time_scale
        } else {
            1.0
        }
    }

    /// A wall duration in drone-clock ms.
    fn drone_ms(&self, wall: Duration) -> u64 {
        (wall.as_secs_f64() * 1000.0 * self.scale()) as u64
    }
}

impl Default for TaskConfig {
    fn default() -> Self {
        Self {
            idle_tick_ms: 100,
            jpeg_quality: 75,
            time_scale: 1.0,
        }
    }
}

/// The app's ends of the loop.
pub struct PursuitChannels {
    /// Every input of the loop.
    pub commands: mpsc::Sender<Command>,
    /// The latest annotated JPEG.
    pub video: watch::Receiver<Option<Bytes>>,
    /// The latest status.
    pub status: watch::Receiver<Arc<PursuitStatus>>,
}

/// One unit of work for the loop thread.
enum Job {
    Frame(Arc<Frame>),
    Commands(Vec<Command>),
    Idle,
}

/// The running loop; [`PursuitTask::shutdown`] stops it and returns the link.
pub struct PursuitTask {
    forwarder: tokio::task::JoinHandle<()>,
    worker: std::thread::JoinHandle<()>,
    stop: watch::Sender<bool>,
    link: Arc<Link>,
}

/// The order as the link's command (drone.md §1.1: one order, one link command).
pub fn link_command(order: &Order) -> LinkCommand {
    match *order {
        Order::Takeoff => LinkCommand::Takeoff,
        Order::Land => LinkCommand::Land,
        Order::Emergency => LinkCommand::Emergency,
        Order::Hover => LinkCommand::Hover,
        Order::Move(p) => LinkCommand::Move {
            roll: p.roll,
            pitch: p.pitch,
            gaz: p.gaz,
            yaw: p.yaw,
        },
    }
}

impl PursuitTask {
    /// Starts the loop on `link` with `core` (on the current runtime plus one OS thread).
    pub fn spawn<A: Acquirer + 'static>(
        link: Link,
        core: PursuitCore<A>,
        cfg: TaskConfig,
        command_queue: usize,
    ) -> (PursuitTask, PursuitChannels) {
        Self::spawn_recorded(link, core, cfg, command_queue, None)
    }

    /// [`PursuitTask::spawn`], also sending a [`FrameRecord`] for every processed frame to
    /// `records` (missions and the latency bench; a closed receiver is ignored).
    pub fn spawn_recorded<A: Acquirer + 'static>(
        link: Link,
        core: PursuitCore<A>,
        cfg: TaskConfig,
        command_queue: usize,
        records: Option<mpsc::UnboundedSender<FrameRecord>>,
    ) -> (PursuitTask, PursuitChannels) {
        let link = Arc::new(link);
        let (cmd_tx, cmd_rx) = mpsc::channel(command_queue.max(1));
        let (video_tx, video_rx) = watch::channel(None);
        let before_any_tick = TickOutput {
            order: Order::Hover,
            motion: Motion::ZERO,
            alerts: Vec::new(),
            target: None,
            intended: None,
        };
        let view = TickView {
            tick: &before_any_tick,
            tracked: None,
            candidates: &[],
            vision_error: None,
        };
        let status = PursuitStatus::new(&core, 0, view);
        let (status_tx, status_rx) = watch::channel(Arc::new(status));
        let (stop, stop_rx) = watch::channel(false);
        let (jobs_tx, jobs_rx) = std_mpsc::channel();
        let frame_queued = Arc::new(AtomicBool::new(false));
        let worker = Worker {
            core,
            link: link.clone(),
            navdata: link.navdata(),
            video: video_tx,
            status: status_tx,
            cfg,
            started: Instant::now(),
            idle_ticks: 0,
            frame_queued: frame_queued.clone(),
            records,
        };
        let worker = std::thread::spawn(move || worker.run(jobs_rx));
        let forwarder = tokio::spawn(forward(
            link.frames(),
            cmd_rx,
            jobs_tx,
            frame_queued,
            cfg,
            stop_rx,
        ));
        let task = PursuitTask {
            forwarder,
            worker,
            stop,
            link,
        };
        let channels = PursuitChannels {
            commands: cmd_tx,
            video: video_rx,
            status: status_rx,
        };
        (task, channels)
    }

    /// Stops the loop (pending jobs are finished first) and shuts the link down.
    pub async fn shutdown(self) {
        self.stop.send_replace(true);
        if let Err(e) = self.forwarder.await {
            tracing::error!("pursuit forwarder failed: {e}");
        }
        // The forwarder dropped the job sender: the worker drains and ends.
        let worker = self.worker;
        if tokio::task::spawn_blocking(move || worker.join())
            .await
            .is_err()
        {
            tracing::error!("pursuit loop thread panicked");
        }
        match Arc::try_unwrap(self.link) {
            Ok(link) => link.shutdown().await,
            Err(_) => tracing::error!("link still shared at shutdown"),
        }
    }
}

/// Turns the async inputs into jobs, in arrival order.
async fn forward(
    mut frames: watch::Receiver<Option<Arc<Frame>>>,
    mut commands: mpsc::Receiver<Command>,
    jobs: std_mpsc::Sender<Job>,
    frame_queued: Arc<AtomicBool>,
    cfg: TaskConfig,
    mut stop: watch::Receiver<bool>,
) {
    let idle = Duration::from_secs_f64(cfg.idle_tick_ms.max(1) as f64 / 1000.0 / cfg.scale());
    let mut open = true;
    loop {
        let job = tokio::select! {
            _ = stop.wait_for(|s| *s) => return,
            changed = frames.changed() => {
                if changed.is_err() { return }
                let Some(frame) = frames.borrow_and_update().clone() else { continue };
                if frame_queued.swap(true, Ordering::AcqRel) { continue }
                Job::Frame(frame)
            }
            cmd = commands.recv(), if open => match cmd {
                Some(first) => {
                    let mut batch = vec![first];
                    while let Ok(more) = commands.try_recv() { batch.push(more) }
                    Job::Commands(batch)
                }
                None => { open = false; continue }
            },
            () = tokio::time::sleep(idle) => Job::Idle,
        };
        if jobs.send(job).is_err() {
            return;
        }
    }
}

/// The loop thread's state.
struct Worker<A: Acquirer> {
    core: PursuitCore<A>,
    link: Arc<Link>,
    navdata: watch::Receiver<Option<Arc<Navdata>>>,
    video: watch::Sender<Option<Bytes>>,
    status: watch::Sender<Arc<PursuitStatus>>,
    cfg: TaskConfig,
    started: Instant,
    idle_ticks: u64,
    frame_queued: Arc<AtomicBool>,
    records: Option<mpsc::UnboundedSender<FrameRecord>>,
}

impl<A: Acquirer> Worker<A> {
    fn run(mut self, jobs: std_mpsc::Receiver<Job>) {
        while let Ok(job) = jobs.recv() {
            match job {
                Job::Frame(frame) => {
                    self.frame_queued.store(false, Ordering::Release);
                    self.frame(&frame);
                }
                Job::Commands(batch) => self.commands(batch),
                Job::Idle => self.idle(),
            }
        }
    }

    fn now_ms(&self) -> u64 {
        self.cfg.drone_ms(self.started.elapsed())
    }

    fn inputs(&self) -> FlightInputs {
        let now = self.now_ms();
        let age = self
            .link
            .health()
            .navdata_age_ms
            .map(|ms| self.cfg.drone_ms(Duration::from_millis(ms)));
        match (self.navdata.borrow().as_deref(), age) {
            (Some(n), Some(age)) => inputs::flight_inputs(n, now, age),
            _ => inputs::no_navdata(now),
        }
    }

    fn commands(&mut self, batch: Vec<Command>) {
        let now = self.now_ms();
        for result in self.core.on_commands(batch, now) {
            match result {
                Ok(Some(Effect::Camera(camera))) => self.camera(camera),
                Ok(Some(effect)) => tracing::info!("effect not handled by the loop: {effect:?}"),
                Ok(None) => {}
                Err(e) => tracing::warn!("command refused: {e}"),
            }
        }
    }

    fn camera(&self, camera: Option<pursuit_drone::command::Camera>) {
        use pursuit_drone::command::Camera;
        let channel = match camera {
            Some(Camera::Bottom) => 1,
            Some(Camera::Front) | None => 0,
        };
        self.link.send(LinkCommand::Camera(channel));
    }

    fn frame(&mut self, frame: &Frame) {
        let inputs = self.inputs();
        let step = self.core.on_frame(&frame.bgr, &inputs);
        self.link.send(link_command(&step.order));
        self.record(frame, &inputs, &step);
        if let Some(jpeg) = step.annotated.as_ref().and_then(|m| self.jpeg(m)) {
            self.video.send_replace(Some(jpeg));
        }
        let view = TickView {
            tick: &step.tick,
            tracked: step.tracked,
            candidates: &step.candidates,
            vision_error: step.vision_error,
        };
        let status = PursuitStatus::new(&self.core, self.idle_ticks, view);
        self.status.send_replace(Arc::new(status));
    }

    fn record(&mut self, frame: &Frame, inputs: &FlightInputs, step: &Step) {
        let Some(tx) = &self.records else { return };
        let record = FrameRecord {
            frame_number: frame.number,
            received: frame.received,
            ordered: Instant::now(),
            t_ms: inputs.t_ms,
            order: step.order,
            tracked: step.tracked,
            locked_on: step.locked_on,
            distance_m: step.tick.target.map(|t| t.distance_m),
            phase: self.core.pilot().autopilot().phase,
        };
        if tx.send(record).is_err() {
            self.records = None;
        }
    }

    fn idle(&mut self) {
        let inputs = self.inputs();
        let tick = self.core.on_idle(&inputs);
        self.idle_ticks += 1;
        self.link.send(link_command(&tick.order));
        let view = TickView {
            tick: &tick,
            tracked: None,
            candidates: self.core.candidates(),
            vision_error: None,
        };
        let status = PursuitStatus::new(&self.core, self.idle_ticks, view);
        self.status.send_replace(Arc::new(status));
    }

    fn jpeg(&self, m: &Mat) -> Option<Bytes> {
        let params = Vector::from_slice(&[imgcodecs::IMWRITE_JPEG_QUALITY, self.cfg.jpeg_quality]);
        let mut buf = Vector::<u8>::new();
        match imgcodecs::imencode(".jpg", m, &mut buf, &params) {
            Ok(true) => Some(Bytes::from(buf.to_vec())),
            Ok(false) | Err(_) => None,
        }
    }
}
