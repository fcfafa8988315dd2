//! AMT — adaptive multi-channel thresholding (vision.md §1.2): find the pixels of a desired
//! hue H_d by analysing the image (rough foreground/background classes), choosing the
//! brightness and purity channels, and thresholding hue, purity and brightness with adaptive
//! limits.
//!
//! Interpretations (the spec leaves them open):
//! - an empty *background* (every pixel in the rough foreground) uses the whole image's
//!   statistics in place of the background's;
//! - the "plain" hue filter ([`hue_filter`]) is the ±30° hue test alone, with no chroma
//!   test, as its name says (greys have H = 0 and so pass for red).

use opencv::core::{Mat, Rect, Scalar, Vec3b, CV_8UC1};
use opencv::prelude::*;
use serde::{Deserialize, Serialize};

use super::image::{check_type, for_each_pixel, mask_of, rgb_of};
use super::maths::{describe, hue_distance, wrap_degrees, ClassicSpace};
use super::{ColourConfig, ColourError, Space};

/// Mean and standard deviation of the intensity I over one class of pixels.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ClassStats {
    /// Number of pixels in the class.
    pub count: usize,
    /// Mean intensity Ī (0 for an empty class).
    pub mean: f64,
    /// Population standard deviation σ of I (0 for an empty class).
    pub std: f64,
}

/// Running sums that become [`ClassStats`].
#[derive(Default)]
struct Sums {
    n: usize,
    sum: f64,
    sum_sq: f64,
}

impl Sums {
    fn add(&mut self, i: f64) {
        self.n += 1;
        self.sum += i;
        self.sum_sq += i * i;
    }

    fn stats(&self) -> ClassStats {
        if self.n == 0 {
            return ClassStats::default();
        }
        let n = self.n as f64;
        let mean = self.sum / n;
        ClassStats {
            count: self.n,
            mean,
            std: (self.sum_sq / n - mean * mean).max(0.0).sqrt(),
        }
    }
}

/// The image analysis of §1.2 step 1.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Analysis {
    /// Foreground (+): chromatic pixels within the rough hue window of H_d.
    pub foreground: ClassStats,
    /// Background (−): every other pixel.
    pub background: ClassStats,
    /// The whole image.
    pub whole: ClassStats,
    /// Shannon entropy (bits) of the 360-bin hue histogram of the chromatic pixels.
    pub hue_entropy: f64,
}

impl Analysis {
    /// The background's statistics, or the whole image's when the background is empty.
    fn background_or_whole(&self) -> &ClassStats {
        if self.background.count == 0 {
            &self.whole
        } else {
            &self.background
        }
    }
}

/// The adaptive limits of §1.2 step 3.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Limits {
    /// The desired hue H_d (degrees).
    pub hue: f64,
    /// Accepted circular distance from H_d (degrees).
    pub hue_half_width: f64,
    /// Accepted brightness range [B₁, B₂].
    pub brightness: [f64; 2],
    /// Accepted purity range [P₁, P₂] = [B₁, 1].
    pub purity: [f64; 2],
}

/// How AMT chooses its space: the adaptive selection of §1.2 step 2, or a forced space
/// (for comparison, and for the HPB family of §1.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Selection {
    /// Pick HSL, HSV, HCL or HCV from the analysis.
    Adaptive,
    /// Always use this space.
    Fixed(Space),
}

/// What AMT found and why.
#[derive(Debug)]
pub struct AmtResult {
    /// Binary mask (`CV_8UC1`, 255 = identified).
    pub mask: Mat,
    /// The space the thresholds were applied in.
    pub space: Space,
    /// The image analysis.
    pub analysis: Analysis,
    /// The limits applied.
    pub limits: Limits,
}

/// σ as used in divisions: σ = 0 counts as the smallest positive value (§1.2 step 2).
fn positive(sigma: f64) -> f64 {
    sigma.max(f64::MIN_POSITIVE)
}

/// Whether a pixel with chroma `c` and hue `h` is in the rough foreground of H_d (§1.2 step 1).
fn in_foreground(c: f64, h: f64, desired_hue: f64, cfg: &ColourConfig) -> bool {
    c >= cfg.chroma_min && hue_distance(h, desired_hue) <= cfg.hue_window_deg
}

/// §1.2 step 1: classes, intensity statistics and hue entropy of a BGR 8-bit image.
pub fn analyse(img: &Mat, desired_hue: f64, cfg: &ColourConfig) -> Result<Analysis, ColourError> {
    let (mut fg, mut bg, mut all) = (Sums::default(), Sums::default(), Sums::default());
    let mut histogram = [0u32; 360];
    let mut chromatic = 0u32;
    for_each_pixel(img, |px| {
        let d = describe(rgb_of(px));
        all.add(d.i);
        if in_foreground(d.c, d.h, desired_hue, cfg) {
            fg.add(d.i);
        } else {
            bg.add(d.i);
        }
        if d.c >= cfg.chroma_min {
            histogram[(d.h as usize).min(359)] += 1;
            chromatic += 1;
        }
    })?;
    Ok(Analysis {
        foreground: fg.stats(),
        background: bg.stats(),
        whole: all.stats(),
        hue_entropy: entropy_bits(&histogram, chromatic),
    })
}

/// Shannon entropy in bits of a histogram with `total` entries (0 when empty).
fn entropy_bits(histogram: &[u32], total: u32) -> f64 {
    if total == 0 {
        return 0.0;
    }
    let n = f64::from(total);
    histogram
        .iter()
        .filter(|&&k| k > 0)
        .map(|&k| {
            let p = f64::from(k) / n;
            -p * p.log2()
        })
        .sum()
}

/// §1.2 step 2: brightness L if σ⁺ ≥ σ⁻ else V; purity S in the illumination case
/// (min(Ī⁺/σ⁺, Ī⁻/σ⁻) ≥ min((1−Ī⁺)/σ⁺, (1−Ī⁻)/σ⁻)), else C (shadow case).
pub fn select_space(a: &Analysis) -> ClassicSpace {
    let fg = &a.foreground;
    let bg = a.background_or_whole();
    let (sf, sb) = (positive(fg.std), positive(bg.std));
    let lightness = sf >= sb;
    let dark = (fg.mean / sf).min(bg.mean / sb);
    let bright = ((1.0 - fg.mean) / sf).min((1.0 - bg.mean) / sb);
    ClassicSpace::from_choice(lightness, dark >= bright)
}

/// §1.2 step 3: hue H_d ± (1 − (E / log₂ 360) · √(n⁺/n)) · 30°;
/// B₁ = max(B_T, min((Ī⁺+Ī⁻)/2 − σ, σ)), B₂ = min(1 − B_T, max((Ī⁺+Ī⁻)/2 + σ, 1 − σ));
/// P₁ = B₁, P₂ = 1 (σ of the whole image, B_T = `cfg.brightness_margin`).
pub fn limits(a: &Analysis, desired_hue: f64, cfg: &ColourConfig) -> Limits {
    let share = a.foreground.count as f64 / a.whole.count.max(1) as f64;
    let e = (a.hue_entropy / 360f64.log2()).clamp(0.0, 1.0);
    let half = (1.0 - e * share.sqrt()) * cfg.hue_window_deg;
    let mid = (a.foreground.mean + a.background_or_whole().mean) / 2.0;
    let sigma = a.whole.std;
    let bt = cfg.brightness_margin;
    let b1 = bt.max((mid - sigma).min(sigma));
    let b2 = (1.0 - bt).min((mid + sigma).max(1.0 - sigma));
    Limits {
        hue: wrap_degrees(desired_hue),
        hue_half_width: half,
        brightness: [b1, b2],
        purity: [b1, 1.0],
    }
}

/// §1.2 step 4: the mask of pixels whose hue, brightness and purity in `space` are all within
/// `lim`.
pub fn threshold(img: &Mat, space: Space, lim: &Limits) -> Result<Mat, ColourError> {
    let within = |v: f64, r: [f64; 2]| v >= r[0] && v <= r[1];
    mask_of(img, |px: &Vec3b| {
        let ch = space.forward(rgb_of(px));
        hue_distance(ch.hue, lim.hue) <= lim.hue_half_width
            && within(ch.brightness, lim.brightness)
            && within(ch.purity, lim.purity)
    })
}

/// AMT on a BGR 8-bit image for desired hue `desired_hue` (degrees).
/// An empty rough foreground gives an empty mask (§1.2 step 2).
pub fn amt(
    img: &Mat,
    desired_hue: f64,
    selection: Selection,
    cfg: &ColourConfig,
) -> Result<AmtResult, ColourError> {
    let analysis = analyse(img, desired_hue, cfg)?;
    let space = match selection {
        Selection::Adaptive => Space::Classic(select_space(&analysis)),
        Selection::Fixed(s) => s,
    };
    let limits = limits(&analysis, desired_hue, cfg);
    let mask = if analysis.foreground.count == 0 {
        Mat::new_rows_cols_with_default(img.rows(), img.cols(), CV_8UC1, Scalar::all(0.0))?
    } else {
        threshold(img, space, &limits)?
    };
    Ok(AmtResult {
        mask,
        space,
        analysis,
        limits,
    })
}

/// The plain hue filter: hue within ±`cfg.hue_window_deg` of H_d, nothing else.
pub fn hue_filter(img: &Mat, desired_hue: f64, cfg: &ColourConfig) -> Result<Mat, ColourError> {
    mask_of(img, |px| {
        hue_distance(describe(rgb_of(px)).h, desired_hue) <= cfg.hue_window_deg
    })
}

/// The desired hue taken from a user-selected region: the circular mean hue of its chromatic
/// pixels (§1.2 input).
pub fn roi_hue(img: &Mat, roi: Rect, cfg: &ColourConfig) -> Result<f64, ColourError> {
    check_type(img, opencv::core::CV_8UC3)?;
    // Checked sums: a user's selection near i32::MAX must be refused, not overflow.
    let right = roi.x.checked_add(roi.width);
    let bottom = roi.y.checked_add(roi.height);
    let inside = roi.width > 0
        && roi.height > 0
        && roi.x >= 0
        && roi.y >= 0
        && right.is_some_and(|r| r <= img.cols())
        && bottom.is_some_and(|b| b <= img.rows());
    if !inside {
        return Err(ColourError::BadRoi {
            x: roi.x,
            y: roi.y,
            w: roi.width,
            h: roi.height,
            cols: img.cols(),
            rows: img.rows(),
        });
    }
    let (mut s, mut c, mut n) = (0.0, 0.0, 0usize);
    for row in roi.y..roi.y + roi.height {
        let px = img.at_row::<Vec3b>(row)?;
        for p in &px[roi.x as usize..(roi.x + roi.width) as usize] {
            let d = describe(rgb_of(p));
            if d.c >= cfg.chroma_min {
                let (sin, cos) = d.h.to_radians().sin_cos();
                s += sin;
                c += cos;
                n += 1;
            }
        }
    }
    if n == 0 {
        return Err(ColourError::NoHue(cfg.chroma_min));
    }
    Ok(wrap_degrees(s.atan2(c).to_degrees()))
}

#[cfg(test)]
mod tests;
