//! `pursuit eval track` harness (evaluation.md): one-pass evaluation (OPE) of
//! every tracker on every sequence folder laid out like `shared/data/tracking/*`
//! (`img/` frames sorted by name, `groundtruth_rect.txt` with one 1-based
//! `x,y,w,h` per frame, `NaN` rows = not visible), with the OTB definitions of
//! IoU, success curve, AUC and precision, and fps measured inside the
//! tracker's `init` + `update` calls only.
//!
//! Its parts:
//! - `sequence`: the folders, their ground truth and the box geometry;
//! - `score`: one run's scores;
//! - `attributes`: the per-frame attributes and their pooled scores;
//! - `plot`: the success plot.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use opencv::core::Mat;
use opencv::prelude::*;
use pursuit_vision::tracker::{OpenCvKind, OpenCvTracker, Tracker};
use pursuit_vision::ttt::variants;
use serde::Serialize;

use super::playback::load_frames;
use super::split::Split;
use crate::stats::{mean, sample_std};

mod attributes;
mod plot;
mod score;
mod sequence;

use attributes::attribute_row;
pub use attributes::{
    frame_attributes, frame_scores, Attribute, AttributeRow, FrameScore, OCCLUSION_AFTER,
};
pub use plot::plot_success;
pub use score::{score, SeqScore};
pub use sequence::{
    centre_error, iou, is_image, parse_groundtruth, sequence_dirs, BoxF, Sequence, SequenceError,
};

/// Success-curve thresholds t = 0, 0.05, …, 1.0 (21 values, OTB).
pub const THRESHOLDS: usize = 21;
/// Centre-error threshold of the precision score, in pixels at the evaluated width.
pub const PRECISION_PX: f64 = 20.0;

/// Most starts per sequence (`--starts`): the exact box and its 8 shifted copies.
pub const MAX_STARTS: usize = 9;

/// Shift of a perturbed start, in sides √(w·h) of the first box (evaluation.md §2.1). OTB's
/// spatial robustness evaluation shifts by 10 % to test a tracker against a sloppy start;
/// here the shift only has to be large enough to take a different path through the
/// tracker's threshold decisions (a scale step taken or not, a template learned or not), so
/// that the spread over starts shows how much of one run's AUC is the run's luck, while
/// the task stays the one the sequence poses.
pub const START_SHIFT: f64 = 0.05;

/// The initial box of start `k` (0 = the ground truth's; 1–8 = shifted by [`START_SHIFT`]
/// sides in the eight compass directions, 45° apart, east first).
pub fn start_box(init: BoxF, k: usize) -> BoxF {
    if k == 0 {
        return init;
    }
    let side = (init.w * init.h).sqrt();
    let angle = (k - 1) as f64 * std::f64::consts::FRAC_PI_4;
    BoxF {
        x: init.x + START_SHIFT * side * angle.cos(),
        y: init.y + START_SHIFT * side * angle.sin(),
        ..init
    }
}

/// Every tracker the binary knows, in report order: the TTT variants, then OpenCV's.
pub fn tracker_names() -> Vec<String> {
    let ttt = variants::all().into_iter().map(|(n, _)| n.to_string());
    ttt.chain(OpenCvKind::ALL.iter().map(|k| k.name().to_string()))
        .collect()
}

/// A fresh tracker by name (`ttt`, `ttt111`, `ttt-...`, `kcf`, `csrt`, `mil`).
pub fn make_tracker(name: &str) -> anyhow::Result<Box<dyn Tracker>> {
    if let Some(tracker) = variants::tracker(name) {
        return Ok(tracker?);
    }
    match OpenCvKind::ALL.into_iter().find(|k| k.name() == name) {
        Some(kind) => Ok(Box::new(OpenCvTracker::new(kind))),
        None => anyhow::bail!(
            "unknown tracker {name:?}; known: {}",
            tracker_names().join(", ")
        ),
    }
}

/// Run `tracker` over `frames` from `init` (OPE). Returns the predicted boxes
/// (the init box first) and the time spent inside `init` + `update`.
pub fn run_ope(
    tracker: &mut dyn Tracker,
    frames: &[Mat],
    init: BoxF,
    mut tick: impl FnMut(),
) -> anyhow::Result<(Vec<BoxF>, Duration)> {
    let Some(first) = frames.first() else {
        anyhow::bail!("no frames")
    };
    let t0 = Instant::now();
    tracker.init(first, init.to_rect())?;
    let mut spent = t0.elapsed();
    let mut pred = vec![init];
    tick();
    for frame in &frames[1..] {
        let t = Instant::now();
        let out = tracker.update(frame)?;
        spent += t.elapsed();
        pred.push(BoxF::from_rect(out.bbox));
        tick();
    }
    Ok((pred, spent))
}

/// The validation split: sequence folder names, chosen before any tracker was scored on
/// them, by what the unseen footage holds (issue: drone views with small, fast targets and
/// several-fold scale change): two of the newer UAV123 sequences (a cyclist; a wakeboarder)
/// and one older one (a wakeboarder whose side changes 2.3-fold). Sequences from one
/// setting stay on one side (the UAV123 wakeboard sequences share the boat and lake), so
/// nothing tuned on dev has seen the val scenes. Folders of another data set of the same
/// layout are all `dev` unless they carry one of these names.
pub const VALIDATION: [&str; 3] = [
    "UAV123_10fps_bike1",
    "UAV123_10fps_wakeboard3",
    "UAV123_10fps_wakeboard4",
];

/// Whether the sequence folder called `name` is a validation sequence.
pub fn in_validation(name: &str) -> bool {
    VALIDATION.contains(&name)
}

/// One row of `results` in the JSON.
#[derive(Debug, Clone, Serialize)]
pub struct ResultRow {
    /// Tracker name.
    pub tracker: String,
    /// Sequence name.
    pub sequence: String,
    /// Which start ([`start_box`]; 0 = the ground truth's box).
    pub start: usize,
    /// The scores.
    #[serde(flatten)]
    pub score: SeqScore,
    /// Frames given to the tracker / time inside its calls.
    pub fps: f64,
    #[serde(skip)]
    tracked: usize,
    #[serde(skip)]
    seconds: f64,
    /// Per scored frame (for the attribute breakdown).
    #[serde(skip)]
    per_frame: Vec<FrameScore>,
}

/// One row of `summary`: means over sequences and starts, fps over all frames.
#[derive(Debug, Clone, Serialize)]
pub struct SummaryRow {
    /// Tracker name.
    pub tracker: String,
    /// Number of sequences.
    pub sequences: usize,
    /// Mean AUC.
    pub auc: f64,
    /// With several starts: the standard deviation over starts of the mean AUC of one start
    /// (how far one run's AUC may land from another's).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub auc_spread: Option<f64>,
    /// Mean success at 0.5.
    pub success_50: f64,
    /// Mean precision at 20 px.
    pub precision_20: f64,
    /// Mean of the rows' [`SeqScore::size_log_ratio`].
    pub size_log_ratio: f64,
    /// All frames / all tracker time.
    pub fps: f64,
    /// Mean success curve (for the plot).
    #[serde(skip)]
    pub curve: [f64; THRESHOLDS],
}

/// The whole report (the stable JSON of evaluation.md).
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// `--width` (0 = frames unscaled).
    pub width: i32,
    /// `--starts`: runs per tracker and sequence, from [`start_box`] 0, 1, ….
    pub starts: usize,
    /// `--zoom`, when given: the scene's size at a sequence's end over its start.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub zoom: Option<f64>,
    /// `--split`, when given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub split: Option<Split>,
    /// Per tracker and sequence.
    pub results: Vec<ResultRow>,
    /// Per tracker.
    pub summary: Vec<SummaryRow>,
    /// Per tracker and attribute (`--attributes`; absent without it).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub attributes: Vec<AttributeRow>,
}

/// What [`evaluate`] runs: the frame width and the optional parts of the report.
#[derive(Debug, Clone, Copy, Default)]
pub struct EvalOptions {
    /// Scale frames down to this width when wider (`--width`).
    pub width: Option<i32>,
    /// The split the sequences were chosen by (only recorded in the report).
    pub split: Option<Split>,
    /// Add the per-attribute breakdown (`--attributes`).
    pub attributes: bool,
    /// Runs per tracker and sequence (`--starts`, 1..=[`MAX_STARTS`]; 0 counts as 1).
    pub starts: usize,
    /// Shrink or grow the scene over each sequence to this times its start size (`--zoom`,
    /// [`super::playback`]).
    pub zoom: Option<f64>,
}

/// Evaluate `trackers` on `dirs` (OpenCV single-threaded).
pub fn evaluate(
    dirs: &[PathBuf],
    trackers: &[String],
    opts: EvalOptions,
) -> anyhow::Result<Report> {
    let width = opts.width;
    let starts = opts.starts.max(1);
    anyhow::ensure!(
        starts <= MAX_STARTS,
        "--starts must be 1..={MAX_STARTS}, got {starts}"
    );
    opencv::core::set_num_threads(1)?;
    for name in trackers {
        make_tracker(name)?;
    }
    let seqs: Vec<Sequence> = dirs
        .iter()
        .map(|d| Sequence::load(d))
        .collect::<Result<_, _>>()?;
    let total: usize = seqs
        .iter()
        .map(|s| s.frames.len() - s.start().unwrap_or(s.frames.len()))
        .sum();
    let bar = super::report::progress((total * trackers.len() * starts) as u64, "track");
    let mut results = Vec::new();
    for seq in &seqs {
        let Some(start) = seq.start() else {
            bar.println(format!("{}: no visible ground truth, skipped", seq.name));
            continue;
        };
        let loaded = load_frames(seq, start, width, opts.zoom)?;
        // Indexed like `seq.truth`: the frames before the start stay unplayed.
        let truth: Vec<Option<BoxF>> = std::iter::repeat_n(None, start)
            .chain(loaded.truth.iter().copied())
            .collect();
        let frame_width = loaded.frames.first().map_or(0, |f| f.cols());
        let tags = frame_attributes(&truth, start, f64::from(frame_width));
        let init = truth[start].ok_or_else(|| anyhow::anyhow!("no start box"))?;
        for name in trackers {
            bar.set_message(format!("{name} {}", seq.name));
            for k in 0..starts {
                let mut tracker = make_tracker(name)?;
                let first = start_box(init, k);
                let (pred, spent) =
                    run_ope(tracker.as_mut(), &loaded.frames, first, || bar.inc(1))?;
                let seconds = spent.as_secs_f64();
                results.push(ResultRow {
                    tracker: name.clone(),
                    sequence: seq.name.clone(),
                    start: k,
                    score: score(&truth, start, &pred),
                    fps: pred.len() as f64 / seconds.max(1e-9),
                    tracked: pred.len(),
                    seconds,
                    per_frame: frame_scores(&truth, start, &pred, &tags),
                });
            }
        }
    }
    bar.finish_and_clear();
    let summary = trackers.iter().map(|t| summarise(t, &results)).collect();
    let attributes = if opts.attributes {
        trackers
            .iter()
            .flat_map(|t| Attribute::ALL.map(|a| attribute_row(t, a, &results)))
            .collect()
    } else {
        Vec::new()
    };
    Ok(Report {
        width: width.unwrap_or(0),
        starts,
        zoom: opts.zoom,
        split: opts.split,
        results,
        summary,
        attributes,
    })
}

/// The standard deviation over starts of each start's mean AUC over its sequences; `None`
/// with one start.
fn start_spread(rows: &[&ResultRow]) -> Option<f64> {
    let mut by_start: std::collections::BTreeMap<usize, Vec<f64>> = Default::default();
    for r in rows {
        by_start.entry(r.start).or_default().push(r.score.auc);
    }
    let means: Vec<f64> = by_start.values().filter_map(|a| mean(a)).collect();
    sample_std(&means)
}

fn summarise(tracker: &str, results: &[ResultRow]) -> SummaryRow {
    let rows: Vec<&ResultRow> = results.iter().filter(|r| r.tracker == tracker).collect();
    let n = rows.len().max(1) as f64;
    let over_rows = |f: &dyn Fn(&ResultRow) -> f64| rows.iter().map(|r| f(r)).sum::<f64>() / n;
    let mut curve = [0.0; THRESHOLDS];
    for (j, c) in curve.iter_mut().enumerate() {
        *c = over_rows(&|r| r.score.curve[j]);
    }
    let frames: usize = rows.iter().map(|r| r.tracked).sum();
    let seconds: f64 = rows.iter().map(|r| r.seconds).sum();
    let sequences: std::collections::BTreeSet<&str> =
        rows.iter().map(|r| r.sequence.as_str()).collect();
    SummaryRow {
        tracker: tracker.to_string(),
        sequences: sequences.len(),
        auc: over_rows(&|r| r.score.auc),
        auc_spread: start_spread(&rows),
        success_50: over_rows(&|r| r.score.success_50),
        precision_20: over_rows(&|r| r.score.precision_20),
        size_log_ratio: over_rows(&|r| r.score.size_log_ratio),
        fps: frames as f64 / seconds.max(1e-9),
        curve,
    }
}

/// A box from its corner and size (tests).
#[cfg(test)]
fn b(x: f64, y: f64, w: f64, h: f64) -> BoxF {
    BoxF { x, y, w, h }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_splits_partition_the_sequences() {
        for name in VALIDATION {
            assert!(in_validation(name), "{name}");
        }
        for name in ["OTB_Crossing", "UAV123_10fps_person11", "any_other_folder"] {
            assert!(!in_validation(name), "{name}");
        }
    }

    #[test]
    fn starts_are_the_box_and_eight_distinct_shifts_of_a_twentieth_side() {
        let init = b(100.0, 50.0, 16.0, 64.0);
        assert_eq!(start_box(init, 0), init);
        let shifted: Vec<BoxF> = (1..MAX_STARTS).map(|k| start_box(init, k)).collect();
        for (k, s) in shifted.iter().enumerate() {
            let moved = ((s.x - init.x).powi(2) + (s.y - init.y).powi(2)).sqrt();
            assert!(
                (moved - 0.05 * 32.0).abs() < 1e-9,
                "start {}: {moved}",
                k + 1
            );
            assert_eq!((s.w, s.h), (init.w, init.h), "same size");
            for t in &shifted[k + 1..] {
                assert!((s.x - t.x).abs() + (s.y - t.y).abs() > 0.5, "{s:?} {t:?}");
            }
        }
        assert!((start_box(init, 1).x - 101.6).abs() < 1e-9, "east first");
    }

    #[test]
    fn the_spread_is_over_each_starts_mean_and_absent_for_one_start() {
        let row = |start, auc| ResultRow {
            tracker: "a".into(),
            sequence: format!("s{auc}"),
            start,
            score: SeqScore {
                auc,
                ..score(&[Some(b(0.0, 0.0, 1.0, 1.0))], 0, &[b(0.0, 0.0, 1.0, 1.0)])
            },
            fps: 1.0,
            tracked: 1,
            seconds: 1.0,
            per_frame: Vec::new(),
        };
        // Start 0 averages 0.5 over two sequences, start 1 averages 0.7: sd √0.02.
        let rows = [row(0, 0.4), row(0, 0.6), row(1, 0.6), row(1, 0.8)];
        let refs: Vec<&ResultRow> = rows.iter().collect();
        let spread = start_spread(&refs).unwrap();
        assert!((spread - 0.02f64.sqrt()).abs() < 1e-12, "{spread}");
        assert_eq!(start_spread(&refs[..2]), None);
        let s = summarise("a", &rows);
        assert!((s.auc - 0.6).abs() < 1e-12);
        assert_eq!(s.sequences, 3, "s0.4, s0.6, s0.8");
    }
}
