//! The per-frame attributes of `--attributes` (small target, fast motion, scale change,
//! occlusion), read from the ground truth, and the scores pooled over each attribute's frames.

use serde::Serialize;

use super::score::Pooled;
use super::sequence::{centre_error, iou, BoxF};
use super::{ResultRow, THRESHOLDS};

/// Per-frame attributes from the ground truth (`--attributes`), so a failure mode shows as
/// a number. Thresholds are relative to the target or the frame, never to a sequence:
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Attribute {
    /// The target's side √(w·h) is under 1/20 of the frame width (32 px at 640 px): a
    /// template of a few hundred pixels.
    Small,
    /// The target's centre moved more than 0.3 of its side √(w·h) since the previous
    /// visible frame (UAV123 at 10 fps: a person crossing a third of a body per frame).
    Fast,
    /// The side √(w·h) is outside [2/3, 3/2] of the initial box's (an area ratio beyond
    /// 2.25): a fixed-size template no longer fits.
    Scale,
    /// Within [`OCCLUSION_AFTER`] frames after the ground truth marked the target not
    /// visible (NaN rows): the re-detection after an occlusion.
    Occlusion,
}

/// Frames after a not-visible run that count as [`Attribute::Occlusion`].
pub const OCCLUSION_AFTER: usize = 20;

impl Attribute {
    /// Every attribute, in report order.
    pub const ALL: [Self; 4] = [Self::Small, Self::Fast, Self::Scale, Self::Occlusion];

    /// The name used in the JSON and the plot.
    pub fn name(self) -> &'static str {
        match self {
            Self::Small => "small",
            Self::Fast => "fast",
            Self::Scale => "scale",
            Self::Occlusion => "occlusion",
        }
    }
}

/// The attributes of every frame of `truth` at frame width `width` (same index; invisible
/// frames and the start frame get none: they are not scored as attributes).
pub fn frame_attributes(truth: &[Option<BoxF>], start: usize, width: f64) -> Vec<Vec<Attribute>> {
    let side = |b: BoxF| (b.w * b.h).sqrt();
    let first = truth.get(start).copied().flatten().map(side);
    let mut out = vec![Vec::new(); truth.len()];
    let (mut prev, mut since_hidden) = (None::<BoxF>, None::<usize>);
    for (k, gt) in truth.iter().enumerate().skip(start) {
        let Some(b) = *gt else {
            since_hidden = Some(0);
            continue;
        };
        let s = side(b);
        let tags = &mut out[k];
        if k > start {
            if s < width / 20.0 {
                tags.push(Attribute::Small);
            }
            if prev.is_some_and(|p| centre_error(p, b) > 0.3 * s) {
                tags.push(Attribute::Fast);
            }
            if first.is_some_and(|f| f > 0.0 && !(2.0 / 3.0..=1.5).contains(&(s / f))) {
                tags.push(Attribute::Scale);
            }
            if since_hidden.is_some_and(|n| n < OCCLUSION_AFTER) {
                tags.push(Attribute::Occlusion);
            }
        }
        since_hidden = since_hidden.map(|n| n + 1);
        prev = Some(b);
    }
    out
}

/// One row of `attributes` in the JSON: the frames of one attribute pooled over the
/// split's sequences (a frame-weighted mean, since an attribute covers only some frames
/// of a sequence).
#[derive(Debug, Clone, Serialize)]
pub struct AttributeRow {
    /// Tracker name.
    pub tracker: String,
    /// The attribute.
    pub attribute: Attribute,
    /// Sequences with at least one frame of it.
    pub sequences: usize,
    /// Frames with it.
    pub frames: usize,
    /// Mean of the success curve over those frames.
    pub auc: f64,
    /// Share of those frames with IoU > 0.5.
    pub success_50: f64,
    /// Share of those frames with centre error ≤ 20 px.
    pub precision_20: f64,
    /// Success curve over those frames (for the plot).
    #[serde(skip)]
    pub curve: [f64; THRESHOLDS],
}

/// Pool the per-frame scores of `tracker`'s rows that carry `attribute`.
pub(super) fn attribute_row(
    tracker: &str,
    attribute: Attribute,
    results: &[ResultRow],
) -> AttributeRow {
    let mut frames = Vec::new();
    let mut sequences = std::collections::BTreeSet::new();
    for row in results.iter().filter(|r| r.tracker == tracker) {
        let before = frames.len();
        frames.extend(
            row.per_frame
                .iter()
                .filter(|f| f.attributes.contains(&attribute))
                .map(|f| (f.iou, f.error)),
        );
        if frames.len() > before {
            sequences.insert(row.sequence.as_str());
        }
    }
    let p = Pooled::of(&frames);
    AttributeRow {
        tracker: tracker.to_string(),
        attribute,
        sequences: sequences.len(),
        frames: frames.len(),
        auc: p.auc,
        success_50: p.success_50,
        precision_20: p.precision_20,
        curve: p.curve,
    }
}

/// One scored frame of a result: IoU, centre error and attributes (`--attributes`).
#[derive(Debug, Clone, PartialEq)]
pub struct FrameScore {
    /// IoU with the ground truth.
    pub iou: f64,
    /// Centre error, pixels at the evaluated width.
    pub error: f64,
    /// The frame's attributes.
    pub attributes: Vec<Attribute>,
}

/// The scored frames after the start frame of `pred` (frame `start + k`), with their
/// attributes from `tags` (see [`frame_attributes`]).
pub fn frame_scores(
    truth: &[Option<BoxF>],
    start: usize,
    pred: &[BoxF],
    tags: &[Vec<Attribute>],
) -> Vec<FrameScore> {
    pred.iter()
        .enumerate()
        .skip(1)
        .filter_map(|(k, p)| {
            let gt = truth.get(start + k).copied().flatten()?;
            Some(FrameScore {
                iou: iou(gt, *p),
                error: centre_error(gt, *p),
                attributes: tags.get(start + k).cloned().unwrap_or_default(),
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::track::b;
    use crate::eval::track::score::score;

    #[test]
    fn attributes_follow_size_motion_scale_and_hidden_frames() {
        let truth = vec![
            Some(b(100.0, 100.0, 40.0, 40.0)),
            Some(b(102.0, 100.0, 40.0, 40.0)),
            Some(b(120.0, 100.0, 40.0, 40.0)),
            None,
            Some(b(130.0, 110.0, 20.0, 20.0)),
            Some(b(121.0, 100.0, 90.0, 90.0)),
        ];
        let tags = frame_attributes(&truth, 0, 640.0);
        assert!(tags[0].is_empty(), "the start frame is not scored");
        assert!(tags[1].is_empty(), "{:?}", tags[1]);
        assert_eq!(tags[2], vec![Attribute::Fast], "moved 18 px, side 40");
        assert!(tags[3].is_empty(), "hidden");
        assert_eq!(
            tags[4],
            vec![Attribute::Small, Attribute::Scale, Attribute::Occlusion],
            "side 20 < 32, half the first, right after a hidden frame"
        );
        assert_eq!(
            tags[5],
            vec![Attribute::Fast, Attribute::Scale, Attribute::Occlusion]
        );
    }

    #[test]
    fn an_attribute_row_pools_only_its_frames() {
        let row = |tracker: &str, sequence: &str, per_frame: Vec<FrameScore>| ResultRow {
            tracker: tracker.into(),
            sequence: sequence.into(),
            start: 0,
            score: score(&[Some(b(0.0, 0.0, 1.0, 1.0))], 0, &[b(0.0, 0.0, 1.0, 1.0)]),
            fps: 1.0,
            tracked: 1,
            seconds: 1.0,
            per_frame,
        };
        let f = |iou, error, attributes: &[Attribute]| FrameScore {
            iou,
            error,
            attributes: attributes.to_vec(),
        };
        let results = vec![
            row(
                "a",
                "s",
                vec![f(0.9, 1.0, &[Attribute::Small]), f(0.0, 50.0, &[])],
            ),
            row("a", "t", vec![f(0.0, 30.0, &[Attribute::Small])]),
            row("a", "t", vec![f(0.0, 30.0, &[Attribute::Small])]),
            row("b", "s", vec![f(1.0, 0.0, &[Attribute::Small])]),
        ];
        let r = attribute_row("a", Attribute::Small, &results);
        assert_eq!(
            (r.sequences, r.frames),
            (2, 3),
            "two sequences, one run twice"
        );
        assert_eq!((r.success_50, r.precision_20), (1.0 / 3.0, 1.0 / 3.0));
        let none = attribute_row("a", Attribute::Fast, &results);
        assert_eq!((none.sequences, none.frames, none.auc), (0, 0, 0.0));
    }
}
