//! Stage 2b of GHD: the Haar frontal-face detector and its size-based
//! confidence cut-offs (vision.md §2.2).
//!
//! The cascade is OpenCV's `haarcascade_frontalface_default.xml` (opencv-data),
//! loaded from a configurable directory. Its confidence is `f` = the number of
//! overlapping raw detections at a cluster (`detectMultiScale2`'s
//! `numDetections`). A whole 640×360 frame costs tens of milliseconds (`cargo bench
//! -p pursuit-vision --bench ghd`), so by default it only runs on small regions around
//! head-blob candidates.

use std::path::{Path, PathBuf};

use opencv::core::{Mat, Rect, Size, Vector};
use opencv::imgproc;
use opencv::objdetect::CascadeClassifier;
use opencv::prelude::*;
use serde::{Deserialize, Serialize};

use super::check::{check, check_some, count, whole, Span, NON_NEGATIVE, POSITIVE, SHARE, UNIT};
use super::confidence::confidence_for;
use super::geom::Region;
use super::model_file::load_model;
use super::mtcnn::{CnnFace, MtcnnConfig};
use super::GhdError;

/// Tunables of the face detector (vision.md §2.2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct FaceConfig {
    /// Directory holding the cascade (spec default: `/usr/share/opencv4/haarcascades/`).
    pub cascade_dir: PathBuf,
    /// Cascade file name inside `cascade_dir`.
    pub cascade_file: String,
    /// Pyramid scale step of `detectMultiScale2`: above 1 (OpenCV's requirement; each
    /// level is this much smaller than the last). A step near 1 is valid but costly: the
    /// levels grow as 1 / ln(step).
    pub scale_factor: f64,
    /// Neighbours a cluster needs (higher = more precise; "tuned for precision"), at
    /// least 1: with 0 OpenCV groups nothing and every count is 1, so the confidence `f`
    /// of vision.md §2.2 (raw detections at a cluster) tells nothing.
    pub min_neighbors: i32,
    /// Smallest face searched, working pixels (the cascade's window is 24), at least 1.
    pub min_face: i32,
    /// Search only around head-blob candidates (fast) instead of the whole image.
    pub around_heads: bool,
    /// At most this many head candidates get a face search (at least 1).
    pub max_head_regions: usize,
    /// Size of the searched square around a head blob, in blob widths (above 0).
    pub head_region_scale: f64,
    /// Also search the whole image, on a copy scaled so that faces at least
    /// this share of the short side fill the cascade's 24-px window (None =
    /// faithful: heads only). Why: on CCP the faithful search found no face
    /// around any head blob on about half the photos, and the person was
    /// then explained by background blobs; a coarse whole-image pass costs
    /// about a quarter of a full-resolution one. In (0, 1]: a share of the short side.
    pub whole_image_min_share: Option<f64>,
    /// Pyramid scale step of the coarse whole-image pass (a coarser step than
    /// `scale_factor` keeps it cheap; the head searches stay fine); above 1, as
    /// `scale_factor`.
    pub coarse_scale_factor: f64,
    /// Run the coarse whole-image pass only when the searches around the
    /// head candidates found no face (false = always, as `ghd-cut`). Why:
    /// the coarse pass is most of the face time. A speed option that costs a
    /// little accuracy, off in the default.
    pub coarse_only_without_faces: bool,
    /// Faces whose inner part holds less than this share of skin-coloured
    /// pixels are dropped ([`super::skin`]; None = faithful: every face
    /// the cascade reports is kept). In [0, 1].
    pub min_skin_share: Option<f64>,
    /// Faces whose chin has less than this many face widths of image below
    /// it are dropped (None = faithful). Why: a person whose chest is not
    /// in the image yields no template (the cut's chest seed lies 0.7–1.8
    /// face widths below the chin), while false faces on knees and shoes
    /// sit at the bottom of a photo. At least 0.
    pub min_room_below: Option<f64>,
    /// A second cascade (in `cascade_dir`) run over the whole image, as is
    /// and mirrored, when no plausible frontal face was found (None =
    /// faithful). Why: turned heads — street photos catch people looking
    /// aside — are invisible to the frontal cascade; the profile cascade
    /// covers one side, the mirror the other.
    pub fallback_cascade_file: Option<String>,
    /// Smallest face of the fallback pass as a share of the image's short
    /// side, as in `whole_image_min_share` (0.05: `ghd-cut-faces`' whole-image
    /// pass, which found the faces the 8 % of `ghd-cut` missed); in (0, 1].
    pub fallback_min_share: f64,
    /// A face on the body of a higher face is dropped
    /// ([`super::plausible::on_the_body_of`]; false = faithful). Why: the
    /// false faces that survive the skin test sit on the person's own
    /// clothes and skin (a lace skirt, knees, a beige wall beside the arms).
    pub one_face_per_body: bool,
    /// Faces from MTCNN ([`super::mtcnn`]) instead of the Haar cascades
    /// (None = faithful). The searched regions are the same: around the head
    /// candidates, plus the whole image when `whole_image_min_share` is set
    /// or `around_heads` is off; `fallback_cascade_file` is not used.
    pub cnn: Option<MtcnnConfig>,
    /// On live frames ([`super::Ghd::detect_candidates`]) search only around
    /// the head candidates, as the faithful pipeline does (vision.md §2.2;
    /// like it, over the whole frame when there is none), whatever
    /// `around_heads`, `whole_image_min_share` and the fallback say for
    /// photos (false = the same search as on photos). Why: a photo is
    /// searched once and its subject must be found, so it is searched whole;
    /// a frame must cost ≤ 25 ms (evaluation.md), and the search around the
    /// heads is the cheaper one. The station's live-frame detector turns it off
    /// ([`super::GhdConfig::cut_cnn_frames`]): the head candidates can all lie on
    /// background texture, and then the person's face is never searched.
    /// `pursuit eval detect --frames DIR` times both (docs/results.md, `ghd-frames`:
    /// neither is within the 25 ms).
    pub frames_around_heads: bool,
}

impl FaceConfig {
    /// Every numeric field in the range its doc comment gives, and the MTCNN config
    /// ([`MtcnnConfig::validate`], under `cnn`), or [`GhdError::Config`] naming the field.
    pub fn validate(&self) -> Result<(), GhdError> {
        // OpenCV asserts a step above 1 in `detectMultiScale2`.
        let step = Span::Above(1.0);
        check("scale_factor", self.scale_factor, step)?;
        check("coarse_scale_factor", self.coarse_scale_factor, step)?;
        whole("min_neighbors", "", self.min_neighbors, (1, i64::MAX))?;
        whole("min_face", "", self.min_face, (1, i64::MAX))?;
        count("max_head_regions", self.max_head_regions)?;
        check("head_region_scale", self.head_region_scale, POSITIVE)?;
        check_some("whole_image_min_share", self.whole_image_min_share, SHARE)?;
        check_some("min_skin_share", self.min_skin_share, UNIT)?;
        check_some("min_room_below", self.min_room_below, NON_NEGATIVE)?;
        check("fallback_min_share", self.fallback_min_share, SHARE)?;
        match &self.cnn {
            Some(c) => c.validate().map_err(|e| e.within("cnn")),
            None => Ok(()),
        }
    }

    /// The search on a live frame: this one, or with
    /// [`FaceConfig::frames_around_heads`] the faithful search around the heads.
    pub fn for_frames(&self) -> FaceConfig {
        if !self.frames_around_heads {
            return self.clone();
        }
        FaceConfig {
            around_heads: true,
            whole_image_min_share: None,
            fallback_cascade_file: None,
            ..self.clone()
        }
    }
}

impl Default for FaceConfig {
    fn default() -> Self {
        Self {
            cascade_dir: PathBuf::from("/usr/share/opencv4/haarcascades/"),
            cascade_file: "haarcascade_frontalface_default.xml".into(),
            scale_factor: 1.1,
            min_neighbors: 3,
            min_face: 24,
            around_heads: true,
            max_head_regions: 6,
            head_region_scale: 2.5,
            whole_image_min_share: None,
            coarse_scale_factor: 1.1,
            coarse_only_without_faces: false,
            min_skin_share: None,
            min_room_below: None,
            fallback_cascade_file: None,
            fallback_min_share: 0.05,
            one_face_per_body: false,
            cnn: None,
            frames_around_heads: false,
        }
    }
}

/// One detected face in working pixels with its confidence `f`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Face {
    /// Face box.
    pub region: Region,
    /// Number of overlapping raw detections (`numDetections`).
    pub confidence: f64,
}

/// The two cut-offs of the face confidence for an image of `w × h` pixels (§2.2):
/// t = max(1, min(W,H)/500), f_l = 4(t² + t), f_h = 8(2t² + t). Returns (f_l, f_h).
pub fn cutoffs(w: usize, h: usize) -> (f64, f64) {
    let t = (w.min(h) as f64 / 500.0).max(1.0);
    (4.0 * (t * t + t), 8.0 * (2.0 * t * t + t))
}

/// A loaded frontal-face cascade.
pub struct FaceDetector {
    cascade: CascadeClassifier,
    cfg: FaceConfig,
}

impl std::fmt::Debug for FaceDetector {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FaceDetector")
            .field("cfg", &self.cfg)
            .finish()
    }
}

/// Load a cascade file, with a typed error when it is missing or unreadable.
pub fn load_cascade(path: &Path) -> Result<CascadeClassifier, GhdError> {
    let missing = |path| GhdError::CascadeMissing { path };
    load_model(
        path,
        missing,
        |p| CascadeClassifier::new(p),
        |c| c.empty().unwrap_or(true),
    )
}

impl FaceDetector {
    /// Load the cascade named by `cfg`, after [`FaceConfig::validate`].
    pub fn new(cfg: &FaceConfig) -> Result<Self, GhdError> {
        cfg.validate()?;
        let cascade = load_cascade(&cfg.cascade_dir.join(&cfg.cascade_file))?;
        Ok(Self {
            cascade,
            cfg: cfg.clone(),
        })
    }

    /// Faces in `grey` (8-bit, working size) inside `roi` (the whole image when None),
    /// between `min` and `max` pixels wide.
    pub fn detect(
        &mut self,
        grey: &Mat,
        roi: Option<Region>,
        min: i32,
        max: i32,
    ) -> Result<Vec<Face>, GhdError> {
        let (w, h) = (grey.cols(), grey.rows());
        let area = roi.unwrap_or(Region::new(0.0, 0.0, w as f64, h as f64));
        let (x0, y0, x1, y1) = area.pixel_bounds(w.max(0) as usize, h.max(0) as usize);
        let rect = Rect::new(x0 as i32, y0 as i32, (x1 - x0) as i32, (y1 - y0) as i32);
        let min = min.max(self.cfg.min_face);
        if rect.width < min || rect.height < min {
            return Ok(Vec::new());
        }
        let max = max.max(min).min(rect.width.min(rect.height));
        let view = Mat::roi(grey, rect)?;
        let mut objects = Vector::<Rect>::new();
        let mut counts = Vector::<i32>::new();
        self.cascade.detect_multi_scale2(
            &view,
            &mut objects,
            &mut counts,
            self.cfg.scale_factor,
            self.cfg.min_neighbors,
            0,
            Size::new(min, min),
            Size::new(max, max),
        )?;
        Ok(objects
            .iter()
            .zip(counts.iter())
            .map(|(r, n)| Face {
                region: Region::new(
                    (r.x + rect.x) as f64,
                    (r.y + rect.y) as f64,
                    r.width as f64,
                    r.height as f64,
                ),
                confidence: n as f64,
            })
            .collect())
    }

    /// Faces of at least `share` of the short side anywhere in `grey`, found
    /// on a copy scaled so that such a face is the cascade's 24-px window;
    /// boxes in `grey`'s pixels.
    pub fn detect_coarse(&mut self, grey: &Mat, share: f64) -> Result<Vec<Face>, GhdError> {
        let short = grey.cols().min(grey.rows()) as f64;
        let min = (share * short).max(24.0);
        let s = 24.0 / min;
        let size = Size::new(
            ((grey.cols() as f64 * s).round() as i32).max(1),
            ((grey.rows() as f64 * s).round() as i32).max(1),
        );
        let mut small = Mat::default();
        imgproc::resize(grey, &mut small, size, 0.0, 0.0, imgproc::INTER_AREA)?;
        let fine = self.cfg.scale_factor;
        self.cfg.scale_factor = self.cfg.coarse_scale_factor;
        let faces = self.detect(&small, None, 24, i32::MAX);
        self.cfg.scale_factor = fine;
        let faces = faces?;
        Ok(faces
            .into_iter()
            .map(|f| Face {
                region: f.region.scaled(1.0 / s),
                ..f
            })
            .collect())
    }

    /// [`FaceDetector::detect_coarse`] on `grey` and on its mirror image
    /// (boxes mirrored back): for one-sided cascades such as profiles.
    pub fn detect_coarse_both_sides(
        &mut self,
        grey: &Mat,
        share: f64,
    ) -> Result<Vec<Face>, GhdError> {
        let mut faces = self.detect_coarse(grey, share)?;
        let mut mirror = Mat::default();
        opencv::core::flip(grey, &mut mirror, 1)?;
        let w = grey.cols() as f64;
        faces.extend(
            self.detect_coarse(&mirror, share)?
                .into_iter()
                .map(|f| Face {
                    region: Region::new(w - f.region.right(), f.region.y, f.region.w, f.region.h),
                    ..f
                }),
        );
        Ok(faces)
    }

    /// The configuration it was built with.
    pub fn config(&self) -> &FaceConfig {
        &self.cfg
    }
}

/// Keep the most confident of faces that overlap (IoU > 0.3), most confident first.
pub fn dedupe(mut faces: Vec<Face>) -> Vec<Face> {
    faces.sort_by(|a, b| b.confidence.total_cmp(&a.confidence));
    let mut kept: Vec<Face> = Vec::new();
    for f in faces {
        if kept.iter().all(|k| k.region.iou(&f.region) <= 0.3) {
            kept.push(f);
        }
    }
    kept
}

/// The square searched for a face around a head blob: `scale` blob widths a side,
/// centred half a width below the blob's centre (the blob sits on the top of the head).
pub fn head_search_region(head: &Region, scale: f64) -> Region {
    let side = head.w.max(head.h) * scale;
    Region::centred(head.cx(), head.cy() + head.w / 2.0, side, side)
}

impl CnnFace {
    /// The face as the case model takes it ([`Face`]): a Haar-like square
    /// and a confidence whose lone-face probability is the score
    /// ([`confidence_for`] at the image's high cut-off `f_h`). Why the
    /// square: MTCNN's box is about 3/4 as wide as Haar's, with the same top,
    /// bottom and centre (94 CCP faces both found, medians: width ratio
    /// 1.34, height ratio 1.01, centre offset 0.01 widths, bottom 0.02),
    /// and the head, shoulders and cut anchor are proportioned on Haar's.
    pub fn as_face(&self, f_h: f64) -> Face {
        let r = &self.region;
        Face {
            region: Region::centred(r.cx(), r.cy(), r.h, r.h),
            confidence: confidence_for(self.score, f_h),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cutoffs_follow_the_image_size() {
        assert_eq!(cutoffs(640, 360), (8.0, 24.0));
        let (fl, fh) = cutoffs(1000, 2000);
        assert_eq!((fl, fh), (24.0, 80.0));
    }

    #[test]
    fn missing_cascade_is_a_typed_error() {
        let cfg = FaceConfig {
            cascade_dir: PathBuf::from("/nonexistent/cascades"),
            ..FaceConfig::default()
        };
        match FaceDetector::new(&cfg) {
            Err(GhdError::CascadeMissing { path }) => {
                assert!(path.ends_with("haarcascade_frontalface_default.xml"))
            }
            other => panic!("expected CascadeMissing, got {other:?}"),
        }
    }

    #[test]
    fn face_config_rejects_out_of_range_settings_by_name() {
        assert!(FaceConfig::default().validate().is_ok());
        let d = FaceConfig::default;
        let cases = [
            (
                FaceConfig {
                    scale_factor: 1.0,
                    ..d()
                },
                "scale_factor: must be > 1 and finite, got 1",
            ),
            (
                FaceConfig {
                    coarse_scale_factor: f64::NAN,
                    ..d()
                },
                "coarse_scale_factor: must be > 1 and finite, got NaN",
            ),
            (
                FaceConfig {
                    min_neighbors: 0,
                    ..d()
                },
                "min_neighbors: must be ≥ 1, got 0",
            ),
            (
                FaceConfig {
                    max_head_regions: 0,
                    ..d()
                },
                "max_head_regions: must be ≥ 1, got 0",
            ),
            (
                FaceConfig {
                    whole_image_min_share: Some(0.0),
                    ..d()
                },
                "whole_image_min_share: must be in (0, 1], got 0",
            ),
            (
                FaceConfig {
                    min_skin_share: Some(1.5),
                    ..d()
                },
                "min_skin_share: must be in [0, 1], got 1.5",
            ),
            (
                FaceConfig {
                    min_room_below: Some(-1.0),
                    ..d()
                },
                "min_room_below: must be ≥ 0 and finite, got -1",
            ),
            (
                FaceConfig {
                    cnn: Some(MtcnnConfig {
                        scale_factor: 1.0,
                        ..MtcnnConfig::default()
                    }),
                    ..d()
                },
                "cnn.scale_factor: must be in (0, 1), got 1",
            ),
        ];
        crate::ghd::check::assert_each_rejected(cases, FaceConfig::validate);
    }

    #[test]
    fn a_bad_face_config_fails_before_the_cascade_is_looked_for() {
        let cfg = FaceConfig {
            cascade_dir: PathBuf::from("/nonexistent/cascades"),
            scale_factor: 0.9,
            ..FaceConfig::default()
        };
        crate::ghd::check::assert_config_error(FaceDetector::new(&cfg), "scale_factor");
    }

    #[test]
    fn dedupe_keeps_the_most_confident_of_overlapping_faces() {
        let a = Face {
            region: Region::new(0.0, 0.0, 10.0, 10.0),
            confidence: 3.0,
        };
        let b = Face {
            region: Region::new(1.0, 1.0, 10.0, 10.0),
            confidence: 9.0,
        };
        let c = Face {
            region: Region::new(50.0, 0.0, 10.0, 10.0),
            confidence: 1.0,
        };
        let kept = dedupe(vec![a, b, c]);
        assert_eq!(kept, vec![b, c]);
    }
}
