//! Stage 2c of GHD: the four-case probability model (vision.md §2.2).
//!
//! A person is explained by a face alone, a face with a head blob, a face
//! with a shoulder blob, or a head blob with a shoulder blob. Face cases turn
//! the cascade's confidence `f` into a probability with the size-based
//! cut-offs; pair cases multiply five Gaussian scores of how a head (or face)
//! and a shoulder blob sit relative to each other. The best explanation wins;
//! missing blobs are rebuilt from the proportions of the table.

use serde::{Deserialize, Serialize};

use super::blobs::Blob;
use super::check::{check, FINITE, POSITIVE};
use super::confidence::confidence_curve;
use super::face::Face;
use super::geom::{Region, PHI};
use super::GhdError;

/// The explanation that won for a candidate (vision.md §2.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Case {
    /// A face alone; head and shoulders rebuilt from it.
    FaceOnly,
    /// A face inside a head blob; shoulders rebuilt.
    FaceHead,
    /// A face above a shoulder blob.
    FaceShoulder,
    /// A head blob above a shoulder blob.
    HeadShoulder,
}

/// One Gaussian factor exp(−((η − δ)/σ)²) of the pair score.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Gauss {
    /// Expected value δ (finite).
    pub delta: f64,
    /// Spread σ (> 0 and finite: at σ = 0 the factor is 0/0 = NaN at η = δ).
    pub sigma: f64,
}

impl Gauss {
    /// The factor for measure `eta`.
    pub fn score(&self, eta: f64) -> f64 {
        let z = (eta - self.delta) / self.sigma;
        (-z * z).exp()
    }

    /// δ finite and σ above 0, or [`GhdError::Config`] naming `delta` or `sigma`.
    pub fn validate(&self) -> Result<(), GhdError> {
        check("delta", self.delta, FINITE)?;
        check("sigma", self.sigma, POSITIVE)
    }
}

/// The five measures of a (head or face, shoulder) pair. Defaults are the
/// **reconstructed** table of vision.md §2.2.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PairTable {
    /// A: horizontal offset (x₂ − x₁)/w₁; δ = 0, σ = ½.
    pub horizontal: Gauss,
    /// B: vertical offset (y₂ − y₁)/w₁; δ = φ, σ = φ/2.
    pub vertical: Gauss,
    /// C: head height / width h₁/w₁; δ = φ, σ = φ/2.
    pub head_ratio: Gauss,
    /// D: width ratio w₂/w₁; δ = φ², σ = φ.
    pub width_ratio: Gauss,
    /// E: area (a₁ + a₂)/H²; δ = 1/20, σ = 1/20. `None` drops the factor.
    pub area: Option<Gauss>,
}

impl PairTable {
    /// Every factor's δ and σ in range ([`Gauss::validate`]), or [`GhdError::Config`]
    /// naming the measure (`area.sigma: …`).
    pub fn validate(&self) -> Result<(), GhdError> {
        let all = [
            ("horizontal", Some(&self.horizontal)),
            ("vertical", Some(&self.vertical)),
            ("head_ratio", Some(&self.head_ratio)),
            ("width_ratio", Some(&self.width_ratio)),
            ("area", self.area.as_ref()),
        ];
        for (name, g) in all {
            if let Some(g) = g {
                g.validate().map_err(|e| e.within(name))?;
            }
        }
        Ok(())
    }
}

impl Default for PairTable {
    fn default() -> Self {
        Self {
            horizontal: Gauss {
                delta: 0.0,
                sigma: 0.5,
            },
            vertical: Gauss {
                delta: PHI,
                sigma: PHI / 2.0,
            },
            head_ratio: Gauss {
                delta: PHI,
                sigma: PHI / 2.0,
            },
            width_ratio: Gauss {
                delta: PHI * PHI,
                sigma: PHI,
            },
            area: Some(Gauss {
                delta: 0.05,
                sigma: 0.05,
            }),
        }
    }
}

/// A box with the point used as its position (a blob's centroid, a face's centre).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Part {
    /// Bounding box, working pixels.
    pub region: Region,
    /// Position (x, y).
    pub centroid: (f64, f64),
}

impl Part {
    /// A part positioned at the centre of its box.
    pub fn from_region(region: Region) -> Self {
        Self {
            region,
            centroid: (region.cx(), region.cy()),
        }
    }
}

impl From<&Blob> for Part {
    fn from(b: &Blob) -> Self {
        Self {
            region: b.region,
            centroid: b.centroid,
        }
    }
}

/// A person hypothesis: head and shoulder parts (observed or rebuilt), the
/// face if one explains it, its probability and case.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Hypothesis {
    /// Head part (blob, or rebuilt from the face).
    pub head: Part,
    /// Shoulder part (blob, or rebuilt from the head).
    pub shoulder: Part,
    /// The face, when the case has one.
    pub face: Option<Face>,
    /// Probability of this explanation.
    pub probability: f64,
    /// Which case.
    pub case: Case,
}

/// The pair probability Π exp(−((η_k − δ_k)/σ_k)²) of head-or-face `a` over shoulder `b`
/// in an image of height `image_h` (§2.2, measures A–E).
pub fn pair_probability(a: &Part, b: &Part, image_h: f64, t: &PairTable) -> f64 {
    let w1 = a.region.w.max(1e-9);
    let mut p = t.horizontal.score((b.centroid.0 - a.centroid.0) / w1)
        * t.vertical.score((b.centroid.1 - a.centroid.1) / w1)
        * t.head_ratio.score(a.region.h / w1)
        * t.width_ratio.score(b.region.w / w1);
    if let Some(area) = &t.area {
        p *= area.score((a.region.area() + b.region.area()) / (image_h * image_h).max(1e-9));
    }
    p
}

/// The head rebuilt from a face: as wide as the face, φ times as tall (the
/// table's C: h/w = φ), centred on it.
pub fn head_from_face(face: &Region) -> Part {
    Part::from_region(Region::centred(face.cx(), face.cy(), face.w, face.w * PHI))
}

/// Shoulders rebuilt from a head: centroid φ head widths below the head's
/// (table B), φ² head widths wide (table D), 1/φ head widths tall.
pub fn shoulder_from_head(head: &Part) -> Part {
    let w = head.region.w;
    let (x, y) = (head.centroid.0, head.centroid.1 + PHI * w);
    Part {
        region: Region::centred(x, y, w * PHI * PHI, w / PHI),
        centroid: (x, y),
    }
}

/// Inputs shared by the case evaluations of one image.
pub struct Scene<'a> {
    /// All blobs (head or shoulder candidates alike).
    pub blobs: &'a [Blob],
    /// All faces.
    pub faces: &'a [Face],
    /// Working image height H.
    pub image_h: f64,
    /// Face cut-offs (f_l, f_h).
    pub cutoffs: (f64, f64),
}

/// Every head-and-shoulder pair with probability above `floor`: the head above
/// and narrower than the shoulder.
pub fn head_shoulder(scene: &Scene, t: &PairTable, floor: f64) -> Vec<Hypothesis> {
    let mut out = Vec::new();
    for a in scene.blobs {
        for b in scene.blobs {
            if b.centroid.1 <= a.centroid.1 || b.region.w <= a.region.w {
                continue;
            }
            let (head, shoulder) = (Part::from(a), Part::from(b));
            let probability = pair_probability(&head, &shoulder, scene.image_h, t);
            if probability > floor {
                out.push(Hypothesis {
                    head,
                    shoulder,
                    face: None,
                    probability,
                    case: Case::HeadShoulder,
                });
            }
        }
    }
    out
}

/// The three face cases for every face (§2.2).
pub fn face_cases(scene: &Scene, t: &PairTable, floor: f64) -> Vec<Hypothesis> {
    let (f_l, f_h) = scene.cutoffs;
    let mut out = Vec::new();
    for face in scene.faces {
        let head = head_from_face(&face.region);
        out.push(Hypothesis {
            head,
            shoulder: shoulder_from_head(&head),
            face: Some(*face),
            probability: confidence_curve(face.confidence, f_h),
            case: Case::FaceOnly,
        });
        for blob in scene.blobs {
            let b = Part::from(blob);
            let overlap = face.region.intersect(&b.region).area();
            if overlap > 0.0 && b.centroid.1 < face.region.bottom() {
                let f =
                    face.confidence * overlap / face.region.area().max(b.region.area()).max(1e-9);
                let probability = confidence_curve(f, f_l);
                let head = Part::from_region(b.region.union(&face.region));
                if probability > floor {
                    let shoulder = shoulder_from_head(&head);
                    out.push(Hypothesis {
                        head,
                        shoulder,
                        face: Some(*face),
                        probability,
                        case: Case::FaceHead,
                    });
                }
            }
            if b.centroid.1 > face.region.bottom() && b.region.w > face.region.w {
                let probability = pair_probability(&head, &b, scene.image_h, t);
                if probability > floor {
                    out.push(Hypothesis {
                        head,
                        shoulder: b,
                        face: Some(*face),
                        probability,
                        case: Case::FaceShoulder,
                    });
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ideal_pair_scores_one_and_offsets_lower_it() {
        let t = PairTable {
            area: None,
            ..PairTable::default()
        };
        let w = 40.0;
        let head = Part::from_region(Region::centred(100.0, 100.0, w, w * PHI));
        let shoulder =
            Part::from_region(Region::centred(100.0, 100.0 + PHI * w, w * PHI * PHI, 20.0));
        assert!((pair_probability(&head, &shoulder, 480.0, &t) - 1.0).abs() < 1e-12);
        let shifted =
            Part::from_region(Region::centred(120.0, 100.0 + PHI * w, w * PHI * PHI, 20.0));
        // A: η = 0.5 = σ → factor e^{-1}.
        assert!((pair_probability(&head, &shifted, 480.0, &t) - (-1.0f64).exp()).abs() < 1e-12);
    }

    #[test]
    fn the_pair_table_wants_finite_centres_and_positive_spreads() {
        assert!(PairTable::default().validate().is_ok());
        let reject = |t: PairTable| {
            t.validate()
                .err()
                .map(|e| e.to_string())
                .unwrap_or_default()
        };
        let flat_area = PairTable {
            area: Some(Gauss {
                delta: 0.05,
                sigma: 0.0,
            }),
            ..PairTable::default()
        };
        let e = reject(flat_area);
        assert!(
            e.contains("area.sigma: must be > 0 and finite, got 0"),
            "{e}"
        );
        let lost = PairTable {
            vertical: Gauss {
                delta: f64::NAN,
                sigma: 1.0,
            },
            ..PairTable::default()
        };
        let e = reject(lost);
        assert!(e.contains("vertical.delta: must be finite, got NaN"), "{e}");
        let no_area = PairTable {
            area: None,
            ..PairTable::default()
        };
        assert!(
            no_area.validate().is_ok(),
            "a dropped factor is not checked"
        );
    }

    #[test]
    fn rebuilt_shoulders_fit_the_table_exactly() {
        let t = PairTable {
            area: None,
            ..PairTable::default()
        };
        let head = head_from_face(&Region::new(50.0, 60.0, 30.0, 30.0));
        let s = shoulder_from_head(&head);
        assert!((pair_probability(&head, &s, 480.0, &t) - 1.0).abs() < 1e-12);
    }
}
