//! GHD — gradient-based, training-free human detection (vision.md §2).
//!
//! From one image (a photo of the target or a live frame) GHD finds people as
//! a head over a pair of shoulders, lays out the body from proportions,
//! segments head / upper body / lower body and cuts the target template (the
//! largest square centred in the upper body) that acquisition and the tracker
//! use (§4). Four stages, one module each:
//!
//! 1. [`gradients`] — eight max-pooled gradient maps with folded orientation;
//! 2. [`blobs`], [`face`], [`cases`] — curve-template blobs, Haar faces and the
//!    four-case probability model;
//! 3. [`body`] — gap template and the eleven blocks;
//! 4. [`figure`], [`template`] — outlines, filling, segmentation, template.
//!
//! Work happens at a working size (long side ≤ 640 px); boxes are mapped back
//! to the input's pixels, masks stay at the working size ([`Detection::scale`]).

pub mod blobs;
pub mod body;
pub mod cases;
mod check;
pub mod confidence;
pub mod cut;
pub mod face;
pub mod figure;
pub mod geom;
pub mod gradients;
mod model_file;
pub mod mtcnn;
pub mod person;
pub mod plausible;
pub mod skin;
pub mod template;
pub mod variants;

use std::path::PathBuf;
use std::sync::Mutex;
use std::time::Instant;

use opencv::core::{Mat, Size, CV_8U};
use opencv::imgproc;
use opencv::prelude::*;
use serde::{Deserialize, Serialize};

pub use cases::Case;
pub use geom::{Mask, Plane, Region};
pub use person::Parts;

use blobs::{BlobConfig, BlobResult};
use body::BodyConfig;
use cases::{face_cases, head_shoulder, Hypothesis, PairTable, Scene};
use check::{check, check_some, count, ordered, whole, UNIT};
use cut::{CutConfig, HeadAnchor};
use face::{FaceConfig, FaceDetector};
use figure::FigureConfig;
use gradients::{Gradients, ScaledMap};
use mtcnn::Mtcnn;
use person::Person;

/// Why GHD could not run.
#[derive(Debug, thiserror::Error)]
pub enum GhdError {
    /// The Haar cascade file is missing or not a cascade.
    #[error("Haar cascade not found or unreadable: {path} (install opencv-data or set the cascade directory)")]
    CascadeMissing {
        /// The path that was tried.
        path: PathBuf,
    },
    /// A network file of the CNN face detector is missing or unreadable.
    #[error("face detector model not found or unreadable: {path} (`make deps` installs it, or set the model directory)")]
    ModelMissing {
        /// The path that was tried.
        path: PathBuf,
    },
    /// The input is not an 8-bit 1-, 3- or 4-channel image.
    #[error("unsupported image: {0}")]
    InvalidImage(String),
    /// A face detector could not run: an MTCNN model gave outputs of another shape than its
    /// stages read, or a detector's lock was poisoned by a panic on another thread.
    #[error("face detector failed: {0}")]
    FaceDetector(String),
    /// OpenCV failed.
    #[error("OpenCV: {0}")]
    OpenCv(#[from] opencv::Error),
    /// A setting out of its range ([`GhdConfig::validate`]): the message names the
    /// field's path, the allowed range and the given value, e.g. `ghd.cut.models:
    /// Relearnt iterations must be ≥ 1, got 0`.
    #[error("GHD config: {0}")]
    Config(String),
}

impl GhdError {
    /// A [`GhdError::Config`] of a sub-config with `prefix` put before its field's path
    /// (`omega_step: …` within `ghd.blobs` is `ghd.blobs.omega_step: …`); other errors
    /// unchanged.
    pub(crate) fn within(self, prefix: &str) -> GhdError {
        match self {
            GhdError::Config(m) => GhdError::Config(format!("{prefix}.{m}")),
            other => other,
        }
    }
}

/// The shortest working long side [`GhdConfig::validate`] accepts: the coarsest scaled
/// map (blocks of 24 px, vision.md §2.1) holds one 3×3 curve-template window (§2.2)
/// only from three blocks.
pub const MIN_WORKING_LONG_SIDE: u32 = 3 * gradients::STEPS[gradients::STEPS.len() - 1] as u32;

/// The longest working long side: vision.md §2 works at a long side of at most 640 px.
pub const MAX_WORKING_LONG_SIDE: u32 = 640;

/// Every tunable of GHD (vision.md §2), one typed config. `Default` is the station's variant;
/// [`GhdConfig::faithful`] is the pipeline exactly as specified. `pursuit eval detect` scores
/// every named variant ([`GhdConfig::variants`]); the current table is in docs/results.md.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct GhdConfig {
    /// Variant name shown by the evaluation (`ghd` = the faithful pipeline).
    pub name: String,
    /// Long side of the working image in pixels (spec: ≤ 640), from
    /// [`MIN_WORKING_LONG_SIDE`] to [`MAX_WORKING_LONG_SIDE`].
    pub working_long_side: u32,
    /// Candidates at or above this probability are reported (spec default 0.3).
    pub min_probability: f64,
    /// At most this many candidates get a body and a figure.
    pub max_candidates: usize,
    /// Pair hypotheses below this probability are dropped early (speed only, so at
    /// most `min_probability`: a higher floor would drop reported candidates).
    pub hypothesis_floor: f64,
    /// Blob filtering (§2.2).
    pub blobs: BlobConfig,
    /// Face detector (§2.2).
    pub face: FaceConfig,
    /// The pair table of the four-case model (§2.2, reconstructed).
    pub pairs: PairTable,
    /// Body estimation (§2.3).
    pub body: BodyConfig,
    /// Figure extraction (§2.4).
    pub figure: FigureConfig,
    /// Upper body by graph cut (`ghd-cut`); None = faithful.
    pub cut: Option<CutConfig>,
    /// A face-backed hypothesis, when one reaches `min_probability`, beats
    /// every head-and-shoulder pair (false = faithful: the most probable
    /// wins). Why: the cascade is tuned for precision, while curve blobs
    /// also fire on background arches; see [`GhdConfig::cut`].
    pub prefer_faces: bool,
    /// Among the preferred face-backed hypotheses ([`GhdConfig::prefer_faces`])
    /// of at least this probability, the one with the largest face ranks
    /// first (None = by probability). Why: a photo of the target is framed
    /// on them, so their face is the largest; people behind them have
    /// smaller faces, and MTCNN scores every clear face ≈ 1, so its score
    /// does not tell them apart (on CCP a passer-by's small face can score
    /// a hair above the subject's). The floor keeps false faces out of the
    /// contest: MTCNN's false faces score clearly lower than its true ones,
    /// and ranking by size alone lets a larger false face win. On live
    /// frames this orders the candidates, all of which the acquisition
    /// still compares.
    pub largest_face_first: Option<f64>,
}

impl GhdConfig {
    /// Every tunable in its meaningful range, or [`GhdError::Config`] naming the first
    /// one that is not (`ghd.blobs.omega_step: must be > 0 and finite, got 0`). Each
    /// sub-config checks its own fields ([`BlobConfig::validate`],
    /// [`FaceConfig::validate`], [`PairTable::validate`], [`BodyConfig::validate`],
    /// [`FigureConfig::validate`], [`CutConfig::validate`]); every check fails NaN.
    /// [`Ghd::new`] runs it before it loads anything, so a bad config fails there
    /// instead of being clamped, looping or failing in OpenCV later.
    pub fn validate(&self) -> Result<(), GhdError> {
        self.validate_fields().map_err(|e| e.within("ghd"))
    }

    /// [`GhdConfig::validate`] with paths relative to the config.
    fn validate_fields(&self) -> Result<(), GhdError> {
        let long_side = (MIN_WORKING_LONG_SIDE.into(), MAX_WORKING_LONG_SIDE.into());
        whole("working_long_side", "", self.working_long_side, long_side)?;
        check("min_probability", self.min_probability, UNIT)?;
        count("max_candidates", self.max_candidates)?;
        check("hypothesis_floor", self.hypothesis_floor, UNIT)?;
        let (floor, min) = (self.hypothesis_floor, self.min_probability);
        let got = format!("{floor} > min_probability {min}");
        ordered("hypothesis_floor", floor <= min, "≤ min_probability", got)?;
        check_some("largest_face_first", self.largest_face_first, UNIT)?;
        self.blobs.validate().map_err(|e| e.within("blobs"))?;
        self.face.validate().map_err(|e| e.within("face"))?;
        self.pairs.validate().map_err(|e| e.within("pairs"))?;
        self.body
            .validate(&self.blobs)
            .map_err(|e| e.within("body"))?;
        self.figure.validate().map_err(|e| e.within("figure"))?;
        match &self.cut {
            Some(c) => c.validate().map_err(|e| e.within("cut")),
            None => Ok(()),
        }
    }
}

impl Default for GhdConfig {
    /// The variant the station uses, on the target's photo and on live
    /// frames: `ghd-cut-cnn`, the best one both on photos and in
    /// every mission (`pursuit mission --scenario drone/scenarios/NAME.toml
    /// --headless`). `ghd-cut-cnn-pure` scores higher on CCP, but its pure
    /// template changes the square the depth estimate is calibrated on (see
    /// [`GhdConfig::cut_skin_pure`]).
    fn default() -> Self {
        Self::cut_cnn()
    }
}

/// One detected person.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// Probability of the winning explanation.
    pub probability: f64,
    /// Which of the four cases won.
    pub case: Case,
    /// Part boxes in the input image's pixels.
    pub parts: Parts,
    /// Segmentation at the working size: 0 none, 1 head, 2 upper body, 3 lower body.
    pub mask: Mask,
    /// The hypothesis it came from (working pixels).
    pub hypothesis: Hypothesis,
    /// Body and figure layers (working pixels).
    pub person: Person,
    /// Garment mask of the graph-cut variant (working pixels, 255 = garment).
    pub garment: Option<Mask>,
}

/// Wall time per stage of one `detect` call, milliseconds.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct StageTimes {
    /// Scaling and grey conversion.
    pub prepare_ms: f64,
    /// Gradients and the eight scaled maps.
    pub gradients_ms: f64,
    /// Curve templates, filling, ω retry.
    pub blobs_ms: f64,
    /// The face search (Haar cascades or MTCNN, whichever the config asks for).
    pub faces_ms: f64,
    /// Four-case model and candidate selection.
    pub cases_ms: f64,
    /// Body estimation, figure extraction, parts.
    pub body_ms: f64,
    /// Upper-body refinement of the improved variants (garment growing, graph
    /// cut); included in `body_ms`, 0 for the faithful pipeline.
    #[serde(default)]
    pub refine_ms: f64,
}

/// Intermediate layers of one `detect` call (working pixels).
#[derive(Debug, Clone, Default)]
pub struct DebugLayers {
    /// Full-resolution gradients of the working image.
    pub gradients: Gradients,
    /// The eight scaled maps.
    pub maps: Vec<ScaledMap>,
    /// Blobs, curve hits and the final ω.
    pub blobs: BlobResult,
    /// Regions the face detector (Haar cascades or MTCNN) searched.
    pub face_regions: Vec<Region>,
    /// Faces found.
    pub faces: Vec<face::Face>,
}

/// The result of GHD on one image.
#[derive(Debug, Clone)]
pub struct Detection {
    /// The most probable person (the default for a photo), if any hypothesis formed.
    pub best: Option<Candidate>,
    /// Every person at or above `min_probability`, most probable first.
    pub candidates: Vec<Candidate>,
    /// Input pixels per working pixel (≥ 1).
    pub scale: f64,
    /// Working image size (w, h).
    pub working_size: (usize, usize),
    /// Stage timings.
    pub times: StageTimes,
    /// Intermediate layers.
    pub debug: DebugLayers,
}

/// A ready-to-run detector: the config and the loaded face detector.
#[derive(Debug)]
pub struct Ghd {
    cfg: GhdConfig,
    faces: FaceFinder,
    /// The face search on live frames ([`FaceConfig::for_frames`] of `cfg.face`).
    frames_face: FaceConfig,
}

/// The face detector a config asks for; only that one is loaded (a CNN
/// config needs no cascade file).
#[derive(Debug)]
enum FaceFinder {
    /// The Haar cascades of vision.md §2.2.
    Cascades {
        /// The frontal cascade ([`FaceConfig::cascade_file`]).
        frontal: Box<Mutex<FaceDetector>>,
        /// The fallback cascade ([`FaceConfig::fallback_cascade_file`]), if configured.
        fallback: Option<Box<Mutex<FaceDetector>>>,
    },
    /// MTCNN ([`FaceConfig::cnn`]).
    Cnn(Mutex<Mtcnn>),
}

impl FaceFinder {
    fn new(fc: &FaceConfig) -> Result<Self, GhdError> {
        if let Some(c) = &fc.cnn {
            return Ok(Self::Cnn(Mutex::new(Mtcnn::new(c)?)));
        }
        let fallback = match &fc.fallback_cascade_file {
            Some(file) => {
                let profile = FaceConfig {
                    cascade_file: file.clone(),
                    ..fc.clone()
                };
                Some(Box::new(Mutex::new(FaceDetector::new(&profile)?)))
            }
            None => None,
        };
        Ok(Self::Cascades {
            frontal: Box::new(Mutex::new(FaceDetector::new(fc)?)),
            fallback,
        })
    }
}

fn ms_since(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// The working-size colour (BGR) and grey images and the scale factor, or an
/// error for unsupported input.
fn prepare(image: &Mat, long_side: u32) -> Result<(Mat, Mat, f64), GhdError> {
    let (w, h) = (image.cols(), image.rows());
    if w <= 0 || h <= 0 {
        return Err(GhdError::InvalidImage("empty image".into()));
    }
    if image.depth() != CV_8U {
        return Err(GhdError::InvalidImage(format!(
            "depth {} (need 8-bit)",
            image.depth()
        )));
    }
    let mut bgr = Mat::default();
    match image.channels() {
        1 => imgproc::cvt_color_def(image, &mut bgr, imgproc::COLOR_GRAY2BGR)?,
        3 => bgr = image.try_clone()?,
        4 => imgproc::cvt_color_def(image, &mut bgr, imgproc::COLOR_BGRA2BGR)?,
        c => {
            return Err(GhdError::InvalidImage(format!(
                "{c} channels (need 1, 3 or 4)"
            )))
        }
    }
    let long = w.max(h) as f64;
    let target = long_side as f64;
    let scale = (long / target).max(1.0);
    if scale > 1.0 {
        let s = target / long;
        let size = Size::new(
            ((w as f64 * s).round() as i32).max(1),
            ((h as f64 * s).round() as i32).max(1),
        );
        let mut small = Mat::default();
        imgproc::resize(&bgr, &mut small, size, 0.0, 0.0, imgproc::INTER_AREA)?;
        bgr = small;
    }
    let mut grey = Mat::default();
    imgproc::cvt_color_def(&bgr, &mut grey, imgproc::COLOR_BGR2GRAY)?;
    Ok((bgr, grey, scale))
}

fn to_plane(grey: &Mat) -> Result<Plane, GhdError> {
    let (w, h) = (grey.cols() as usize, grey.rows() as usize);
    // `cvt_color` output is continuous, so the bytes are the rows back to back.
    let data = grey.data_bytes()?.iter().map(|&v| v as f32).collect();
    Ok(Plane { w, h, data })
}

/// Non-maximum suppression of hypotheses (sorted, most probable first): one
/// person per head, so a hypothesis whose head overlaps a kept one is dropped.
/// With `prefer_faces = Some(floor)` face-backed hypotheses of probability ≥
/// floor rank before all others ([`GhdConfig::prefer_faces`]).
/// With `largest_face = Some(sure)` those of probability ≥ `sure` rank by
/// face area first.
fn suppress(
    mut hs: Vec<Hypothesis>,
    max: usize,
    prefer_faces: Option<f64>,
    largest_face: Option<f64>,
) -> Vec<Hypothesis> {
    let preferred = |h: &Hypothesis| {
        prefer_faces.is_some_and(|floor| h.face.is_some() && h.probability >= floor)
    };
    let face_area = |h: &Hypothesis| match (h.face, largest_face) {
        (Some(f), Some(sure)) if preferred(h) && h.probability >= sure => f.region.area(),
        _ => 0.0,
    };
    hs.sort_by(|a, b| {
        preferred(b)
            .cmp(&preferred(a))
            .then(face_area(b).total_cmp(&face_area(a)))
            .then(b.probability.total_cmp(&a.probability))
    });
    let mut kept: Vec<Hypothesis> = Vec::new();
    for h in hs {
        let (cx, cy) = h.head.centroid;
        let clash = kept.iter().any(|k| {
            let r = &k.head.region;
            k.head.region.iou(&h.head.region) > 0.3
                || (cx >= r.x && cx < r.right() && cy >= r.y && cy < r.bottom())
        });
        if !clash {
            kept.push(h);
            if kept.len() >= max {
                break;
            }
        }
    }
    kept
}

/// [`Ghd::find_faces`] with MTCNN ([`FaceConfig::cnn`]): around the
/// `heads` (faces of at least 0.35 head widths), and over the whole image when
/// there are none, `around_heads` is off or `whole_image_min_share` is set.
fn find_cnn_faces(
    fc: &FaceConfig,
    cnn: &Mutex<Mtcnn>,
    bgr: &Mat,
    heads: &[Region],
) -> Result<(Vec<Region>, Vec<face::Face>), GhdError> {
    let mut det = cnn
        .lock()
        .map_err(|_| GhdError::FaceDetector("CNN face detector poisoned".into()))?;
    let (w, h) = (bgr.cols().max(0) as usize, bgr.rows().max(0) as usize);
    let (_, f_h) = face::cutoffs(w, h);
    let whole = Region::new(0.0, 0.0, w as f64, h as f64);
    let mut regions = Vec::new();
    let mut found = Vec::new();
    if fc.around_heads {
        for head in heads {
            let r = face::head_search_region(head, fc.head_region_scale);
            found.extend(det.detect(bgr, Some(r), head.w.max(head.h) * 0.35)?);
            regions.push(r);
        }
    }
    let whole_min = match fc.whole_image_min_share {
        Some(share) => Some(share * w.min(h) as f64),
        None if regions.is_empty() => Some(fc.min_face as f64),
        None => None,
    };
    if let Some(min) = whole_min {
        found.extend(det.detect(bgr, None, min)?);
        regions.push(whole);
    }
    let faces = found.iter().map(|f| f.as_face(f_h)).collect();
    let faces = plausible::plausible(bgr, face::dedupe(faces), fc)?;
    Ok((regions, faces))
}

impl Ghd {
    /// A detector with `cfg`, loading only the face detector it asks for;
    /// fails with [`GhdError::Config`] when a setting is out of range
    /// ([`GhdConfig::validate`], checked before any file is loaded), and with
    /// [`GhdError::CascadeMissing`] or [`GhdError::ModelMissing`] when that
    /// detector's file is absent.
    pub fn new(cfg: GhdConfig) -> Result<Self, GhdError> {
        cfg.validate()?;
        Ok(Self {
            faces: FaceFinder::new(&cfg.face)?,
            frames_face: cfg.face.for_frames(),
            cfg,
        })
    }

    /// The configuration in use.
    pub fn config(&self) -> &GhdConfig {
        &self.cfg
    }

    /// Detect people in `image` (8-bit BGR, BGRA or grey, any size): the
    /// candidates and the best person, whatever its probability (a photo's
    /// person is reported even when it is unlikely).
    pub fn detect(&self, image: &Mat) -> Result<Detection, GhdError> {
        self.detect_wanting(image, true)
    }

    /// [`Ghd::detect`] for the candidates only: a best person below
    /// `min_probability` gets no body and is not reported (`best` is then the
    /// first candidate, or None). Why: acquisition on a live frame scores
    /// the candidates alone, and on most simulator frames nobody is likely
    /// enough, yet the unlikely best's GrabCut would take a large share of
    /// the call (`pursuit eval detect --frames DIR` times the live search).
    pub fn detect_candidates(&self, image: &Mat) -> Result<Detection, GhdError> {
        self.detect_wanting(image, false)
    }

    fn detect_wanting(&self, image: &Mat, any_best: bool) -> Result<Detection, GhdError> {
        let cfg = &self.cfg;
        let mut times = StageTimes::default();
        let t = Instant::now();
        let (bgr, grey_mat, scale) = prepare(image, cfg.working_long_side)?;
        let grey = to_plane(&grey_mat)?;
        times.prepare_ms = ms_since(t);

        let t = Instant::now();
        let g = gradients::gradients(&grey);
        let maps = gradients::scaled_maps(&g);
        times.gradients_ms = ms_since(t);

        let t = Instant::now();
        let blobs = blobs::find_blobs(&maps, &cfg.blobs);
        times.blobs_ms = ms_since(t);

        let image_h = grey.h as f64;
        let scene0 = Scene {
            blobs: &blobs.blobs,
            faces: &[],
            image_h,
            cutoffs: face::cutoffs(grey.w, grey.h),
        };
        let pairs = head_shoulder(&scene0, &cfg.pairs, cfg.hypothesis_floor);

        let t = Instant::now();
        let search = if any_best {
            &cfg.face
        } else {
            &self.frames_face
        };
        let (face_regions, faces) = self.find_faces(search, &bgr, &grey_mat, &pairs)?;
        times.faces_ms = ms_since(t);

        let t = Instant::now();
        let scene = Scene {
            faces: &faces,
            ..scene0
        };
        let mut all = pairs;
        all.extend(face_cases(&scene, &cfg.pairs, cfg.hypothesis_floor));
        let prefer = cfg.prefer_faces.then_some(cfg.min_probability);
        let chosen = suppress(all, cfg.max_candidates, prefer, cfg.largest_face_first);
        times.cases_ms = ms_since(t);

        let t = Instant::now();
        let mut people = Vec::with_capacity(chosen.len());
        // Only the best and the reported candidates need a body (speed; same output).
        let needed = chosen
            .iter()
            .enumerate()
            .filter(|(i, h)| (any_best && *i == 0) || h.probability >= cfg.min_probability)
            .map(|(_, h)| h);
        for h in needed {
            let mut p = person::build(h, &maps, &g.magnitude, blobs.omega, &cfg.body, &cfg.figure);
            let tr = Instant::now();
            let mut garment = None;
            if let Some(cc) = cfg.cut.as_ref().filter(|c| people.len() < c.max_people) {
                let face = h.face.map(|f| f.region);
                let anchor = HeadAnchor::new(&h.head.region, face.as_ref());
                if let Some(c) = cut::cut_upper_body(&bgr, &anchor, cc)? {
                    p.parts = p.parts.with_upper_body(c.upper_body);
                    p.parts.person = p.parts.person.union(&c.reach);
                    p.parts.template = c.template;
                    garment = Some(c.garment);
                }
            }
            times.refine_ms += ms_since(tr);
            people.push(Candidate {
                probability: h.probability,
                case: h.case,
                parts: p.parts.scaled(scale),
                mask: p.figure.labels.clone(),
                hypothesis: *h,
                person: p,
                garment,
            });
        }
        times.body_ms = ms_since(t);

        let best = people.first().cloned();
        let candidates = people
            .into_iter()
            .filter(|c| c.probability >= cfg.min_probability)
            .collect();
        Ok(Detection {
            best,
            candidates,
            scale,
            working_size: (grey.w, grey.h),
            times,
            debug: DebugLayers {
                gradients: g,
                maps,
                blobs,
                face_regions,
                faces,
            },
        })
    }

    /// Run the face search `fc` (the photo's, or the frames' of
    /// [`FaceConfig::for_frames`]) around the heads of the best pair hypotheses
    /// (or on the whole image when configured so or when no head candidate exists).
    fn find_faces(
        &self,
        fc: &FaceConfig,
        bgr: &Mat,
        grey: &Mat,
        pairs: &[Hypothesis],
    ) -> Result<(Vec<Region>, Vec<face::Face>), GhdError> {
        let heads: Vec<Region> = suppress(pairs.to_vec(), fc.max_head_regions, None, None)
            .iter()
            .map(|h| h.head.region)
            .collect();
        let (frontal, fallback) = match &self.faces {
            FaceFinder::Cnn(cnn) => return find_cnn_faces(fc, cnn, bgr, &heads),
            FaceFinder::Cascades { frontal, fallback } => (frontal, fallback.as_deref()),
        };
        let mut det = frontal
            .lock()
            .map_err(|_| GhdError::FaceDetector("face detector poisoned".into()))?;
        let mut regions = Vec::new();
        let mut faces = Vec::new();
        let whole = Region::new(0.0, 0.0, grey.cols() as f64, grey.rows() as f64);
        if !fc.around_heads || heads.is_empty() {
            faces.extend(det.detect(grey, None, fc.min_face, i32::MAX)?);
            regions.push(whole);
            let faces = plausible::plausible(bgr, face::dedupe(faces), fc)?;
            return with_fallback(fallback, fc, bgr, grey, whole, regions, faces);
        }
        for head in heads {
            let r = face::head_search_region(&head, fc.head_region_scale);
            let w = head.w.max(head.h);
            faces.extend(det.detect(grey, Some(r), (w * 0.35) as i32, (w * 1.5) as i32)?);
            regions.push(r);
        }
        let coarse_needed = !fc.coarse_only_without_faces || faces.is_empty();
        if let Some(share) = fc.whole_image_min_share.filter(|_| coarse_needed) {
            faces.extend(det.detect_coarse(grey, share)?);
            regions.push(whole);
        }
        let faces = plausible::plausible(bgr, face::dedupe(faces), fc)?;
        with_fallback(fallback, fc, bgr, grey, whole, regions, faces)
    }
}

/// When `faces` is empty and a fallback cascade is configured, the
/// plausible faces it finds over the `whole` image, both sides.
fn with_fallback(
    fallback: Option<&Mutex<FaceDetector>>,
    fc: &FaceConfig,
    bgr: &Mat,
    grey: &Mat,
    whole: Region,
    mut regions: Vec<Region>,
    faces: Vec<face::Face>,
) -> Result<(Vec<Region>, Vec<face::Face>), GhdError> {
    let wanted = faces.is_empty() && fc.fallback_cascade_file.is_some();
    let Some(fallback) = fallback.filter(|_| wanted) else {
        return Ok((regions, faces));
    };
    let mut det = fallback
        .lock()
        .map_err(|_| GhdError::FaceDetector("fallback face detector poisoned".into()))?;
    let found = det.detect_coarse_both_sides(grey, fc.fallback_min_share)?;
    regions.push(whole);
    Ok((regions, plausible::plausible(bgr, face::dedupe(found), fc)?))
}

#[cfg(test)]
mod tests {
    use super::cut::{CutModels, MinExtent};
    use super::mtcnn::MtcnnConfig;
    use super::template::Placement;
    use super::*;

    /// A face-only hypothesis at `x` with a face `side` wide.
    fn face_at(x: f64, side: f64, probability: f64) -> Hypothesis {
        let region = Region::new(x, 10.0, side, side);
        let head = cases::head_from_face(&region);
        Hypothesis {
            head,
            shoulder: cases::shoulder_from_head(&head),
            face: Some(face::Face {
                region,
                confidence: 1.0,
            }),
            probability,
            case: Case::FaceOnly,
        }
    }

    #[test]
    fn the_largest_sure_face_ranks_first() {
        let small_sure = face_at(0.0, 20.0, 0.9995);
        let large_sure = face_at(100.0, 50.0, 0.999);
        let larger_unsure = face_at(200.0, 80.0, 0.9);
        let all = vec![small_sure, large_sure, larger_unsure];
        let xs = |hs: Vec<Hypothesis>| -> Vec<f64> { hs.iter().map(|h| h.head.region.x).collect() };
        let by_probability = suppress(all.clone(), 8, Some(0.3), None);
        assert_eq!(xs(by_probability), vec![0.0, 100.0, 200.0]);
        let by_size = suppress(all.clone(), 8, Some(0.3), Some(0.99));
        assert_eq!(
            xs(by_size),
            vec![100.0, 0.0, 200.0],
            "the unsure face stays behind"
        );
        let all_sizes = suppress(all, 8, Some(0.3), Some(0.5));
        assert_eq!(xs(all_sizes), vec![200.0, 100.0, 0.0]);
    }

    #[test]
    fn the_cnn_variants_swap_the_cascades_for_mtcnn_and_keep_the_cut() {
        let (cnn, pure, skin) = (
            GhdConfig::cut_cnn(),
            GhdConfig::cut_cnn_pure(),
            GhdConfig::cut_skin(),
        );
        assert!(cnn.face.cnn.is_some() && !cnn.face.around_heads);
        assert_eq!(cnn.face.fallback_cascade_file, None);
        // The same cut as the skin variants but for the side ratio of the box.
        let without_ratio = |c: &GhdConfig| CutConfig {
            max_side_ratio: None,
            ..c.cut.clone().unwrap_or_default()
        };
        assert_eq!(cnn.cut.as_ref().and_then(|c| c.max_side_ratio), Some(1.3));
        assert_eq!(
            without_ratio(&cnn),
            without_ratio(&skin),
            "the station's photo template"
        );
        assert_eq!(
            without_ratio(&pure),
            without_ratio(&GhdConfig::cut_skin_pure()),
            "the pure template"
        );
        assert_eq!(pure.face, cnn.face);
        assert_eq!(GhdConfig::by_name("ghd-cut-cnn-pure"), Some(pure));
    }

    #[test]
    fn the_live_frame_variant_is_named_but_not_compared_on_photos() {
        let frames = GhdConfig::by_name("ghd-cut-cnn-frames")
            .unwrap_or_else(|| panic!("the station's live detector has a name"));
        let cnn = GhdConfig::cut_cnn();
        assert!(cnn.face.frames_around_heads && !frames.face.frames_around_heads);
        let frames_cut = frames.cut.clone().unwrap_or_default();
        assert_eq!(frames_cut.models, CutModels::Seeded);
        assert_eq!(frames.face.cnn, Some(MtcnnConfig::frames()));
        assert!(MtcnnConfig::frames().refined_overlap < MtcnnConfig::default().refined_overlap);
        assert_eq!(
            cnn.cut.as_ref().map(|c| c.models),
            Some(CutModels::Relearnt(3))
        );
        let same_otherwise = GhdConfig {
            name: cnn.name.clone(),
            face: FaceConfig {
                frames_around_heads: true,
                cnn: Some(MtcnnConfig::default()),
                ..frames.face.clone()
            },
            cut: Some(CutConfig {
                models: CutModels::Relearnt(3),
                ..frames_cut
            }),
            ..frames.clone()
        };
        assert_eq!(
            same_otherwise, cnn,
            "only the live face search, its O-Net overlap and the cut's colour models differ"
        );
        let compared: Vec<String> = GhdConfig::variants().into_iter().map(|v| v.name).collect();
        assert!(!compared.contains(&frames.name), "{compared:?}");
    }

    #[test]
    fn the_skin_variants_add_plausible_faces_and_the_pure_one_a_pure_template() {
        let (skin, pure, faces) = (
            GhdConfig::cut_skin(),
            GhdConfig::cut_skin_pure(),
            GhdConfig::cut_faces(),
        );
        assert_eq!(GhdConfig::by_name("ghd-cut-skin"), Some(skin.clone()));
        assert_eq!(GhdConfig::by_name("ghd-cut-skin-pure"), Some(pure.clone()));
        let f = &skin.face;
        assert!(f.min_skin_share.is_some() && f.min_room_below.is_some() && f.one_face_per_body);
        assert_eq!(f.whole_image_min_share, faces.face.whole_image_min_share);
        // The station's template stays the body-model one; only the pure variant changes it.
        let cut_of = |c: &GhdConfig| c.cut.clone().unwrap_or_default();
        assert_eq!(cut_of(&skin).template_placement, Placement::Centroid);
        assert_eq!(cut_of(&skin).template_fill, cut_of(&faces).template_fill);
        assert_eq!(cut_of(&pure).template_placement, Placement::Largest);
        assert!(cut_of(&pure).template_fill > cut_of(&skin).template_fill);
        assert!(cut_of(&pure).template_avoids_skin && !cut_of(&skin).template_avoids_skin);
        // The body-model extent is the photo detectors' only; live frames keep the cut's box.
        assert_eq!(cut_of(&skin).min_extent, Some(MinExtent::body_model()));
        assert_eq!(cut_of(&pure).min_extent, Some(MinExtent::body_model()));
        assert_eq!(cut_of(&faces).min_extent, None);
        assert_eq!(pure.face, skin.face);
    }

    #[test]
    fn a_missing_fallback_cascade_is_a_typed_error() {
        let mut cfg = GhdConfig::cut_skin();
        cfg.face.fallback_cascade_file = Some("no_such_cascade.xml".into());
        match Ghd::new(cfg) {
            Err(GhdError::CascadeMissing { path }) => {
                assert!(path.ends_with("no_such_cascade.xml"))
            }
            other => panic!("expected CascadeMissing, got {other:?}"),
        }
    }

    #[test]
    fn a_cnn_detector_loads_no_cascade() {
        let mut cfg = GhdConfig::cut_cnn();
        cfg.face.cascade_dir = "/nonexistent/cascades".into();
        // Without the networks (no `make deps`) the error names them, never a cascade.
        match Ghd::new(cfg) {
            Ok(g) => assert!(matches!(g.faces, FaceFinder::Cnn(_))),
            Err(e) => assert!(matches!(e, GhdError::ModelMissing { .. }), "{e}"),
        }
    }

    #[test]
    fn the_default_is_the_cnn_cut_and_cut_faces_the_cut_with_the_wider_face_search() {
        let d = GhdConfig::default();
        assert_eq!(d, GhdConfig::cut_cnn());
        assert!(d.face.frames_around_heads, "frames stay within the budget");
        let (faces, cut) = (GhdConfig::cut_faces(), GhdConfig::cut());
        assert_eq!(GhdConfig::by_name("ghd-cut-faces"), Some(faces.clone()));
        // Only the face search differs from `ghd-cut`, and it reaches smaller faces.
        assert_eq!(
            GhdConfig {
                name: cut.name.clone(),
                face: cut.face.clone(),
                ..faces.clone()
            },
            cut
        );
        let share = |c: &GhdConfig| c.face.whole_image_min_share.unwrap_or(f64::MAX);
        assert!(share(&faces) < share(&cut));
        assert!(faces.face.max_head_regions >= 1 && faces.face.scale_factor > 1.0);
    }

    #[test]
    fn every_named_variant_validates() {
        let mut all = GhdConfig::named();
        all.extend([
            GhdConfig::default(),
            GhdConfig::cut_cnn(),
            GhdConfig::cut_cnn_frames(),
        ]);
        assert!(all.len() >= 10, "{}", all.len());
        for cfg in all {
            if let Err(e) = cfg.validate() {
                panic!("{}: {e}", cfg.name);
            }
        }
    }

    /// The message of `cfg`'s validation error, or "" when it validates.
    fn rejection(cfg: &GhdConfig) -> String {
        check::rejection(cfg.validate())
    }

    #[test]
    fn the_message_names_the_field_path_the_range_and_the_value() {
        let mut cfg = GhdConfig::cut_cnn();
        if let Some(cut) = cfg.cut.as_mut() {
            cut.models = CutModels::Relearnt(0);
        }
        assert_eq!(
            rejection(&cfg),
            "GHD config: ghd.cut.models: Relearnt iterations must be ≥ 1, got 0"
        );
        let mut cfg = GhdConfig::cut_cnn_frames();
        if let Some(cnn) = cfg.face.cnn.as_mut() {
            cnn.scale_factor = 1.0;
        }
        assert_eq!(
            rejection(&cfg),
            "GHD config: ghd.face.cnn.scale_factor: must be in (0, 1), got 1"
        );
        let mut cfg = GhdConfig::faithful();
        cfg.blobs.omega_step = f32::NAN;
        assert_eq!(
            rejection(&cfg),
            "GHD config: ghd.blobs.omega_step: must be > 0 and finite, got NaN"
        );
        cfg = GhdConfig::faithful();
        cfg.blobs.omega_max = 3.5;
        assert!(rejection(&cfg).starts_with("GHD config: ghd.body.gap_threshold_deg"));
        cfg = GhdConfig::faithful();
        cfg.pairs.head_ratio.sigma = -1.0;
        assert!(rejection(&cfg).starts_with("GHD config: ghd.pairs.head_ratio.sigma"));
        cfg = GhdConfig::faithful();
        cfg.figure.outline_share = 0.0;
        assert!(rejection(&cfg).starts_with("GHD config: ghd.figure.outline_share"));
    }

    #[test]
    fn the_top_level_settings_are_checked() {
        let with = |f: &dyn Fn(&mut GhdConfig)| {
            let mut c = GhdConfig::faithful();
            f(&mut c);
            rejection(&c)
        };
        for side in [MIN_WORKING_LONG_SIDE, MAX_WORKING_LONG_SIDE] {
            assert_eq!(with(&|c| c.working_long_side = side), "");
        }
        for side in [0, MIN_WORKING_LONG_SIDE - 1, MAX_WORKING_LONG_SIDE + 1] {
            let e = with(&|c| c.working_long_side = side);
            let want = format!("ghd.working_long_side: must be in [72, 640], got {side}");
            assert!(e.ends_with(&want), "{e}");
        }
        let e = with(&|c| c.min_probability = f64::NAN);
        assert!(
            e.ends_with("ghd.min_probability: must be in [0, 1], got NaN"),
            "{e}"
        );
        let e = with(&|c| c.max_candidates = 0);
        assert!(e.ends_with("ghd.max_candidates: must be ≥ 1, got 0"), "{e}");
        let e = with(&|c| c.hypothesis_floor = 0.5);
        assert!(
            e.ends_with(
                "ghd.hypothesis_floor: must be ≤ min_probability, got 0.5 > min_probability 0.3"
            ),
            "{e}"
        );
        let e = with(&|c| c.largest_face_first = Some(1.5));
        assert!(
            e.ends_with("ghd.largest_face_first: must be in [0, 1], got 1.5"),
            "{e}"
        );
    }

    #[test]
    fn a_bad_config_fails_in_ghd_new_before_any_file_is_loaded() {
        // Nothing to load at these paths: a Config error proves validate ran first.
        let mut cnn = GhdConfig::cut_cnn();
        if let Some(c) = cnn.face.cnn.as_mut() {
            c.model_dir = "/nonexistent/mtcnn".into();
        }
        if let Some(cut) = cnn.cut.as_mut() {
            cut.models = CutModels::Relearnt(0);
        }
        let mut haar = GhdConfig::cut_skin();
        haar.face.cascade_dir = "/nonexistent/cascades".into();
        haar.face.min_neighbors = 0;
        for (cfg, field) in [(cnn, "ghd.cut.models"), (haar, "ghd.face.min_neighbors")] {
            check::assert_config_error(Ghd::new(cfg), field);
        }
    }

    #[test]
    fn faithful_stays_as_specified_and_names_are_unique() {
        let f = GhdConfig::faithful();
        assert_eq!(f.name, "ghd");
        assert!(f.cut.is_none() && !f.prefer_faces);
        assert_eq!(f.face, FaceConfig::default());
        let names: Vec<String> = GhdConfig::named().into_iter().map(|v| v.name).collect();
        let unique: std::collections::HashSet<&String> = names.iter().collect();
        assert_eq!(unique.len(), names.len(), "{names:?}");
        assert_eq!(names[0], "ghd");
    }
}
