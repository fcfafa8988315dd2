//! `pursuit eval detect` harness (evaluation.md): GHD (the faithful `ghd` and
//! the `ghd-...` variants) against OpenCV's HOG people detector and the Haar
//! upper-body cascade, on any folder laid out like `persons/ccp`
//! (`photos/`, `labels/`, `labels.json`, `index.json`).
//!
//! Boxes in `index.json` are 0-based with inclusive extent; they are
//! converted to half-open pixel boxes before any IoU. Template purity uses the
//! part rules in `index.json` → `conventions`: a label listed for both the
//! upper and the lower body (a one-piece garment) counts as upper body only on
//! rows above `mid_height_y`.

use std::collections::{BTreeMap, HashSet};
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{anyhow, Context};
use opencv::core::{Mat, Rect, Size, Vector};
use opencv::imgcodecs;
use opencv::objdetect::{CascadeClassifier, HOGDescriptor};
use opencv::prelude::*;
use pursuit_vision::ghd::{Ghd, GhdConfig, Region, StageTimes};
use serde::{Deserialize, Serialize};

use super::report::read_image;
use super::report::{bar_chart, progress, BarGroup};
use super::split::Split;
use crate::stats::{mean, percentile};
use indicatif::ProgressBar;

/// Names of the two OpenCV baselines.
pub const BASELINES: [&str; 2] = ["hog", "haar"];

/// The detectors a run without `--detectors` compares: the GHD variants, then the baselines.
pub fn known_detectors() -> Vec<String> {
    with_baselines(GhdConfig::variants())
}

/// Every detector name `--detectors` takes: also the station's live-frame GHD
/// ([`GhdConfig::cut_cnn_frames`], for `--frames`).
pub fn nameable_detectors() -> Vec<String> {
    with_baselines(GhdConfig::named())
}

fn with_baselines(ghd: Vec<GhdConfig>) -> Vec<String> {
    let mut v: Vec<String> = ghd.into_iter().map(|c| c.name).collect();
    v.extend(BASELINES.iter().map(|s| s.to_string()));
    v
}

/// Whether the photo with id `image` is a validation photo (`--split val`): every third
/// photo by number (CCP 0003, 0006, …, 0099: 33 of 100), spread over the collection so dev
/// and val hold the same mix of garments, poses and streets. A non-numeric id is `dev`.
pub fn in_validation(image: &str) -> bool {
    image.parse::<u32>().is_ok_and(|n| n % 3 == 0)
}

/// Ground truth of one image.
#[derive(Debug, Clone)]
pub struct Truth {
    /// Image id (file stem).
    pub image: String,
    /// Photo path.
    pub photo: PathBuf,
    /// Label map path.
    pub labels: PathBuf,
    /// Person box (half-open pixels).
    pub person: Option<Region>,
    /// Head box.
    pub head: Option<Region>,
    /// Upper-body box.
    pub upper: Option<Region>,
    /// Rows below this split one-piece garments into lower body.
    pub mid_height_y: f64,
}

/// A labelled data set: its images and the label ids that count as upper body.
#[derive(Debug, Clone)]
pub struct Dataset {
    /// Images in id order.
    pub images: Vec<Truth>,
    /// Label ids that are always upper body.
    pub upper_ids: HashSet<u8>,
    /// Label ids that are upper body only above mid-height (one-piece garments).
    pub split_ids: HashSet<u8>,
}

#[derive(Deserialize)]
struct IndexFile {
    conventions: Conventions,
    images: BTreeMap<String, IndexImage>,
}

#[derive(Deserialize)]
struct Conventions {
    upper_body_labels: Vec<String>,
    lower_body_labels: Vec<String>,
}

#[derive(Deserialize)]
struct IndexImage {
    person_bbox: Option<[f64; 4]>,
    head_bbox: Option<[f64; 4]>,
    upper_body_bbox: Option<[f64; 4]>,
    mid_height_y: Option<f64>,
}

/// An inclusive 0-based `[x, y, w, h]` box (w = x_max − x_min + 1) as a half-open region.
fn inclusive_box(b: Option<[f64; 4]>) -> Option<Region> {
    b.map(|[x, y, w, h]| Region::new(x, y, w, h))
}

fn read_json<T: for<'de> Deserialize<'de>>(path: &Path) -> anyhow::Result<T> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("cannot parse {}", path.display()))
}

impl Dataset {
    /// Load `dir` (laid out like `persons/ccp`).
    pub fn load(dir: &Path) -> anyhow::Result<Self> {
        let index: IndexFile = read_json(&dir.join("index.json"))?;
        let names: BTreeMap<String, String> = read_json(&dir.join("labels.json"))?;
        let id_of = |name: &String| -> Vec<u8> {
            names
                .iter()
                .filter(|(_, n)| *n == name)
                .filter_map(|(id, _)| id.parse().ok())
                .collect()
        };
        let lower: HashSet<&String> = index.conventions.lower_body_labels.iter().collect();
        let (mut upper_ids, mut split_ids) = (HashSet::new(), HashSet::new());
        for name in &index.conventions.upper_body_labels {
            let target = if lower.contains(name) {
                &mut split_ids
            } else {
                &mut upper_ids
            };
            target.extend(id_of(name));
        }
        let images = index
            .images
            .into_iter()
            .map(|(id, im)| {
                let person = inclusive_box(im.person_bbox);
                Truth {
                    photo: dir.join("photos").join(format!("{id}.jpg")),
                    labels: dir.join("labels").join(format!("{id}.png")),
                    mid_height_y: im
                        .mid_height_y
                        .or(person.map(|p| p.y + p.h / 2.0))
                        .unwrap_or(f64::MAX),
                    image: id,
                    person,
                    head: inclusive_box(im.head_bbox),
                    upper: inclusive_box(im.upper_body_bbox),
                }
            })
            .collect();
        Ok(Self {
            images,
            upper_ids,
            split_ids,
        })
    }

    /// Share of the pixels of `square` (clipped to the label map) that carry an upper-body label.
    pub fn purity(&self, truth: &Truth, labels: &Mat, square: &Region) -> anyhow::Result<f64> {
        let (w, h) = (labels.cols().max(0) as usize, labels.rows().max(0) as usize);
        let (x0, y0, x1, y1) = square.pixel_bounds(w, h);
        let (mut upper, mut total) = (0usize, 0usize);
        for y in y0..y1 {
            let row = labels.at_row::<u8>(y as i32)?;
            for &v in &row[x0..x1] {
                total += 1;
                let split_ok = self.split_ids.contains(&v) && (y as f64) < truth.mid_height_y;
                if self.upper_ids.contains(&v) || split_ok {
                    upper += 1;
                }
            }
        }
        Ok(if total > 0 {
            upper as f64 / total as f64
        } else {
            0.0
        })
    }
}

/// One detector's boxes for one image (input pixels).
#[derive(Debug, Clone, Default)]
struct Found {
    person: Option<Region>,
    upper: Option<Region>,
    head: Option<Region>,
    template: Option<Region>,
    stages: Option<StageTimes>,
}

/// Which boxes a detector reports at all (a missing kind is not scored).
#[derive(Debug, Clone, Copy)]
struct Reports {
    person: bool,
    upper: bool,
    head: bool,
    template: bool,
}

enum Detector {
    Ghd(Box<Ghd>),
    Hog(Box<HOGDescriptor>),
    Haar(Box<CascadeClassifier>),
}

fn rect_region(r: Rect) -> Region {
    Region::new(r.x as f64, r.y as f64, r.width as f64, r.height as f64)
}

impl Detector {
    fn new(name: &str, extra: &[GhdConfig]) -> anyhow::Result<Self> {
        let own = extra.iter().find(|c| c.name == name).cloned();
        if let Some(cfg) = own.or_else(|| GhdConfig::by_name(name)) {
            return Ok(Self::Ghd(Box::new(Ghd::new(cfg)?)));
        }
        match name {
            "hog" => {
                let mut hog = HOGDescriptor::default()?;
                hog.set_svm_detector(HOGDescriptor::get_default_people_detector()?);
                Ok(Self::Hog(Box::new(hog)))
            }
            "haar" => {
                let path = Path::new("/usr/share/opencv4/haarcascades/haarcascade_upperbody.xml");
                Ok(Self::Haar(Box::new(
                    pursuit_vision::ghd::face::load_cascade(path)?,
                )))
            }
            other => Err(anyhow!(
                "unknown detector {other:?}; known: {}",
                nameable_detectors().join(",")
            )),
        }
    }

    fn reports(&self) -> Reports {
        match self {
            Self::Ghd(_) => Reports {
                person: true,
                upper: true,
                head: true,
                template: true,
            },
            Self::Hog(_) => Reports {
                person: true,
                upper: false,
                head: false,
                template: false,
            },
            Self::Haar(_) => Reports {
                person: false,
                upper: true,
                head: false,
                template: false,
            },
        }
    }

    /// The detector on a live frame: GHD as acquisition runs it (candidates
    /// only, [`Ghd::detect_candidates`]), the baselines as on a photo.
    fn run_frame(&mut self, img: &Mat) -> anyhow::Result<Option<StageTimes>> {
        match self {
            Self::Ghd(g) => Ok(Some(g.detect_candidates(img)?.times)),
            _ => self.run(img).map(|f| f.stages),
        }
    }

    fn run(&mut self, img: &Mat) -> anyhow::Result<Found> {
        Ok(match self {
            Self::Ghd(g) => {
                let d = g.detect(img)?;
                let p = d.best.map(|c| c.parts);
                Found {
                    person: p.map(|p| p.person),
                    upper: p.map(|p| p.upper_body),
                    head: p.map(|p| p.head),
                    template: p.map(|p| p.template),
                    stages: Some(d.times),
                }
            }
            Self::Hog(hog) => {
                let (mut rects, mut weights) = (Vector::<Rect>::new(), Vector::<f64>::new());
                hog.detect_multi_scale_weights_def(img, &mut rects, &mut weights)?;
                let best = rects
                    .iter()
                    .zip(weights.iter())
                    .max_by(|a, b| a.1.total_cmp(&b.1));
                Found {
                    person: best.map(|(r, _)| rect_region(r)),
                    ..Found::default()
                }
            }
            Self::Haar(c) => {
                let (mut rects, mut counts) = (Vector::<Rect>::new(), Vector::<i32>::new());
                c.detect_multi_scale2(
                    img,
                    &mut rects,
                    &mut counts,
                    1.1,
                    3,
                    0,
                    Size::new(0, 0),
                    Size::new(0, 0),
                )?;
                let best = rects.iter().zip(counts.iter()).max_by_key(|(_, n)| *n);
                Found {
                    upper: best.map(|(r, _)| rect_region(r)),
                    ..Found::default()
                }
            }
        })
    }
}

/// Per-image result (evaluation.md field names).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ImageResult {
    /// Detector name.
    pub detector: String,
    /// Image id.
    pub image: String,
    /// Whether the detector reported anything.
    pub found: bool,
    /// IoU with the person box (None when the detector gives none or the truth is null).
    pub person_iou: Option<f64>,
    /// IoU with the upper-body box.
    pub upper_iou: Option<f64>,
    /// IoU with the head box.
    pub head_iou: Option<f64>,
    /// Share of template pixels with an upper-body label (GHD only).
    pub template_purity: Option<f64>,
    /// Milliseconds spent in the detector.
    pub ms: f64,
    /// GHD's time per stage (extra field; None for the baselines).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stages: Option<StageTimes>,
}

/// Per-detector summary (evaluation.md field names).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Summary {
    /// Detector name.
    pub detector: String,
    /// Images evaluated.
    pub images: usize,
    /// Share of images with a detection.
    pub found_rate: f64,
    /// Share of scored images with person IoU ≥ 0.5.
    pub person_hit_50: Option<f64>,
    /// Share of scored images with upper-body IoU ≥ 0.5.
    pub upper_hit_50: Option<f64>,
    /// Mean template purity.
    pub template_purity_mean: Option<f64>,
    /// Median milliseconds per image.
    pub ms_median: f64,
    /// Median milliseconds per GHD stage (extra field; None for the baselines).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stages_ms_median: Option<StageTimes>,
    /// Median milliseconds per 640×360 frame of `--frames` (extra field: the
    /// speed target of evaluation.md is per frame, not per photo).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frame_ms_median: Option<f64>,
    /// 90th percentile of the milliseconds per frame (extra field): the
    /// frames where someone is a candidate and gets a body and a graph cut,
    /// which the median of mostly empty frames hides.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frame_ms_p90: Option<f64>,
    /// Median milliseconds per GHD stage on those frames (extra field).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frame_stages_ms_median: Option<StageTimes>,
}

/// The whole `pursuit eval detect` output.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Report {
    /// Per image and detector.
    pub results: Vec<ImageResult>,
    /// Per detector.
    pub summary: Vec<Summary>,
    /// The split the photos were chosen by (`--split`; absent: every photo).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub split: Option<Split>,
}

/// IoU of a reported box with the truth, None when either side is not scored.
fn score(reported: bool, found: Option<Region>, truth: Option<Region>) -> Option<f64> {
    match (reported, truth) {
        (true, Some(t)) => Some(found.map(|f| f.iou(&t)).unwrap_or(0.0)),
        _ => None,
    }
}

fn evaluate_image(
    name: &str,
    det: &mut Detector,
    data: &Dataset,
    t: &Truth,
) -> anyhow::Result<ImageResult> {
    let img = read_image(&t.photo, imgcodecs::IMREAD_COLOR)?;
    let start = Instant::now();
    let found = det.run(&img)?;
    let ms = start.elapsed().as_secs_f64() * 1e3;
    let rep = det.reports();
    let template_purity = match (rep.template, found.template) {
        (true, Some(sq)) => {
            Some(data.purity(t, &read_image(&t.labels, imgcodecs::IMREAD_GRAYSCALE)?, &sq)?)
        }
        (true, None) => Some(0.0),
        _ => None,
    };
    Ok(ImageResult {
        detector: name.to_string(),
        image: t.image.clone(),
        found: found.person.is_some() || found.upper.is_some(),
        person_iou: score(rep.person, found.person, t.person),
        upper_iou: score(rep.upper, found.upper, t.upper),
        head_iou: score(rep.head, found.head, t.head),
        template_purity,
        ms,
        stages: found.stages,
    })
}

fn hit_rate(v: &[Option<f64>]) -> Option<f64> {
    let scored: Vec<f64> = v
        .iter()
        .flatten()
        .map(|&x| if x >= 0.5 { 1.0 } else { 0.0 })
        .collect();
    mean(&scored)
}

/// The nearest-rank `p` quantile of `v` (0 for none): a time one frame
/// really took. Not [`crate::bench::percentile`], which interpolates between
/// ranks: over 27–81 timed frames, where a few frames pay a graph cut, an
/// interpolated p90 would report a time between a cut frame and an empty one.
fn nearest_rank(v: &[f64], p: f64) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    let rank = (p.clamp(0.0, 1.0) * v.len() as f64).ceil() as usize;
    v.get(rank.max(1) - 1).copied().unwrap_or(0.0)
}

/// The median of `v` (the mean of the middle pair for an even count; 0 for none).
fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    percentile(&v, 50.0).unwrap_or(0.0)
}

/// Summarise one detector's per-image results.
pub fn summarise(detector: &str, rs: &[ImageResult]) -> Summary {
    let purities: Vec<f64> = rs.iter().filter_map(|r| r.template_purity).collect();
    Summary {
        detector: detector.to_string(),
        images: rs.len(),
        found_rate: mean(
            &rs.iter()
                .map(|r| f64::from(u8::from(r.found)))
                .collect::<Vec<_>>(),
        )
        .unwrap_or(0.0),
        person_hit_50: hit_rate(&rs.iter().map(|r| r.person_iou).collect::<Vec<_>>()),
        upper_hit_50: hit_rate(&rs.iter().map(|r| r.upper_iou).collect::<Vec<_>>()),
        template_purity_mean: mean(&purities),
        ms_median: median(rs.iter().map(|r| r.ms).collect()),
        stages_ms_median: stage_medians(rs.iter().filter_map(|r| r.stages.as_ref())),
        frame_ms_median: None,
        frame_ms_p90: None,
        frame_stages_ms_median: None,
    }
}

/// Median of every stage time.
fn stage_medians<'a>(times: impl Iterator<Item = &'a StageTimes>) -> Option<StageTimes> {
    let st: Vec<&StageTimes> = times.collect();
    if st.is_empty() {
        return None;
    }
    let m = |f: fn(&StageTimes) -> f64| median(st.iter().map(|t| f(t)).collect());
    Some(StageTimes {
        prepare_ms: m(|t| t.prepare_ms),
        gradients_ms: m(|t| t.gradients_ms),
        blobs_ms: m(|t| t.blobs_ms),
        faces_ms: m(|t| t.faces_ms),
        cases_ms: m(|t| t.cases_ms),
        body_ms: m(|t| t.body_ms),
        refine_ms: m(|t| t.refine_ms),
    })
}

/// Time `det` on every frame as the station runs it on live video (after one
/// untimed warm-up run) and put the medians into `summary`.
fn time_frames(
    det: &mut Detector,
    frames: &[Mat],
    summary: &mut Summary,
    bar: &ProgressBar,
) -> anyhow::Result<()> {
    let Some(first) = frames.first() else {
        return Ok(());
    };
    det.run_frame(first)?;
    let mut ms = Vec::with_capacity(frames.len());
    let mut stages = Vec::with_capacity(frames.len());
    for f in frames {
        let start = Instant::now();
        let times = det.run_frame(f)?;
        ms.push(start.elapsed().as_secs_f64() * 1e3);
        stages.extend(times);
        bar.inc(1);
    }
    summary.frame_ms_p90 = Some(nearest_rank(&ms, 0.9));
    summary.frame_ms_median = Some(median(ms));
    summary.frame_stages_ms_median = stage_medians(stages.iter());
    Ok(())
}

/// Run `detectors` (all known when empty) over the data set in `dir`; each of
/// `extra` (GHD configs read from files, say) runs as one more detector under its name.
/// Each detector is also timed on `frames` (none: no frame timing). With `split`, only
/// that split's photos are scored ([`in_validation`]).
pub fn evaluate(
    dir: &Path,
    detectors: &[String],
    extra: &[GhdConfig],
    frames: &[Mat],
    split: Option<Split>,
) -> anyhow::Result<Report> {
    let mut data = Dataset::load(dir)?;
    if let Some(split) = split {
        data.images.retain(|t| split.keeps(in_validation(&t.image)));
        anyhow::ensure!(
            !data.images.is_empty(),
            "no photo of split {split:?} in {}",
            dir.display()
        );
    }
    let mut names = if detectors.is_empty() && extra.is_empty() {
        known_detectors()
    } else {
        detectors.to_vec()
    };
    // A config also named in `detectors` runs once.
    for c in extra {
        if !names.contains(&c.name) {
            names.push(c.name.clone());
        }
    }
    let mut results = Vec::new();
    let mut summary = Vec::new();
    for name in &names {
        let mut det = Detector::new(name, extra)?;
        let bar = progress((data.images.len() + frames.len()) as u64, name);
        let mut mine = Vec::with_capacity(data.images.len());
        for t in &data.images {
            mine.push(
                evaluate_image(name, &mut det, &data, t)
                    .with_context(|| format!("{name} on {}", t.image))?,
            );
            bar.inc(1);
        }
        let mut s = summarise(name, &mine);
        time_frames(&mut det, frames, &mut s, &bar)
            .with_context(|| format!("{name} on the frames"))?;
        bar.finish_and_clear();
        summary.push(s);
        results.extend(mine);
    }
    Ok(Report {
        results,
        summary,
        split,
    })
}

/// Per-detector bars of found rate, hit rates and template purity.
pub fn plot(report: &Report, path: &Path) -> anyhow::Result<()> {
    let groups: Vec<BarGroup> = report
        .summary
        .iter()
        .map(|s| BarGroup {
            name: s.detector.clone(),
            bars: vec![
                ("found".into(), s.found_rate),
                ("person ≥ 0.5".into(), s.person_hit_50.unwrap_or(0.0)),
                ("upper ≥ 0.5".into(), s.upper_hit_50.unwrap_or(0.0)),
                (
                    "template purity".into(),
                    s.template_purity_mean.unwrap_or(0.0),
                ),
            ],
        })
        .collect();
    bar_chart(path, "pursuit eval detect", &groups)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_p90_of_frame_times_is_the_nearest_rank() {
        let ms: Vec<f64> = (1..=10).rev().map(f64::from).collect();
        assert_eq!(nearest_rank(&ms, 0.9), 9.0);
        assert_eq!(nearest_rank(&ms[..1], 0.9), 10.0);
        assert_eq!(nearest_rank(&[], 0.9), 0.0);
        let mut with_cut = vec![12.0; 17];
        with_cut.extend([60.0, 100.0, 105.0]);
        assert_eq!(
            nearest_rank(&with_cut, 0.9),
            60.0,
            "2 of 20 slow frames stay above it"
        );
    }

    fn r(detector: &str, found: bool, upper: Option<f64>, ms: f64) -> ImageResult {
        ImageResult {
            detector: detector.into(),
            image: "x".into(),
            found,
            person_iou: None,
            upper_iou: upper,
            head_iou: None,
            template_purity: None,
            ms,
            stages: None,
        }
    }

    #[test]
    fn summary_counts_hits_only_over_scored_images() {
        let rs = vec![
            r("a", true, Some(0.6), 3.0),
            r("a", false, Some(0.0), 1.0),
            r("a", true, None, 2.0),
        ];
        let s = summarise("a", &rs);
        assert_eq!(s.images, 3);
        assert!((s.found_rate - 2.0 / 3.0).abs() < 1e-12);
        assert_eq!(s.upper_hit_50, Some(0.5));
        assert_eq!(s.person_hit_50, None);
        assert_eq!(s.ms_median, 2.0);
    }

    #[test]
    fn inclusive_boxes_keep_their_pixel_count() {
        // [x, y, w, h] with w = x_max − x_min + 1 covers exactly w columns.
        let b = inclusive_box(Some([3.0, 4.0, 10.0, 5.0])).unwrap_or_default();
        assert_eq!(b.pixel_bounds(100, 100), (3, 4, 13, 9));
    }

    #[test]
    fn every_third_photo_by_number_is_a_validation_photo() {
        let val: Vec<u32> = (1..=100)
            .filter(|n| in_validation(&format!("{n:04}")))
            .collect();
        assert_eq!(val.len(), 33);
        assert_eq!((val[0], val[32]), (3, 99));
        assert!(!in_validation("0100") && !in_validation("photo"));
    }

    #[test]
    fn unknown_detector_is_an_error() {
        assert!(Detector::new("nope", &[]).is_err());
    }
}
