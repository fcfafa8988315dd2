//! `pursuit eval track` harness (evaluation.md): one-pass evaluation (OPE) of
//! every tracker on every sequence folder laid out like `shared/data/tracking/*`
//! (`img/` frames sorted by name, `groundtruth_rect.txt` with one 1-based
//! `x,y,w,h` per frame, `NaN` rows = not visible), with the OTB definitions of
//! IoU, success curve, AUC and precision, and fps measured inside the
//! tracker's `init` + `update` calls only.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use opencv::core::{Mat, Rect, Size};
use opencv::prelude::*;
use opencv::{imgcodecs, imgproc};
use plotters::prelude::*;
use pursuit_vision::tracker::{OpenCvKind, OpenCvTracker, Tracker};
use pursuit_vision::ttt::variants;
use serde::Serialize;

/// Success-curve thresholds t = 0, 0.05, …, 1.0 (21 values, OTB).
pub const THRESHOLDS: usize = 21;
/// Centre-error threshold of the precision score, in pixels at the evaluated width.
pub const PRECISION_PX: f64 = 20.0;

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
}

/// Score predictions `pred[k]` for frame `start + k` against `truth` with the OTB
/// rules: the start frame counts as IoU 1 and centre error 0; frames whose
/// truth is `None` are not scored.
pub fn score(truth: &[Option<BoxF>], start: usize, pred: &[BoxF]) -> SeqScore {
    let mut ious = Vec::with_capacity(pred.len());
    let mut close = 0usize;
    for (k, p) in pred.iter().enumerate() {
        let Some(Some(gt)) = truth.get(start + k) else {
            continue;
        };
        let (v, e) = if k == 0 {
            (1.0, 0.0)
        } else {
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

/// Frames of a sequence decoded and scaled to at most `width` pixels wide, with the factor.
pub struct LoadedFrames {
    /// BGR frames from the start frame on.
    pub frames: Vec<Mat>,
    /// Scale applied to frames and boxes (≤ 1).
    pub scale: f64,
}

/// Decode frames `start..` of `seq`, scaled down to `width` when wider.
pub fn load_frames(
    seq: &Sequence,
    start: usize,
    width: Option<i32>,
) -> anyhow::Result<LoadedFrames> {
    let mut frames = Vec::with_capacity(seq.frames.len() - start);
    let mut scale = 1.0;
    for path in &seq.frames[start..] {
        let img = imgcodecs::imread(path, imgcodecs::IMREAD_COLOR)?;
        anyhow::ensure!(!img.empty(), "cannot decode {}", path.display());
        let frame = match width {
            Some(w) if img.cols() > w => {
                scale = f64::from(w) / f64::from(img.cols());
                let size = Size::new(w, (f64::from(img.rows()) * scale).round() as i32);
                let mut out = Mat::default();
                imgproc::resize(&img, &mut out, size, 0.0, 0.0, imgproc::INTER_AREA)?;
                out
            }
            _ => img,
        };
        frames.push(frame);
    }
    Ok(LoadedFrames { frames, scale })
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

/// One row of `results` in the JSON.
#[derive(Debug, Clone, Serialize)]
pub struct ResultRow {
    /// Tracker name.
    pub tracker: String,
    /// Sequence name.
    pub sequence: String,
    /// The scores.
    #[serde(flatten)]
    pub score: SeqScore,
    /// Frames given to the tracker / time inside its calls.
    pub fps: f64,
    #[serde(skip)]
    tracked: usize,
    #[serde(skip)]
    seconds: f64,
}

/// One row of `summary`: means over sequences, fps over all frames.
#[derive(Debug, Clone, Serialize)]
pub struct SummaryRow {
    /// Tracker name.
    pub tracker: String,
    /// Number of sequences.
    pub sequences: usize,
    /// Mean AUC.
    pub auc: f64,
    /// Mean success at 0.5.
    pub success_50: f64,
    /// Mean precision at 20 px.
    pub precision_20: f64,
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
    /// Per tracker and sequence.
    pub results: Vec<ResultRow>,
    /// Per tracker.
    pub summary: Vec<SummaryRow>,
}

/// Evaluate `trackers` on `dirs` at `width` (OpenCV single-threaded).
pub fn evaluate(
    dirs: &[PathBuf],
    trackers: &[String],
    width: Option<i32>,
) -> anyhow::Result<Report> {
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
    let bar = super::report::progress((total * trackers.len()) as u64, "track");
    let mut results = Vec::new();
    for seq in &seqs {
        let Some(start) = seq.start() else {
            bar.println(format!("{}: no visible ground truth, skipped", seq.name));
            continue;
        };
        let loaded = load_frames(seq, start, width)?;
        let truth: Vec<Option<BoxF>> = seq
            .truth
            .iter()
            .map(|b| b.map(|b| b.scaled(loaded.scale)))
            .collect();
        for name in trackers {
            bar.set_message(format!("{name} {}", seq.name));
            let mut tracker = make_tracker(name)?;
            let init = truth[start].ok_or_else(|| anyhow::anyhow!("no start box"))?;
            let (pred, spent) = run_ope(tracker.as_mut(), &loaded.frames, init, || bar.inc(1))?;
            let seconds = spent.as_secs_f64();
            results.push(ResultRow {
                tracker: name.clone(),
                sequence: seq.name.clone(),
                score: score(&truth, start, &pred),
                fps: pred.len() as f64 / seconds.max(1e-9),
                tracked: pred.len(),
                seconds,
            });
        }
    }
    bar.finish_and_clear();
    let summary = trackers.iter().map(|t| summarise(t, &results)).collect();
    Ok(Report {
        width: width.unwrap_or(0),
        results,
        summary,
    })
}

fn summarise(tracker: &str, results: &[ResultRow]) -> SummaryRow {
    let rows: Vec<&ResultRow> = results.iter().filter(|r| r.tracker == tracker).collect();
    let n = rows.len().max(1) as f64;
    let mean = |f: &dyn Fn(&ResultRow) -> f64| rows.iter().map(|r| f(r)).sum::<f64>() / n;
    let mut curve = [0.0; THRESHOLDS];
    for (j, c) in curve.iter_mut().enumerate() {
        *c = mean(&|r| r.score.curve[j]);
    }
    let frames: usize = rows.iter().map(|r| r.tracked).sum();
    let seconds: f64 = rows.iter().map(|r| r.seconds).sum();
    SummaryRow {
        tracker: tracker.to_string(),
        sequences: rows.len(),
        auc: mean(&|r| r.score.auc),
        success_50: mean(&|r| r.score.success_50),
        precision_20: mean(&|r| r.score.precision_20),
        fps: frames as f64 / seconds.max(1e-9),
        curve,
    }
}

/// Draw the success plot (OTB style): one curve per tracker, legend "name [AUC]".
pub fn plot_success(path: &Path, summary: &[SummaryRow]) -> anyhow::Result<()> {
    let root = SVGBackend::new(path, (720, 540)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption("Success plots of OPE", ("sans-serif", 22))
        .margin(14)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..1.0, 0.0..1.0)?;
    chart
        .configure_mesh()
        .x_desc("Overlap threshold")
        .y_desc("Success rate")
        .draw()?;
    let mut rows: Vec<&SummaryRow> = summary.iter().collect();
    rows.sort_by(|a, b| b.auc.total_cmp(&a.auc));
    for (k, row) in rows.iter().enumerate() {
        let colour = Palette99::pick(k).to_rgba();
        let points = row
            .curve
            .iter()
            .enumerate()
            .map(|(j, &v)| (j as f64 / (THRESHOLDS - 1) as f64, v));
        chart
            .draw_series(LineSeries::new(points, colour.stroke_width(2)))?
            .label(format!("{} [{:.3}]", row.tracker, row.auc))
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
    root.present()?;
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
    }
}
