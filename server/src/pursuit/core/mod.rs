//! One mission's state and its per-frame step (vision.md §4, drone.md §4).
//!
//! Per frame: track the locked target (every frame), or — while no target is locked, or the
//! locked one has been missing for a while — run acquisition on one frame in
//! `acquire_every_frames`; the acquired candidate seeds the tracker with its matched square
//! cut from the live frame and its k ratio (vision.md §4). GHD (acquisition, and the refresh
//! of a tracked target every `refresh_every_frames`) runs on its own thread by default: its
//! result lands a few frames later and is carried into the frame it lands on (see
//! [`PursuitConfig::acquire_async`], [`PursuitConfig::refresh_async`]). What was seen becomes the
//! [`Perception`] of the pilot's tick, whose single [`Order`] is the step's output: a lost
//! target is simply "not seen", and the pilot applies the mode rules (hover, keep searching,
//! never chase a stale box — drone.md §4.4).
//!
//! A vision failure on one frame is reported in [`Step::vision_error`] and counts as "not
//! seen": the pilot still ticks, so the failsafes keep running whatever the pixels are.

use std::sync::Arc;
use std::time::{Duration, Instant};

use opencv::core::{Mat, Rect};
use opencv::prelude::*;
use pursuit_drone::autopilot::{Effect, Order, Perception, Pilot, PilotError, TickOutput};
use pursuit_drone::command::Command;
use pursuit_drone::control::{FlightInputs, TargetObservation};
use pursuit_vision::acquire::{
    AcquireConfig, AcquireError, Acquisition, PhotoTarget, ScoredCandidate,
};
use pursuit_vision::ghd::GhdError;
use pursuit_vision::tracker::{TrackError, Tracker};
use pursuit_vision::ttt::Adaptive;

pub use super::acquirer::{Acquirer, StationGhd};
use super::config::PursuitConfig;
use super::ghd_worker::GhdWorker;

/// Why a core operation failed (nothing changed).
#[derive(Debug, thiserror::Error)]
pub enum CoreError {
    /// Acquisition (or the photo) failed.
    #[error(transparent)]
    Acquire(#[from] AcquireError),
    /// The detector could not be built.
    #[error(transparent)]
    Ghd(#[from] GhdError),
    /// The tracker failed.
    #[error(transparent)]
    Track(#[from] TrackError),
    /// The pilot refused a command.
    #[error(transparent)]
    Pilot(#[from] PilotError),
    /// `select` named a candidate the last acquisition did not report.
    #[error("no candidate {0} in the last acquisition")]
    NoSuchCandidate(u32),
    /// An OpenCV call failed.
    #[error("opencv: {0}")]
    Cv(#[from] opencv::Error),
    /// A setting of [`PursuitConfig`] is out of its range.
    #[error("invalid pursuit setting: {0}")]
    Config(String),
    /// The GHD thread could not be started.
    #[error("cannot start the GHD thread: {0}")]
    Thread(#[source] std::io::Error),
}

/// The tracked target in one frame (telemetry `target`, gcs.md §1.1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tracked {
    /// Box in frame pixels (the last known box when lost).
    pub bbox: Rect,
    /// TTT tier that found it (1 stable, 2 unstable, 3 temporary), `None` when lost.
    pub tier: Option<u8>,
    /// Combined probability P of the box (vision.md §3.1).
    pub p: f64,
    /// Whether the target was found in this frame.
    pub found: bool,
}

/// The result of one frame.
#[derive(Debug)]
pub struct Step {
    /// The one order for the link.
    pub order: Order,
    /// The pilot's tick (motion for the HUD, alerts, target estimate, intended position).
    pub tick: TickOutput,
    /// The target in this frame, if one is locked.
    pub tracked: Option<Tracked>,
    /// The people of the last acquisition with their scores.
    pub candidates: Vec<ScoredCandidate>,
    /// Whether acquisition ran on this frame.
    pub acquired_this_frame: bool,
    /// The box the tracker was (re)seeded on by an acquisition on this frame, if one
    /// succeeded (missions score every acquisition against the truth, evaluation.md).
    pub locked_on: Option<Rect>,
    /// A vision failure on this frame (the frame counted as "target not seen").
    pub vision_error: Option<String>,
    /// How long this frame's stages took.
    pub times: StepTimes,
}

/// How long the stages of one [`PursuitCore::on_frame`] took: what `pursuit bench pipeline`
/// reports as the station's `track`, `mapping` and `control` time (docs/evaluation.md), read
/// from the call the loop makes rather than from a copy of it.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepTimes {
    /// Tracking, acquisition and the GHD jobs' hand-over (vision.md §3, §4).
    pub track: Duration,
    /// The pilot's dead reckoning and target position (drone.md §4.3).
    pub mapping: Duration,
    /// The pilot's autopilot step, control law and failsafes (drone.md §4.1, §4.7).
    pub control: Duration,
}

/// How many frames the last acquisition that saw people stays selectable after a newer one
/// replaced it: 2.5 s of the drone's ≈ 30 fps video (drone.md §1.3). Why: GHD misses a person
/// in some frames, so the candidate list flickers between acquisitions; the UI keeps a tapped
/// person's box for 2.5 s (gcs.md §2, tap-to-select must work on the first try), and the
/// station must still know them for as long.
const RECENT_FRAMES: u64 = 75;

/// An earlier acquisition with people, still selectable for [`RECENT_FRAMES`].
struct Recent {
    acquisition: Acquisition,
    frame: Mat,
    at_frame: u64,
}

/// A tracker seeded on the target: k ratio and how long it has been missing.
#[derive(Debug, Clone, Copy)]
struct Lock {
    k: f64,
    lost_frames: u32,
}

/// One mission: pilot, photo target, tracker, last acquisition.
pub struct PursuitCore<A: Acquirer = StationGhd> {
    cfg: PursuitConfig,
    acquirer: Arc<A>,
    pilot: Pilot,
    target: Option<Arc<PhotoTarget>>,
    /// The photo the target came from (recordings keep it, gcs.md §4).
    photo: Option<Mat>,
    tracker: Adaptive,
    lock: Option<Lock>,
    acquisition: Acquisition,
    acquisition_frame: Mat,
    /// The frame count when `acquisition` was taken (its candidates' age while tracking).
    acquisition_at: u64,
    recent: Option<Recent>,
    countdown: u32,
    /// Frames until the next refresh of a tracked target.
    refresh_countdown: u32,
    /// Counts the seeds of the tracker: a refresh started on an older lock is stale.
    lock_serial: u64,
    /// The GHD thread, started by the first job that runs on it.
    worker: Option<GhdWorker>,
    frames: u64,
    /// Finished GHD results taken in the current frame (recorded for replay).
    landed: u32,
    /// Replay: how many finished GHD results the current frame takes, waiting for them
    /// (`None` live: whatever has finished by then).
    replay_landings: Option<u32>,
    /// The inputs that changed the mission outside the ticks, while journaling.
    journal: Option<Vec<JournalEntry>>,
}

/// An input that changed the mission between ticks, in the order applied (the blackbox of
/// gcs.md §4 records them so `pursuit replay` re-applies them).
#[derive(Debug)]
pub enum JournalEntry {
    /// A new photo target (the photo as given).
    Target(Mat),
    /// The target was dropped.
    ClearTarget,
    /// Commands of one tick, with the loop clock, ms.
    Commands(Vec<Command>, u64),
    /// The camera focal length after a depth calibration, px.
    FocalPx(f64),
}

impl PursuitCore<StationGhd> {
    /// A mission with the station's GHD person finders.
    pub fn new(cfg: PursuitConfig) -> Result<Self, CoreError> {
        let ghd = StationGhd::new(&cfg)?;
        Self::with_acquirer(cfg, ghd)
    }
}

impl<A: Acquirer> PursuitCore<A> {
    /// A mission with a given person finder.
    pub fn with_acquirer(cfg: PursuitConfig, acquirer: A) -> Result<Self, CoreError> {
        let [lo, hi] = cfg.k_range;
        if !(lo.is_finite() && hi.is_finite() && 0.0 < lo && lo <= hi) {
            return Err(CoreError::Config(format!(
                "k_range must be [lo, hi] with 0 < lo <= hi, got [{lo}, {hi}]"
            )));
        }
        cfg.acquire.validate()?;
        Ok(Self {
            tracker: Adaptive::new("ttt", cfg.ttt.clone())?,
            pilot: Pilot::new(cfg.flight),
            acquirer: Arc::new(acquirer),
            target: None,
            photo: None,
            lock: None,
            acquisition: Acquisition::default(),
            acquisition_frame: Mat::default(),
            acquisition_at: 0,
            recent: None,
            countdown: 0,
            refresh_countdown: 0,
            lock_serial: 0,
            worker: None,
            frames: 0,
            landed: 0,
            replay_landings: None,
            journal: None,
            cfg,
        })
    }

    /// The settings.
    pub fn config(&self) -> &PursuitConfig {
        &self.cfg
    }
    /// The flight state.
    pub fn pilot(&self) -> &Pilot {
        &self.pilot
    }
    /// The photo target, if one is set.
    pub fn target(&self) -> Option<&PhotoTarget> {
        self.target.as_deref()
    }
    /// Frames processed so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }
    /// Whether a tracker is seeded on the target.
    pub fn locked(&self) -> bool {
        self.lock.is_some()
    }
    /// The people of the last acquisition.
    pub fn candidates(&self) -> &[ScoredCandidate] {
        &self.acquisition.candidates
    }

    /// Sets the camera focal length after a depth calibration (drone.md §4.2).
    pub fn set_focal_px(&mut self, focal_px: f64) {
        self.note(|| JournalEntry::FocalPx(focal_px));
        self.pilot.set_focal_px(focal_px);
    }

    /// Replaces the target by the person of `photo` (BGR). On error nothing changes. This runs
    /// GHD here; the station analyses photos off the loop thread with [`Self::photo_analyser`]
    /// and only installs the result ([`Self::install_target`]).
    pub fn set_target(&mut self, photo: &Mat) -> Result<&PhotoTarget, CoreError> {
        let target = self.acquirer.photo_target(photo, &self.cfg.acquire)?;
        Ok(self.install_target(target, photo.try_clone()?))
    }

    /// The person finder and acquisition settings, to extract a target from a photo on another
    /// thread (the finder is shared: its detectors lock themselves).
    pub fn photo_analyser(&self) -> (Arc<A>, AcquireConfig) {
        (self.acquirer.clone(), self.cfg.acquire.clone())
    }

    /// Replaces the target by `target`, extracted from `photo`; the old lock is dropped.
    pub fn install_target(&mut self, target: PhotoTarget, photo: Mat) -> &PhotoTarget {
        if self.journal.is_some() {
            match photo.try_clone() {
                Ok(copy) => self.note(|| JournalEntry::Target(copy)),
                Err(e) => tracing::warn!("target photo not journaled: {e}"),
            }
        }
        self.photo = Some(photo);
        self.forget();
        self.target.insert(Arc::new(target))
    }

    /// Drops the target: no template, nothing tracked.
    pub fn clear_target(&mut self) {
        self.note(|| JournalEntry::ClearTarget);
        self.forget();
        self.target = None;
        self.photo = None;
    }

    /// The photo of the current target.
    pub fn photo(&self) -> Option<&Mat> {
        self.photo.as_ref().filter(|_| self.target.is_some())
    }

    /// Starts (`true`) or stops keeping the [`JournalEntry`]s (the blackbox is on).
    pub fn journal(&mut self, on: bool) {
        self.journal = on.then(Vec::new);
    }

    /// The entries since the last call (empty when not journaling).
    pub fn take_journal(&mut self) -> Vec<JournalEntry> {
        self.journal
            .as_mut()
            .map(std::mem::take)
            .unwrap_or_default()
    }

    fn note(&mut self, entry: impl FnOnce() -> JournalEntry) {
        if let Some(j) = &mut self.journal {
            j.push(entry());
        }
    }

    /// Finished GHD results the last frame took.
    pub fn landed(&self) -> u32 {
        self.landed
    }

    /// Replay: the next frame takes exactly `landings` finished GHD results, waiting for
    /// them, as the recorded frame did (the live loop takes whatever has finished, so the
    /// frame a result lands on depends on the machine's speed).
    pub fn replay_landings(&mut self, landings: u32) {
        self.replay_landings = Some(landings);
    }

    fn forget(&mut self) {
        self.lock = None;
        self.lock_serial += 1;
        self.acquisition = Acquisition::default();
        self.recent = None;
        self.countdown = 0;
    }

    /// Makes `found` (run on `frame`) the last acquisition; the one it replaces is kept as
    /// [`Recent`] when it saw people, so a person tapped just before stays selectable.
    fn keep_recent(&mut self, found: Acquisition, frame: Mat) {
        let old = std::mem::replace(&mut self.acquisition, found);
        let old_frame = std::mem::replace(&mut self.acquisition_frame, frame);
        self.acquisition_at = self.frames;
        if !old.candidates.is_empty() {
            self.recent = Some(Recent {
                acquisition: old,
                frame: old_frame,
                at_frame: self.frames,
            });
        }
    }

    /// Applies the commands of one tick with the pilot's arbitration (land now and emergency
    /// win, manual input disarms). Candidate selection is carried out here; the other effects
    /// (camera, recording) are returned for the loop.
    pub fn on_commands(
        &mut self,
        cmds: Vec<Command>,
        now_ms: u64,
    ) -> Vec<Result<Option<Effect>, CoreError>> {
        self.note(|| JournalEntry::Commands(cmds.clone(), now_ms));
        let results = self.pilot.commands(cmds, now_ms);
        results.into_iter().map(|r| self.effect(r)).collect()
    }

    /// Applies one command (no arbitration needed for a single one).
    pub fn on_command(&mut self, cmd: &Command, now_ms: u64) -> Result<Option<Effect>, CoreError> {
        self.note(|| JournalEntry::Commands(vec![cmd.clone()], now_ms));
        let result = self.pilot.command(cmd, now_ms);
        self.effect(result)
    }

    fn effect(
        &mut self,
        result: Result<Option<Effect>, PilotError>,
    ) -> Result<Option<Effect>, CoreError> {
        match result? {
            Some(Effect::SelectCandidate(id)) => self.select(id).map(|()| None),
            other => Ok(other),
        }
    }

    /// Tracks candidate `id` of the last acquisition (tap-to-select, vision.md §4).
    /// A candidate the last acquisition did not report is looked up in the [`Recent`] one
    /// (and locked on in that acquisition's frame).
    fn select(&mut self, id: u32) -> Result<(), CoreError> {
        let find = |a: &Acquisition| {
            a.candidates
                .iter()
                .find(|c| u32::try_from(c.id) == Ok(id))
                .copied()
        };
        if let Some(c) = find(&self.acquisition) {
            return self.lock_on_in_acquisition_frame(&c);
        }
        let fresh = |r: &Recent| self.frames.saturating_sub(r.at_frame) <= RECENT_FRAMES;
        let recent = self.recent.take().filter(fresh);
        let Some((r, c)) = recent.and_then(|r| find(&r.acquisition).map(|c| (r, c))) else {
            return Err(CoreError::NoSuchCandidate(id));
        };
        self.lock_on(&r.frame, &c)
    }

    /// [`Self::lock_on`] in the frame the last acquisition ran on (its squares were matched
    /// there; a user's pick and an acquisition that lands late both come after it).
    fn lock_on_in_acquisition_frame(&mut self, c: &ScoredCandidate) -> Result<(), CoreError> {
        let frame = std::mem::take(&mut self.acquisition_frame);
        let seeded = self.lock_on(&frame, c);
        self.acquisition_frame = frame;
        seeded
    }

    /// Seeds the tracker on a candidate: its matched window when it passed the test, else
    /// (a user's choice) GHD's own square; k is taken against that seed (vision.md §4).
    fn lock_on(&mut self, frame: &Mat, c: &ScoredCandidate) -> Result<(), CoreError> {
        let (seed, k) = if c.score.passes {
            (c.score.matched, c.k_ratio())
        } else {
            let side = f64::from(c.score.square.height.max(1));
            (c.score.square, f64::from(c.upper_body.height) / side)
        };
        let [lo, hi] = self.cfg.k_range;
        self.seed(frame, seed, k.clamp(lo, hi))
    }

    /// The k of the current lock (1 without one).
    fn lock_k(&self) -> f64 {
        self.lock.as_ref().map_or(1.0, |l| l.k)
    }

    /// (Re-)starts the tracker on `seed` with the distance ratio `k`.
    fn seed(&mut self, frame: &Mat, seed: Rect, k: f64) -> Result<(), CoreError> {
        self.tracker.init(frame, seed)?;
        self.lock = Some(Lock { k, lost_frames: 0 });
        self.lock_serial += 1;
        self.restart_refresh_countdown();
        Ok(())
    }

    /// One frame (BGR 640x360) with the navdata of the moment: vision, then the pilot's tick.
    pub fn on_frame(&mut self, frame: &Mat, inputs: &FlightInputs) -> Step {
        self.frames += 1;
        self.landed = 0;
        let start = Instant::now();
        let mut sight = Sight::default();
        let seen = match self.perceive(frame, &mut sight) {
            Ok(seen) => seen,
            Err(e) => {
                sight.error = Some(e.to_string());
                None
            }
        };
        let track = start.elapsed();
        let perception = Perception {
            has_template: self.target.is_some(),
            target: seen,
        };
        let tick = self.pilot.tick(inputs, &perception);
        let flight = self.pilot.tick_times();
        let step = Step {
            order: tick.order,
            tick,
            tracked: sight.tracked,
            candidates: self.acquisition.candidates.clone(),
            acquired_this_frame: sight.acquired,
            locked_on: sight.locked_on,
            vision_error: sight.error,
            times: StepTimes {
                track,
                mapping: flight.mapping,
                control: flight.control,
            },
        };
        if let Some(n) = &mut self.replay_landings {
            *n = 0;
        }
        step
    }

    /// A tick without a new frame (the video stalled): the pilot still runs its failsafes
    /// on the navdata; the target counts as not seen.
    pub fn on_idle(&mut self, inputs: &FlightInputs) -> TickOutput {
        let perception = Perception {
            has_template: self.target.is_some(),
            target: None,
        };
        self.pilot.tick(inputs, &perception)
    }

    /// Tracking and, when due, acquisition on one frame.
    fn perceive(
        &mut self,
        frame: &Mat,
        sight: &mut Sight,
    ) -> Result<Option<TargetObservation>, CoreError> {
        if self.target.is_none() {
            return Ok(None);
        }
        let mut seen = None;
        if self.lock.is_some() {
            self.expire_candidates();
        }
        if let Some(lock) = &mut self.lock {
            let out = self.tracker.update(frame)?;
            sight.tracked = Some(Tracked {
                bbox: out.bbox,
                tier: out.tier,
                p: out.confidence,
                found: out.found,
            });
            let trusted = self.cfg.chase_min_p.is_none_or(|p| out.confidence >= p);
            if out.found && trusted {
                lock.lost_frames = 0;
                seen = Some(observation(out.bbox, lock.k, frame));
                if let Some(obs) = self.refreshed(frame, out.bbox, sight)? {
                    seen = Some(obs);
                }
            } else {
                lock.lost_frames = lock.lost_frames.saturating_add(1);
            }
        }
        let searching = self
            .lock
            .is_none_or(|l| l.lost_frames >= self.cfg.reacquire_after_lost_frames);
        if !searching {
            return Ok(seen);
        }
        self.searched(frame, sight).map(|found| found.or(seen))
    }

    /// Stops showing the last acquisition's people once they are older than
    /// [`PursuitConfig::candidates_while_tracking_frames`] (called on every frame with a
    /// lock, whether or not the tracker's box is trusted: a box the pilot does not chase
    /// says nothing about where the people went; once searching, each acquisition replaces
    /// them). They stay selectable as the [`Recent`] acquisition: the page keeps their boxes
    /// tappable a while longer.
    fn expire_candidates(&mut self) {
        let age = self.frames.saturating_sub(self.acquisition_at);
        let shown = u64::from(self.cfg.candidates_while_tracking_frames);
        if age > shown && !self.acquisition.candidates.is_empty() {
            self.keep_recent(Acquisition::default(), Mat::default());
        }
    }

    /// What a fresh lock on `m` (match probability `p`) shows: tier 1, the lock's k.
    fn show_lock(&self, frame: &Mat, m: Rect, p: f64, sight: &mut Sight) -> TargetObservation {
        sight.locked_on = Some(m);
        sight.tracked = Some(Tracked {
            bbox: m,
            tier: Some(1),
            p,
            found: true,
        });
        observation(m, self.lock_k(), frame)
    }
}

/// Whether the centre of `a` lies inside `b`.
fn centre_inside(a: Rect, b: Rect) -> bool {
    let (cx, cy) = (a.x + a.width / 2, a.y + a.height / 2);
    cx >= b.x && cx < b.x + b.width && cy >= b.y && cy < b.y + b.height
}

/// What vision produced on one frame besides the observation.
#[derive(Debug, Default)]
struct Sight {
    tracked: Option<Tracked>,
    acquired: bool,
    locked_on: Option<Rect>,
    error: Option<String>,
}

/// The pursuit law's view of a tracked square: centre, h_T = k · side (drone.md §4.1).
fn observation(bbox: Rect, k: f64, frame: &Mat) -> TargetObservation {
    TargetObservation {
        cx: f64::from(bbox.x) + f64::from(bbox.width) / 2.0,
        cy: f64::from(bbox.y) + f64::from(bbox.height) / 2.0,
        h_px: k * f64::from(bbox.height),
        frame_w: f64::from(frame.cols()),
        frame_h: f64::from(frame.rows()),
    }
}

mod jobs;

#[cfg(test)]
mod tests;
