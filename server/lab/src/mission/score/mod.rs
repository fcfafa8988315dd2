//! Scoring a mission against the simulator's ground truth (evaluation.md `pursuit mission`).
//!
//! Every frame the loop processed becomes one [`Sample`]: what the loop saw (its tracked box,
//! an acquisition, its distance estimate) next to the truth of that very frame (looked up by
//! PaVE frame number). [`score`] turns the samples, in frame order, into the evaluation.md
//! fields. Only processed frames count, and time is the simulated clock of each frame, so the
//! score does not depend on how fast the machine is (a slow machine processes fewer frames
//! of the same flight; run it with `--time-scale` below 1).
//!
//! Definitions (evaluation.md, with the choices it leaves open stated here):
//! - *visible*: the target is present and ≥ `visible_fraction` (50 %) of its body is in the
//!   frame unoccluded (the simulator's `visible_fraction`).
//! - *locked*: the tracker found a box this frame and its centre lies inside the target's true
//!   upper-body box.
//! - an *acquisition* is a frame whose acquisition seeded the tracker; it is *false* when its
//!   box centre is outside the target's true person box (the whole-silhouette box).
//! - `in_frame_ratio`, `lock_ratio`: shares of the frames from the first acquisition on.
//! - `time_to_acquire_s`: from the first frame where the target was visible to the first true
//!   acquisition (`first_visible_s` is reported too).
//! - `distance_error_mean_m`: mean |D − true depth of the upper-body centre| (the D of
//!   drone.md §4.1) over frames with an estimate; `clearance_error_mean_m`: mean
//!   |true depth − C| (C of drone.md §4.1 for the target's true height) over the frames, after
//!   the first acquisition, in which the loop had the target.
//! - an *occlusion* is a run of ≥ `min_gap_s` of not-visible frames after the first
//!   acquisition that ends with the target visible again; `reacquired` = after every
//!   occlusion the lock returned within `reacquire_within_s` (3 s) of the target becoming
//!   visible (occlusions ending less than that before the end of the run are not judged).
//! - a *lost event* is a run of ≥ `min_gap_s` of frames without lock, after the first
//!   acquisition.
//! - `min_distance_m`: smallest true horizontal drone–target distance over all frames;
//!   `geofence_violations`: excursions of the true drone position outside the loop's fence.

use opencv::core::Rect;
use pursuit_drone::failsafe::{self, FailsafeConfig};
use pursuit_drone::mapping::MapPoint;
use pursuit_drone::sim::world::PersonTruth;
use serde::{Deserialize, Serialize};

use crate::stats::mean;

/// Tunables of the scoring (defaults = evaluation.md).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ScoringConfig {
    /// Share of the body that must be visible for "in frame" (evaluation.md: 50 %).
    pub visible_fraction: f64,
    /// The lock must return within this long after an occlusion, s (evaluation.md: 3 s).
    pub reacquire_within_s: f64,
    /// Gaps (occlusions, losses of lock) shorter than this are not events, s: one frame of
    /// a box edge is not a loss.
    pub min_gap_s: f64,
}

impl Default for ScoringConfig {
    fn default() -> Self {
        Self {
            visible_fraction: 0.5,
            reacquire_within_s: 3.0,
            min_gap_s: 0.5,
        }
    }
}

/// One processed frame: what the loop saw and the truth of that frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Simulated time the frame was rendered at, s.
    pub time_s: f64,
    /// The tracked box, when the tracker found the target in this frame.
    pub found: Option<Rect>,
    /// The box an acquisition on this frame seeded the tracker with.
    pub locked_on: Option<Rect>,
    /// The loop's distance estimate D, m.
    pub distance_m: Option<f64>,
    /// The target's truth in this frame (`None`: the scenario has no target).
    pub target: Option<PersonTruth>,
    /// True drone position in the map frame (north, east, altitude above the start surface), m.
    pub drone: [f64; 3],
}

/// The scored fields of the mission JSON.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Score {
    /// At least one true acquisition.
    pub acquired: bool,
    /// First visibility → first true acquisition, s.
    pub time_to_acquire_s: Option<f64>,
    /// Acquisitions whose centre is outside the target's person box.
    pub false_acquisitions: u32,
    /// Share of frames (from the first acquisition) with the target ≥ 50 % visible.
    pub in_frame_ratio: f64,
    /// Share of frames (from the first acquisition) with the tracked centre in the upper body.
    pub lock_ratio: f64,
    /// Mean |D − true depth|, m.
    pub distance_error_mean_m: Option<f64>,
    /// Mean |true depth − C|, m.
    pub clearance_error_mean_m: Option<f64>,
    /// Losses of lock of at least `min_gap_s`.
    pub lost_events: u32,
    /// Every judged occlusion was followed by a lock within `reacquire_within_s`.
    pub reacquired: bool,
    /// Smallest true horizontal distance to the target, m.
    pub min_distance_m: Option<f64>,
    /// Excursions of the true position outside the fence.
    pub geofence_violations: u32,
    /// Occlusions judged for `reacquired`.
    pub occlusions: u32,
    /// Simulated time the target was first visible, s.
    pub first_visible_s: Option<f64>,
    /// Frames scored from the first acquisition on.
    pub frames_after_acquisition: usize,
}

/// What the scorer needs besides the samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScoreContext {
    /// Scoring tunables.
    pub cfg: ScoringConfig,
    /// The fence the loop enforced.
    pub fence: FailsafeConfig,
    /// Focal length for C, px.
    pub focal_px: f64,
    /// Frame height for C, px.
    pub frame_h: f64,
}

fn centre(r: &Rect) -> (f64, f64) {
    (
        f64::from(r.x) + f64::from(r.width) / 2.0,
        f64::from(r.y) + f64::from(r.height) / 2.0,
    )
}

fn inside(p: (f64, f64), b: Option<[f64; 4]>) -> bool {
    b.is_some_and(|[x, y, w, h]| p.0 >= x && p.0 <= x + w && p.1 >= y && p.1 <= y + h)
}

impl Sample {
    fn visible(&self, cfg: &ScoringConfig) -> bool {
        self.target
            .as_ref()
            .is_some_and(|t| t.present && t.visible_fraction >= cfg.visible_fraction)
    }

    fn locked(&self) -> bool {
        match (&self.found, &self.target) {
            (Some(b), Some(t)) => inside(centre(b), t.upper_box),
            _ => false,
        }
    }

    /// `Some(true)` for a true acquisition, `Some(false)` for a false one.
    fn acquisition(&self) -> Option<bool> {
        let b = self.locked_on?;
        let t = self.target.as_ref().filter(|t| t.present);
        Some(t.is_some_and(|t| inside(centre(&b), t.full_box.or(t.visible_box))))
    }

    fn true_depth(&self) -> Option<f64> {
        let t = self.target.as_ref().filter(|t| t.present)?;
        Some(t.depth_m.unwrap_or(t.distance_m))
    }
}

/// Maximal runs of consecutive samples where `bad` holds: (first index, one past the last).
fn runs(samples: &[Sample], bad: impl Fn(&Sample) -> bool) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut start = None;
    for (i, s) in samples.iter().enumerate() {
        match (bad(s), start) {
            (true, None) => start = Some(i),
            (false, Some(b)) => {
                out.push((b, i));
                start = None;
            }
            _ => {}
        }
    }
    if let Some(b) = start {
        out.push((b, samples.len()));
    }
    out
}

/// Duration of the run `[a, b)`: from its first frame to the frame after it (or its last).
fn span(samples: &[Sample], (a, b): (usize, usize)) -> f64 {
    let end = samples
        .get(b)
        .or(samples.get(b - 1))
        .map_or(0.0, |s| s.time_s);
    end - samples[a].time_s
}

/// Scores the samples of one mission, in frame order.
pub fn score(samples: &[Sample], ctx: &ScoreContext) -> Score {
    let cfg = &ctx.cfg;
    let first_visible = samples.iter().find(|s| s.visible(cfg)).map(|s| s.time_s);
    let first_acq = samples.iter().position(|s| s.acquisition().is_some());
    let first_true = samples.iter().find(|s| s.acquisition() == Some(true));
    let false_acquisitions = samples
        .iter()
        .filter(|s| s.acquisition() == Some(false))
        .count() as u32;
    let after = first_acq.map_or(&samples[samples.len()..], |i| &samples[i..]);
    let n = after.len().max(1) as f64;
    let ratio = |f: &dyn Fn(&Sample) -> bool| after.iter().filter(|s| f(s)).count() as f64 / n;
    let distance_errors: Vec<f64> = after
        .iter()
        .filter_map(|s| Some((s.distance_m? - s.true_depth()?).abs()))
        .collect();
    let clearance_errors: Vec<f64> = after
        .iter()
        .filter(|s| s.found.is_some())
        .filter_map(|s| {
            let t = s.target.as_ref()?;
            let c = pursuit_drone::control::clearance_m(ctx.focal_px, ctx.frame_h, t.height_m);
            Some((s.true_depth()? - c).abs())
        })
        .collect();
    let long = |r: &(usize, usize)| span(after, *r) >= cfg.min_gap_s;
    let lost_events = runs(after, |s| !s.locked())
        .into_iter()
        .filter(long)
        .count() as u32;
    let end_s = after.last().map_or(0.0, |s| s.time_s);
    let judged: Vec<(usize, usize)> = runs(after, |s| !s.visible(cfg))
        .into_iter()
        .filter(long)
        .filter(|&(_, b)| b < after.len() && after[b].time_s + cfg.reacquire_within_s <= end_s)
        .collect();
    let recovered = |&(_, b): &(usize, usize)| {
        let back = after[b].time_s;
        after[b..]
            .iter()
            .take_while(|s| s.time_s <= back + cfg.reacquire_within_s)
            .any(Sample::locked)
    };
    Score {
        acquired: first_true.is_some(),
        time_to_acquire_s: first_true.map(|s| s.time_s - first_visible.unwrap_or(0.0)),
        false_acquisitions,
        in_frame_ratio: ratio(&|s| s.visible(cfg)),
        lock_ratio: ratio(&Sample::locked),
        distance_error_mean_m: mean(&distance_errors),
        clearance_error_mean_m: mean(&clearance_errors),
        lost_events,
        reacquired: first_true.is_some() && judged.iter().all(recovered),
        min_distance_m: samples
            .iter()
            .filter_map(|s| s.target.as_ref().filter(|t| t.present))
            .map(|t| t.distance_m)
            .min_by(f64::total_cmp),
        geofence_violations: fence_excursions(samples, &ctx.fence),
        occlusions: judged.len() as u32,
        first_visible_s: first_visible,
        frames_after_acquisition: after.len(),
    }
}

fn fence_excursions(samples: &[Sample], fence: &FailsafeConfig) -> u32 {
    let outside = |s: &Sample| {
        let [x, y, z] = s.drone;
        failsafe::violation(fence, MapPoint::new(x, y), z) > 0.0
    };
    runs(samples, outside).len() as u32
}

#[cfg(test)]
mod tests;
