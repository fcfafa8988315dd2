//! The pursuit loop as a task between the link and the app (architecture.md data flow).
//!
//! All the work runs on ONE dedicated OS thread that owns the [`PursuitCore`] (vision never
//! runs on the executor). A small async forwarder turns the link's frame `watch`, the one
//! command `mpsc` and an idle timer into `Job`s on one std channel, so the thread sees every
//! input in arrival order: commands are never dropped; frames are latest-wins (a frame that
//! arrives while one is still queued is skipped, so a slow frame never delays the next order);
//! and when no frame arrived for `idle_tick_ms` the pilot still ticks on the navdata, so a
//! video stall cannot silence the failsafes (drone.md §4.7).
//!
//! Every tick sends exactly one order to the link (`Order` → `LinkCommand` 1:1) and publishes
//! the [`PursuitStatus`] into its `watch`. The core returns data and draws nothing: the task
//! draws its result ([`annotate::present`]: the pursuit overlays, then the station HUD strips
//! of [`crate::hud`]) as JPEG into the video `watch`, only while someone watches or records
//! it. The emergency toggle is never
//! sent while navdata already reports the emergency state: on the wire it is a toggle (REF bit 8,
//! drone.md §1.1), so a second press must not restart the motors.
//!
//! Requests that need the mission itself (set a target from a photo, a map snapshot, the
//! trajectory: [`CoreRequest`]) travel through the same forwarder, so they run on the loop
//! thread between two ticks, in arrival order with the commands.
//!
//! Land-now and emergency bypass the queue ([`super::priority`]): the thread takes the priority
//! slot before every job, and flight commands that reached the forwarder before the priority
//! command was raised lose their flight effect (passive toggles are kept), so nothing queued
//! before an emergency can undo it.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc as std_mpsc, Arc};
use std::time::{Duration, Instant};

use bytes::Bytes;
use opencv::core::Mat;
use pursuit_drone::autopilot::{Effect, Order, TickOutput};
use pursuit_drone::command::Command;
use pursuit_drone::control::{FlightInputs, Motion};
use pursuit_drone::link::{Frame, Link, LinkCommand};
use pursuit_drone::protocol::navdata::Navdata;
use serde::{Deserialize, Serialize};
use tokio::sync::{mpsc, watch};

use super::annotate;
use super::core::{Acquirer, PursuitCore, StationGhd, Step};
use super::inputs;
use super::priority::{PrioritySlot, Raised};
use super::record::FrameRecord;
use super::request::CoreRequest;
use super::status::{PursuitStatus, TickView};
use crate::recorder::RecorderHandle;
use crate::telemetry::Telemetry;
use recording::LoopRecording;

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
    /// Draw the station HUD strips (state, altitude, battery, heading, link or the first
    /// alert, gcs.md §2) over the pursuit overlays.
    pub hud: bool,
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
            hud: true,
        }
    }
}

/// Core requests queued before a sender is told "busy".
pub const CORE_REQUEST_QUEUE: usize = 16;

/// The app's ends of the loop.
pub struct PursuitChannels<A: Acquirer = StationGhd> {
    /// Commands into the loop, REST and `/ws` alike (land-now and emergency take `priority`
    /// instead).
    pub commands: mpsc::Sender<Command>,
    /// Requests that need the mission (target, map, trajectory), run between ticks.
    pub core: mpsc::Sender<CoreRequest<A>>,
    /// The latest annotated JPEG.
    pub video: watch::Receiver<Option<Bytes>>,
    /// The latest status.
    pub status: watch::Receiver<Arc<PursuitStatus>>,
    /// Land-now and emergency, ahead of everything else.
    pub priority: PrioritySlot,
}

/// One unit of work for the loop thread.
enum Job<A: Acquirer> {
    Frame(Arc<Frame>),
    /// Commands and when the forwarder received them.
    Commands(Vec<Command>, Instant),
    Core(CoreRequest<A>),
    Idle,
    /// A priority command was raised (the slot is read before every job anyway).
    Wake,
}

/// The running loop; [`PursuitTask::shutdown`] stops it and returns the link.
pub struct PursuitTask {
    forwarder: tokio::task::JoinHandle<()>,
    taps: Option<tokio::task::JoinHandle<()>>,
    worker: std::thread::JoinHandle<()>,
    stop: watch::Sender<bool>,
    link: Arc<Link>,
}

/// The `video:video_channel` to send (drone.md §1.3): the camera asked for, or for a toggle
/// (`X`, `camera: None`) the other one than `current`.
pub fn camera_channel(current: u8, asked: Option<pursuit_drone::command::Camera>) -> u8 {
    use pursuit_drone::command::Camera;
    match asked {
        Some(Camera::Front) => 0,
        Some(Camera::Bottom) => 1,
        None if current == 0 => 1,
        None => 0,
    }
}

/// The link command for an order given the drone's emergency state: `None` for an emergency
/// toggle while the motors are already cut (the toggle would restart them, drone.md §1.1).
pub fn guarded_link_command(order: &Order, in_emergency: bool) -> Option<LinkCommand> {
    match order {
        Order::Emergency if in_emergency => None,
        other => Some(link_command(other)),
    }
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
    ) -> (PursuitTask, PursuitChannels<A>) {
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
    ) -> (PursuitTask, PursuitChannels<A>) {
        Self::spawn_with(link, core, cfg, command_queue, records, None)
    }

    /// [`PursuitTask::spawn_recorded`] with the station's recorder (gcs.md §4): the loop
    /// carries out the recording toggles and hands it every tick, the annotated frames and
    /// the mission's inputs; the link's raw taps are forwarded to it too.
    pub fn spawn_with<A: Acquirer + 'static>(
        link: Link,
        core: PursuitCore<A>,
        cfg: TaskConfig,
        command_queue: usize,
        records: Option<mpsc::UnboundedSender<FrameRecord>>,
        recorder: Option<RecorderHandle>,
    ) -> (PursuitTask, PursuitChannels<A>) {
        let link = Arc::new(link);
        let (cmd_tx, cmd_rx) = mpsc::channel(command_queue.max(1));
        let (core_tx, core_rx) = mpsc::channel(CORE_REQUEST_QUEUE);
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
        let priority = PrioritySlot::default();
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
            priority: priority.clone(),
            fence: None,
            camera: 0,
            rec: recorder.clone().map(LoopRecording::new),
        };
        let taps = recorder.map(|r| {
            tokio::spawn(crate::recorder::taps::forward(
                link.taps(),
                r,
                stop_rx.clone(),
            ))
        });
        let worker = std::thread::spawn(move || worker.run(jobs_rx));
        let forwarder = tokio::spawn(forward(
            link.frames(),
            cmd_rx,
            core_rx,
            jobs_tx,
            frame_queued,
            priority.clone(),
            cfg,
            stop_rx,
        ));
        let task = PursuitTask {
            forwarder,
            taps,
            worker,
            stop,
            link,
        };
        let channels = PursuitChannels {
            commands: cmd_tx,
            core: core_tx,
            video: video_rx,
            status: status_rx,
            priority,
        };
        (task, channels)
    }

    /// The link the loop drives, for readers of its navdata and health (telemetry). Clones
    /// must be dropped before [`PursuitTask::shutdown`], which needs the link back.
    pub fn link(&self) -> &Arc<Link> {
        &self.link
    }

    /// Stops the loop (pending jobs are finished first) and shuts the link down.
    pub async fn shutdown(self) {
        self.stop.send_replace(true);
        if let Err(e) = self.forwarder.await {
            tracing::error!("pursuit forwarder failed: {e}");
        }
        if let Some(Err(e)) = futures::future::OptionFuture::from(self.taps).await {
            tracing::error!("recorder taps failed: {e}");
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

/// Turns the async inputs into jobs, in arrival order (a raised priority command first).
#[allow(clippy::too_many_arguments)] // one channel per input of the loop
async fn forward<A: Acquirer>(
    mut frames: watch::Receiver<Option<Arc<Frame>>>,
    mut commands: mpsc::Receiver<Command>,
    mut core_requests: mpsc::Receiver<CoreRequest<A>>,
    jobs: std_mpsc::Sender<Job<A>>,
    frame_queued: Arc<AtomicBool>,
    priority: PrioritySlot,
    cfg: TaskConfig,
    mut stop: watch::Receiver<bool>,
) {
    let idle = Duration::from_secs_f64(cfg.idle_tick_ms.max(1) as f64 / 1000.0 / cfg.scale());
    let (mut open, mut core_open) = (true, true);
    loop {
        let job = tokio::select! {
            biased;
            _ = stop.wait_for(|s| *s) => return,
            () = priority.raised() => Job::Wake,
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
                    Job::Commands(batch, Instant::now())
                }
                None => { open = false; continue }
            },
            req = core_requests.recv(), if core_open => match req {
                Some(req) => Job::Core(req),
                None => { core_open = false; continue }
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
    priority: PrioritySlot,
    /// When the last priority command was raised.
    fence: Option<Instant>,
    /// The `video:video_channel` last sent (0 front, the drone's default), so `X` alternates.
    camera: u8,
    rec: Option<LoopRecording>,
}

impl<A: Acquirer> Worker<A> {
    fn run(mut self, jobs: std_mpsc::Receiver<Job<A>>) {
        while let Ok(job) = jobs.recv() {
            if let Some(raised) = self.priority.take() {
                self.priority_command(raised);
            }
            match job {
                Job::Frame(frame) => {
                    self.frame_queued.store(false, Ordering::Release);
                    self.frame(&frame);
                }
                Job::Commands(batch, received) => self.commands(self.fenced(batch, received)),
                Job::Core(req) => {
                    let now = self.now_ms();
                    req.run(&mut self.core, now);
                    self.journal();
                }
                Job::Idle => self.idle(),
                Job::Wake => {}
            }
        }
    }

    /// Applies a land-now or emergency at once and fences off what was queued before it.
    fn priority_command(&mut self, raised: Raised) {
        tracing::info!("priority command: {:?}", raised.command);
        self.fence = Some(self.fence.map_or(raised.at, |f| f.max(raised.at)));
        self.commands(vec![raised.command]);
    }

    /// `batch` without its flight and autopilot commands when it was received before the
    /// last priority command was raised (only passive toggles survive the fence).
    fn fenced(&self, batch: Vec<Command>, received: Instant) -> Vec<Command> {
        match self.fence {
            Some(fence) if received < fence => batch
                .into_iter()
                .filter(|c| c.authority() == pursuit_drone::command::Authority::Passive)
                .collect(),
            _ => batch,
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
        let journaling = self.blackbox_recording();
        // A batch that starts the blackbox (`RECB` with `ACTD AUTO1` after it) is journaled
        // whole once it has started: the core noted nothing while the journal was off.
        let starts = |b: &[Command]| b.iter().any(|c| matches!(c, Command::Record { .. }));
        let late = (!journaling && self.rec.is_some() && starts(&batch)).then(|| batch.clone());
        let results = self.core.on_commands(batch, now);
        self.journal();
        for result in results {
            match result {
                Ok(Some(Effect::Camera(camera))) => self.camera(camera),
                Ok(Some(Effect::Record { what, on })) => self.toggle_recording(what, on),
                Ok(Some(effect)) => tracing::info!("effect not handled by the loop: {effect:?}"),
                Ok(None) => {}
                Err(e) => tracing::warn!("command refused: {e}"),
            }
        }
        if let Some(batch) = late.filter(|_| self.blackbox_recording()) {
            self.journal_batch(batch, now);
        }
    }

    fn camera(&mut self, camera: Option<pursuit_drone::command::Camera>) {
        self.camera = camera_channel(self.camera, camera);
        self.link.send(LinkCommand::Camera(self.camera));
    }

    /// Sends the tick's order, except an emergency toggle while already in emergency.
    fn send_order(&self, order: &Order) {
        let in_emergency = self
            .navdata
            .borrow()
            .as_ref()
            .is_some_and(|n| n.state.emergency());
        match guarded_link_command(order, in_emergency) {
            Some(cmd) => self.link.send(cmd),
            None => tracing::info!("emergency not sent again: the motors are already cut"),
        }
    }

    fn frame(&mut self, frame: &Frame) {
        let inputs = self.inputs();
        let step = self.core.on_frame(&frame.bgr, &inputs);
        self.send_order(&step.order);
        self.record(frame, &inputs, &step);
        let landed = self.core.landed();
        self.record_tick(
            Some(frame.number),
            &inputs,
            &step.tick,
            step.tracked,
            landed,
        );
        let view = TickView {
            tick: &step.tick,
            tracked: step.tracked,
            candidates: &step.candidates,
            vision_error: step.vision_error.clone(),
        };
        let mut status = PursuitStatus::new(&self.core, self.idle_ticks, view);
        self.recording_status(&mut status);
        let status = Arc::new(status);
        self.present(&frame.bgr, &step, &status);
        self.status.send_replace(status);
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
        self.send_order(&tick.order);
        self.record_tick(None, &inputs, &tick, None, 0);
        let view = TickView {
            tick: &tick,
            tracked: None,
            candidates: self.core.candidates(),
            vision_error: None,
        };
        let mut status = PursuitStatus::new(&self.core, self.idle_ticks, view);
        self.recording_status(&mut status);
        self.status.send_replace(Arc::new(status));
    }

    /// The core's result drawn for the people watching (annotate: gcs.md §2), only when
    /// someone does: a viewer of the video `watch` (the station's MJPEG and snapshots) gets it
    /// as JPEG, an annotated recording as pixels. Headless runs (missions) draw nothing.
    fn present(&self, frame: &Mat, step: &Step, status: &PursuitStatus) {
        let viewers = self.video.receiver_count() > 0;
        let recording = self.annotated_recording();
        if !viewers && !recording {
            return;
        }
        let strips = self.cfg.hud.then(|| self.hud_telemetry(status));
        let m = match annotate::present(frame, step, strips.as_ref()) {
            Ok(m) => m,
            Err(e) => return tracing::debug!("overlays not drawn: {e}"),
        };
        if viewers {
            match crate::encode::jpeg(&m, self.cfg.jpeg_quality) {
                Ok(jpeg) => drop(self.video.send_replace(Some(Bytes::from(jpeg)))),
                Err(e) => tracing::debug!("frame not encoded: {e}"),
            }
        }
        if recording {
            self.record_annotated(m);
        }
    }

    /// What the station HUD strips show over the annotated frame.
    fn hud_telemetry(&self, status: &PursuitStatus) -> Telemetry {
        let stale_ms = self.core.config().flight.failsafe.navdata_stale_ms;
        let nav = self.navdata.borrow().clone();
        let t = self.started.elapsed().as_secs_f64();
        Telemetry::from_link_and_loop(t, nav.as_deref(), &self.link.health(), status, stale_ms)
    }
}

mod recording;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn camera_toggle_alternates() {
        use pursuit_drone::command::Camera;
        assert_eq!(camera_channel(0, None), 1);
        assert_eq!(camera_channel(1, None), 0);
        assert_eq!(camera_channel(1, Some(Camera::Front)), 0);
        assert_eq!(camera_channel(0, Some(Camera::Bottom)), 1);
    }

    #[test]
    fn emergency_is_never_sent_twice() {
        assert_eq!(
            guarded_link_command(&Order::Emergency, false),
            Some(LinkCommand::Emergency)
        );
        assert_eq!(guarded_link_command(&Order::Emergency, true), None);
        assert_eq!(
            guarded_link_command(&Order::Takeoff, true),
            Some(LinkCommand::Takeoff)
        );
        assert_eq!(
            guarded_link_command(&Order::Land, true),
            Some(LinkCommand::Land)
        );
        assert_eq!(
            guarded_link_command(&Order::Hover, false),
            Some(LinkCommand::Hover)
        );
    }
}
