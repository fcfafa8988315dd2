//! `pursuit eval track` harness (evaluation.md): one-pass evaluation (OPE) of
//! every tracker on every sequence folder laid out like `shared/data/tracking/*`
//! (`img/` frames sorted by name, `groundtruth_rect.txt` with one 1-based
//! `x,y,w,h` per frame, `NaN` rows = not visible), with the OTB definitions of
//! IoU, success curve, AUC and precision, and fps measured inside the
//! tracker's `init` + `update` calls only.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use super::playback::load_frames;
use super::split::Split;
use crate::stats::{mean, sample_std};
use opencv::core::{Mat, Rect};
use opencv::prelude::*;
use plotters::prelude::*;
use pursuit_vision::tracker::{OpenCvKind, OpenCvTracker, Tracker};
use pursuit_vision::ttt::variants;
use serde::Serialize;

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

/// Why a sequence could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum SequenceError {
    /// A file could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A ground-truth line is not four numbers (or NaN).
    #[error("{path}:{line}: expected x,y,w,h, got {text:?}")]
    BadLine {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// The offending text.
        text: String,
    },
    /// Ground truth and frames disagree, or nothing is visible.
    #[error("{0}")]
    Layout(String),
}

/// An axis-aligned box in continuous 0-based pixel coordinates ([x, x + w)).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BoxF {
    /// Left edge.
    pub x: f64,
    /// Top edge.
    pub y: f64,
    /// Width.
    pub w: f64,
    /// Height.
    pub h: f64,
}

impl BoxF {
    /// A box from a published 1-based `x,y,w,h` (OTB: the top-left pixel is (1, 1)).
    pub fn from_one_based(v: [f64; 4]) -> Self {
        Self {
            x: v[0] - 1.0,
            y: v[1] - 1.0,
            w: v[2],
            h: v[3],
        }
    }

    /// A box from an integer rectangle.
    pub fn from_rect(r: Rect) -> Self {
        Self {
            x: r.x.into(),
            y: r.y.into(),
            w: r.width.into(),
            h: r.height.into(),
        }
    }

    /// The nearest integer rectangle (at least 1×1).
    pub fn to_rect(self) -> Rect {
        let (x, y) = (self.x.round() as i32, self.y.round() as i32);
        Rect::new(
            x,
            y,
            (self.w.round() as i32).max(1),
            (self.h.round() as i32).max(1),
        )
    }

    /// The box scaled by `s` (frames scaled to `--width`).
    pub fn scaled(self, s: f64) -> Self {
        Self {
            x: self.x * s,
            y: self.y * s,
            w: self.w * s,
            h: self.h * s,
        }
    }

    fn centre(self) -> (f64, f64) {
        (self.x + self.w / 2.0, self.y + self.h / 2.0)
    }
}

/// Intersection over union. The continuous form equals OTB's pixel-inclusive
/// form (right = x + w − 1, intersection = min(right) − max(left) + 1).
pub fn iou(a: BoxF, b: BoxF) -> f64 {
    let w = (a.x + a.w).min(b.x + b.w) - a.x.max(b.x);
    let h = (a.y + a.h).min(b.y + b.h) - a.y.max(b.y);
    if w <= 0.0 || h <= 0.0 {
        return 0.0;
    }
    let inter = w * h;
    let union = a.w * a.h + b.w * b.h - inter;
    if union > 0.0 {
        inter / union
    } else {
        0.0
    }
}

/// Distance between box centres (OTB centre = x + (w − 1)/2 in both boxes, so
/// the difference equals that of the continuous centres).
pub fn centre_error(a: BoxF, b: BoxF) -> f64 {
    let (p, q) = (a.centre(), b.centre());
    (p.0 - q.0).hypot(p.1 - q.1)
}

/// Parse a ground-truth file: one `x y w h` per line separated by commas,
/// tabs, semicolons or spaces, CRLF or LF, `NaN` (any case) for "not visible".
/// Blank lines are skipped only at the end of the file.
pub fn parse_groundtruth(text: &str, path: &Path) -> Result<Vec<Option<BoxF>>, SequenceError> {
    let lines: Vec<&str> = text.lines().map(str::trim).collect();
    let used = lines
        .iter()
        .rposition(|l| !l.is_empty())
        .map_or(0, |k| k + 1);
    lines[..used]
        .iter()
        .enumerate()
        .map(|(k, line)| {
            let bad = || SequenceError::BadLine {
                path: path.to_path_buf(),
                line: k + 1,
                text: line.to_string(),
            };
            let values: Vec<f64> = line
                .split(|c: char| c == ',' || c == ';' || c.is_whitespace())
                .filter(|s| !s.is_empty())
                .map(|s| s.parse::<f64>().map_err(|_| bad()))
                .collect::<Result<_, _>>()?;
            let v: [f64; 4] = values.try_into().map_err(|_| bad())?;
            let visible = v.iter().all(|x| x.is_finite()) && v[2] > 0.0 && v[3] > 0.0;
            Ok(visible.then(|| BoxF::from_one_based(v)))
        })
        .collect()
}

/// A sequence: its frames (sorted by file name) and one ground truth per frame.
#[derive(Debug, Clone)]
pub struct Sequence {
    /// Folder name.
    pub name: String,
    /// Frame files in order.
    pub frames: Vec<PathBuf>,
    /// Ground truth per frame (`None` = not visible), 0-based continuous pixels.
    pub truth: Vec<Option<BoxF>>,
}

impl Sequence {
    /// Load `dir` (`img/` + `groundtruth_rect.txt`).
    pub fn load(dir: &Path) -> Result<Self, SequenceError> {
        let io = |path: &Path| {
            let path = path.to_path_buf();
            move |source| SequenceError::Io { path, source }
        };
        let gt_path = dir.join("groundtruth_rect.txt");
        let text = std::fs::read_to_string(&gt_path).map_err(io(&gt_path))?;
        let truth = parse_groundtruth(&text, &gt_path)?;
        let img = dir.join("img");
        let mut frames: Vec<PathBuf> = std::fs::read_dir(&img)
            .map_err(io(&img))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| is_image(p))
            .collect();
        frames.sort();
        if frames.len() < truth.len() {
            let msg = format!(
                "{}: {} frames but {} ground-truth lines",
                dir.display(),
                frames.len(),
                truth.len()
            );
            return Err(SequenceError::Layout(msg));
        }
        frames.truncate(truth.len());
        let name = dir.file_name().map_or_else(
            || dir.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        );
        Ok(Self {
            name,
            frames,
            truth,
        })
    }

    /// Index of the first frame with a visible box (where OPE starts).
    pub fn start(&self) -> Option<usize> {
        self.truth.iter().position(Option::is_some)
    }
}

/// Whether `p` names an image file the evaluations read (jpg, jpeg, png, bmp).
pub fn is_image(p: &Path) -> bool {
    let ext = p
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    matches!(ext.as_deref(), Some("jpg" | "jpeg" | "png" | "bmp"))
}

/// The sequence folders under `data` (every sub-folder with a ground-truth
/// file), or only those named in `names`, sorted by name.
pub fn sequence_dirs(data: &Path, names: &[String]) -> anyhow::Result<Vec<PathBuf>> {
    if !names.is_empty() {
        return names
            .iter()
            .map(|n| {
                let dir = data.join(n);
                anyhow::ensure!(
                    dir.join("groundtruth_rect.txt").is_file(),
                    "{} is not a sequence",
                    dir.display()
                );
                Ok(dir)
            })
            .collect();
    }
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(data)
        .map_err(|e| anyhow::anyhow!("cannot read {}: {e}", data.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.join("groundtruth_rect.txt").is_file() && p.join("img").is_dir())
        .collect();
    dirs.sort();
    anyhow::ensure!(!dirs.is_empty(), "no sequences under {}", data.display());
    Ok(dirs)
}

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
    let mut ious = Vec::with_capacity(pred.len());
    let mut close = 0usize;
    let mut sizes = Vec::with_capacity(pred.len());
    for (k, p) in pred.iter().enumerate() {
        let Some(Some(gt)) = truth.get(start + k) else {
            continue;
        };
        let (v, e) = if k == 0 {
            (1.0, 0.0)
        } else {
            sizes.push(size_log_ratio(*gt, *p));
            (iou(*gt, *p), centre_error(*gt, *p))
        };
        ious.push(v);
        close += usize::from(e <= PRECISION_PX);
    }
    let n = ious.len().max(1) as f64;
    let mut curve = [0.0; THRESHOLDS];
    for (j, c) in curve.iter_mut().enumerate() {
        let t = j as f64 / (THRESHOLDS - 1) as f64;
        *c = ious.iter().filter(|&&v| v > t).count() as f64 / n;
    }
    SeqScore {
        frames: ious.len(),
        mean_iou: ious.iter().sum::<f64>() / n,
        curve,
        auc: curve.iter().sum::<f64>() / THRESHOLDS as f64,
        success_50: curve[(THRESHOLDS - 1) / 2],
        precision_20: close as f64 / n,
        size_log_ratio: mean(&sizes).unwrap_or(0.0),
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
fn attribute_row(tracker: &str, attribute: Attribute, results: &[ResultRow]) -> AttributeRow {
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
    let sequences = sequences.len();
    let n = frames.len().max(1) as f64;
    let mut curve = [0.0; THRESHOLDS];
    for (j, c) in curve.iter_mut().enumerate() {
        let t = j as f64 / (THRESHOLDS - 1) as f64;
        *c = frames.iter().filter(|f| f.0 > t).count() as f64 / n;
    }
    AttributeRow {
        tracker: tracker.to_string(),
        attribute,
        sequences,
        frames: frames.len(),
        auc: curve.iter().sum::<f64>() / THRESHOLDS as f64,
        success_50: curve[(THRESHOLDS - 1) / 2],
        precision_20: frames.iter().filter(|f| f.1 <= PRECISION_PX).count() as f64 / n,
        curve,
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

/// One curve of a success plot: label, AUC, curve.
type Curve<'a> = (&'a str, f64, &'a [f64; THRESHOLDS]);

/// Draw the success plot (OTB style): one curve per tracker, legend "name [AUC]"; with an
/// attribute breakdown in `report`, one more panel per attribute (frames of that attribute).
pub fn plot_success(path: &Path, report: &Report) -> anyhow::Result<()> {
    let overall: Vec<Curve> = report
        .summary
        .iter()
        .map(|r| (r.tracker.as_str(), r.auc, &r.curve))
        .collect();
    if report.attributes.is_empty() {
        let root = SVGBackend::new(path, (720, 540)).into_drawing_area();
        draw_curves(&root, "Success plots of OPE", overall, 22)?;
        root.present()?;
        return Ok(());
    }
    let root = SVGBackend::new(path, (1440, 810)).into_drawing_area();
    let panels = root.split_evenly((2, 3));
    draw_curves(&panels[0], "Success plots of OPE", overall, 18)?;
    for (a, area) in Attribute::ALL.iter().zip(&panels[1..]) {
        let rows: Vec<&AttributeRow> = report
            .attributes
            .iter()
            .filter(|r| r.attribute == *a)
            .collect();
        let frames = rows.first().map_or(0, |r| r.frames);
        let curves = rows
            .iter()
            .map(|r| (r.tracker.as_str(), r.auc, &r.curve))
            .collect();
        let title = format!("{} ({frames} frames)", a.name());
        draw_curves(area, &title, curves, 18)?;
    }
    root.present()?;
    Ok(())
}

/// Success curves on one drawing area, sorted by AUC, legend "name [AUC]".
fn draw_curves<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    mut rows: Vec<Curve>,
    font: u32,
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", font))
        .margin(14)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..1.0, 0.0..1.0)?;
    chart
        .configure_mesh()
        .x_desc("Overlap threshold")
        .y_desc("Success rate")
        .draw()?;
    rows.sort_by(|a, b| b.1.total_cmp(&a.1));
    for (k, (name, auc, curve)) in rows.iter().enumerate() {
        let colour = Palette99::pick(k).to_rgba();
        let points = curve
            .iter()
            .enumerate()
            .map(|(j, &v)| (j as f64 / (THRESHOLDS - 1) as f64, v));
        chart
            .draw_series(LineSeries::new(points, colour.stroke_width(2)))?
            .label(format!("{name} [{auc:.3}]"))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 16, y)], colour.stroke_width(2))
            });
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .border_style(BLACK)
        .background_style(WHITE)
        .draw()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn b(x: f64, y: f64, w: f64, h: f64) -> BoxF {
        BoxF { x, y, w, h }
    }

    #[test]
    fn parser_accepts_every_separator_crlf_and_nan() {
        let text = "1,2,3,4\r\n5\t6\t7\t8\r\nNaN,NaN,NaN,NaN\r\n9 10 11 12\r\n\r\n";
        let gt = parse_groundtruth(text, Path::new("gt")).unwrap();
        assert_eq!(gt.len(), 4);
        assert_eq!(gt[0], Some(b(0.0, 1.0, 3.0, 4.0)));
        assert_eq!(gt[1], Some(b(4.0, 5.0, 7.0, 8.0)));
        assert_eq!(gt[2], None);
        assert_eq!(gt[3], Some(b(8.0, 9.0, 11.0, 12.0)));
    }

    #[test]
    fn parser_reports_the_bad_line() {
        let err = parse_groundtruth("1,2,3,4\n1,2,x,4\n", Path::new("gt")).unwrap_err();
        assert!(
            matches!(err, SequenceError::BadLine { line: 2, .. }),
            "{err}"
        );
        assert!(parse_groundtruth("1,2,3\n", Path::new("gt")).is_err());
    }

    #[test]
    fn iou_matches_the_pixel_inclusive_form() {
        // OTB: [1..10] vs [6..15] in x, same y → 5/15.
        assert!((iou(b(0.0, 0.0, 10.0, 10.0), b(5.0, 0.0, 10.0, 10.0)) - 1.0 / 3.0).abs() < 1e-12);
        assert_eq!(iou(b(0.0, 0.0, 5.0, 5.0), b(10.0, 10.0, 5.0, 5.0)), 0.0);
        assert_eq!(iou(b(1.0, 1.0, 4.0, 4.0), b(1.0, 1.0, 4.0, 4.0)), 1.0);
    }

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
