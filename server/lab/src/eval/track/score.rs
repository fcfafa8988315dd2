//! One run's scores against the ground truth: the success curve, AUC, success at ½ IoU,
//! precision at 20 px and the box's size ratio (OTB rules; evaluation.md §2.1).

use serde::Serialize;

use super::sequence::{centre_error, iou, BoxF};
use super::{PRECISION_PX, THRESHOLDS};
use crate::stats::mean;

/// Scores of one tracker on one sequence.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SeqScore {
    /// Scored frames (visible ground truth from the start frame on).
    pub frames: usize,
    /// Mean IoU over the scored frames (the start frame counts as 1).
    pub mean_iou: f64,
    /// Success curve at t = 0, 0.05, …, 1 (share of frames with IoU > t).
    #[serde(skip)]
    pub curve: [f64; THRESHOLDS],
    /// Mean of the success curve.
    pub auc: f64,
    /// The success curve at t = 0.5.
    pub success_50: f64,
    /// Share of frames with centre error ≤ 20 px.
    pub precision_20: f64,
    /// Mean over the scored frames after the start of ln(√(w·h) / √(w_gt·h_gt)): how much
    /// larger (> 0) or smaller (< 0) than the truth the box is, whatever its position. The
    /// failure mode IoU alone hides: a tracker that keeps the centre but lets its box shrink
    /// onto the target's core scores a high precision_20 and a low success_50 (vision.md
    /// §3.5). 0 without such frames.
    pub size_log_ratio: f64,
}

/// ln of the ratio of `p`'s geometric-mean side to `gt`'s (0 for an empty box).
fn size_log_ratio(gt: BoxF, p: BoxF) -> f64 {
    let (a, b) = (p.w * p.h, gt.w * gt.h);
    if a > 0.0 && b > 0.0 {
        0.5 * (a / b).ln()
    } else {
        0.0
    }
}

/// Score predictions `pred[k]` for frame `start + k` against `truth` with the OTB
/// rules: the start frame counts as IoU 1 and centre error 0; frames whose
/// truth is `None` are not scored.
pub fn score(truth: &[Option<BoxF>], start: usize, pred: &[BoxF]) -> SeqScore {
    let mut frames = Vec::with_capacity(pred.len());
    let mut sizes = Vec::with_capacity(pred.len());
    for (k, p) in pred.iter().enumerate() {
        let Some(Some(gt)) = truth.get(start + k) else {
            continue;
        };
        if k == 0 {
            frames.push((1.0, 0.0));
        } else {
            sizes.push(size_log_ratio(*gt, *p));
            frames.push((iou(*gt, *p), centre_error(*gt, *p)));
        }
    }
    let p = Pooled::of(&frames);
    SeqScore {
        frames: frames.len(),
        mean_iou: p.mean_iou,
        curve: p.curve,
        auc: p.auc,
        success_50: p.success_50,
        precision_20: p.precision_20,
        size_log_ratio: mean(&sizes).unwrap_or(0.0),
    }
}

/// The OTB scores of a set of scored frames, each its (IoU, centre error px): of one run
/// ([`score`]) or of one attribute's frames pooled over runs.
pub(super) struct Pooled {
    /// Mean IoU.
    pub mean_iou: f64,
    /// At t = 0, 0.05, …, 1 the share of frames with IoU above t.
    pub curve: [f64; THRESHOLDS],
    /// The curve's mean.
    pub auc: f64,
    /// The curve at t = ½.
    pub success_50: f64,
    /// Share of frames with centre error ≤ [`PRECISION_PX`].
    pub precision_20: f64,
}

impl Pooled {
    /// The scores of `frames` (all 0 when there are none).
    pub(super) fn of(frames: &[(f64, f64)]) -> Self {
        let n = frames.len().max(1) as f64;
        let share = |keep: &dyn Fn(&(f64, f64)) -> bool| {
            frames.iter().filter(|f| keep(f)).count() as f64 / n
        };
        let curve: [f64; THRESHOLDS] = std::array::from_fn(|j| {
            let t = j as f64 / (THRESHOLDS - 1) as f64;
            share(&|f| f.0 > t)
        });
        Self {
            mean_iou: frames.iter().map(|f| f.0).sum::<f64>() / n,
            curve,
            auc: curve.iter().sum::<f64>() / THRESHOLDS as f64,
            success_50: curve[(THRESHOLDS - 1) / 2],
            precision_20: share(&|f| f.1 <= PRECISION_PX),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::track::b;

    #[test]
    fn score_counts_the_start_frame_as_one_and_skips_invisible_frames() {
        let truth = vec![
            None,
            Some(b(0.0, 0.0, 10.0, 10.0)),
            None,
            Some(b(0.0, 0.0, 10.0, 10.0)),
        ];
        let pred = vec![
            b(50.0, 50.0, 10.0, 10.0),
            b(0.0, 0.0, 1.0, 1.0),
            b(5.0, 0.0, 10.0, 10.0),
        ];
        let s = score(&truth, 1, &pred);
        assert_eq!(s.frames, 2);
        assert!((s.mean_iou - (1.0 + 1.0 / 3.0) / 2.0).abs() < 1e-12);
        assert_eq!(s.curve[0], 1.0);
        assert_eq!(s.success_50, 0.5);
        assert_eq!(s.precision_20, 1.0);
        assert_eq!(s.curve[THRESHOLDS - 1], 0.0, "IoU > 1 never holds");
        // The one scored frame after the start has the truth's size (the 1×1 box falls on an
        // invisible frame).
        assert_eq!(s.size_log_ratio, 0.0);
    }

    #[test]
    fn the_size_ratio_is_signed_and_ignores_the_position() {
        let truth = vec![Some(b(0.0, 0.0, 10.0, 20.0)); 3];
        let at = |x: f64, s: f64| b(x, 0.0, 10.0 * s, 20.0 * s);
        let grown = score(&truth, 0, &[at(0.0, 1.0), at(300.0, 2.0), at(-50.0, 2.0)]);
        assert!((grown.size_log_ratio - 2f64.ln()).abs() < 1e-12);
        let shrunk = score(&truth, 0, &[at(0.0, 1.0), at(0.0, 0.5), at(7.0, 0.5)]);
        assert!((shrunk.size_log_ratio + 2f64.ln()).abs() < 1e-12);
        assert_eq!(
            grown.precision_20,
            1.0 / 3.0,
            "the far boxes miss the centre"
        );
    }
}
