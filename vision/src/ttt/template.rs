//! Templates and prepared frames (vision.md §3.1): the grey image for NCC, the
//! per-pixel joint RGB bin index for the colour back projection, and the
//! template's normalised colour histogram f, f̄ and γ.

use opencv::core::{Mat, Rect, Size, Vec3b};
use opencv::imgproc;
use opencv::prelude::*;

use super::config::TttConfig;
use crate::tracker::TrackError;

/// Joint RGB bin index of one BGR pixel with `bins` bins per channel (§3.1: 16).
pub fn rgb_bin(px: Vec3b, bins: u32) -> u16 {
    let q = |v: u8| (u32::from(v) * bins) >> 8;
    ((q(px[2]) * bins + q(px[1])) * bins + q(px[0])) as u16
}

/// Fill `bins` (resized to the image) with the joint RGB bin of every pixel of `bgr`.
fn fill_bins(bgr: &Mat, rgb_bins: u32, bins: &mut Vec<u16>) -> Result<(), TrackError> {
    bins.clear();
    for y in 0..bgr.rows() {
        let row = bgr.at_row::<Vec3b>(y)?;
        bins.extend(row.iter().map(|&px| rgb_bin(px, rgb_bins)));
    }
    Ok(())
}

/// The share of `bgr`'s pixels in each joint RGB bin (`rgb_bins`³ cells, summing to 1;
/// all 0 for an empty patch). Unlike f it is not normalised to its maximum, so two
/// patches' histograms can be compared bin by bin (the acquisition's colour overlap,
/// vision.md §4.1). `rgb_bins` outside 1..=40 is a [`TrackError::Config`].
pub fn colour_shares(bgr: &impl MatTraitConst, rgb_bins: u32) -> Result<Vec<f64>, TrackError> {
    super::config::check_rgb_bins(rgb_bins)?;
    let mut counts = vec![0u32; (rgb_bins * rgb_bins * rgb_bins) as usize];
    for y in 0..bgr.rows() {
        for &px in bgr.at_row::<Vec3b>(y)? {
            counts[usize::from(rgb_bin(px, rgb_bins))] += 1;
        }
    }
    let n = bgr.total().max(1) as f64;
    Ok(counts.iter().map(|&c| f64::from(c) / n).collect())
}

/// One frame prepared for matching. The buffers are kept
/// and reused from frame to frame (no per-frame allocation once sized).
#[derive(Default)]
pub struct Prepared {
    /// The frame, BGR 8-bit.
    pub bgr: Mat,
    /// Its grey image (NCC is computed on grey, §3.1).
    pub grey: Mat,
    /// Joint RGB bin index of every pixel, row-major.
    pub bins: Vec<u16>,
}

impl Prepared {
    /// Prepare `frame` (copied, so the caller's frame may change).
    pub fn load(&mut self, frame: &Mat, rgb_bins: u32) -> Result<(), TrackError> {
        frame.copy_to(&mut self.bgr)?;
        imgproc::cvt_color_def(&self.bgr, &mut self.grey, imgproc::COLOR_BGR2GRAY)?;
        fill_bins(&self.bgr, rgb_bins, &mut self.bins)?;
        Ok(())
    }

    /// Width of the prepared frame in pixels.
    pub fn cols(&self) -> i32 {
        self.bgr.cols()
    }

    /// The whole prepared frame as a rectangle.
    pub fn frame_rect(&self) -> Rect {
        Rect::new(0, 0, self.bgr.cols(), self.bgr.rows())
    }
}

/// `size` scaled by `scale`, at least 1×1.
pub fn scaled_size(size: Size, scale: f64) -> Size {
    Size::new(
        ((f64::from(size.width) * scale).round() as i32).max(1),
        ((f64::from(size.height) * scale).round() as i32).max(1),
    )
}

/// A template: the image patch with everything detection needs precomputed.
pub struct Template {
    /// The patch, BGR 8-bit (kept to compare regions and to re-size the template).
    pub bgr: Mat,
    /// The patch in grey (NCC, §3.1).
    pub grey: Mat,
    /// Joint RGB bin index of every patch pixel.
    pub bins: Vec<u16>,
    /// f: the joint RGB histogram normalised so its maximum is 1 (§3.1).
    pub hist: Vec<f32>,
    /// Σ over the template's pixels of f[bin(pixel)], the denominator of C (§3.1).
    pub self_score: f64,
    /// γ = f̄ · T₁ with f̄ = mean of f over the template's pixels (§3.1).
    pub gamma: f64,
    /// 12-bin hue histogram (normalised to max 1), used for Q when this is tier 1's newest (§3.2).
    pub hue_hist: Vec<f64>,
    /// The smallest size this template's descendants may shrink to:
    /// min(min_template, initial size) a side (§3.2).
    pub min_size: Size,
    /// The patch as first cut (re-sampling always starts from it, so repeated
    /// re-scaling does not blur the template).
    pub origin: Mat,
}

impl Template {
    /// Cut a template from `region` of the prepared frame. `min_size` is
    /// inherited from the template it replaces (`None` = this is an initial template).
    pub fn cut(
        prep: &Prepared,
        region: Rect,
        cfg: &TttConfig,
        min_size: Option<Size>,
    ) -> Result<Self, TrackError> {
        let patch = Mat::roi(&prep.bgr, region)?.try_clone()?;
        Self::from_patch(patch, cfg, min_size)
    }

    /// Build a template from a BGR patch.
    pub fn from_patch(
        bgr: Mat,
        cfg: &TttConfig,
        min_size: Option<Size>,
    ) -> Result<Self, TrackError> {
        if bgr.empty() || bgr.typ() != opencv::core::CV_8UC3 {
            return Err(TrackError::BadFrame);
        }
        let mut grey = Mat::default();
        imgproc::cvt_color_def(&bgr, &mut grey, imgproc::COLOR_BGR2GRAY)?;
        let mut bins = Vec::with_capacity(bgr.total());
        fill_bins(&bgr, cfg.rgb_bins, &mut bins)?;
        let cells = (cfg.rgb_bins * cfg.rgb_bins * cfg.rgb_bins) as usize;
        let mut hist = vec![0f32; cells];
        for &b in &bins {
            hist[usize::from(b)] += 1.0;
        }
        let max = hist.iter().cloned().fold(0f32, f32::max).max(1.0);
        hist.iter_mut().for_each(|v| *v /= max);
        let self_score: f64 = bins.iter().map(|&b| f64::from(hist[usize::from(b)])).sum();
        let gamma = self_score / bins.len() as f64 * cfg.colour_weight;
        let hue_hist = hue_histogram(&bgr, cfg.hue_bins)?;
        let size = bgr.size()?;
        let floor = cfg.min_template;
        let min_size = min_size.unwrap_or(Size::new(size.width.min(floor), size.height.min(floor)));
        let origin = bgr.try_clone()?;
        Ok(Self {
            bgr,
            grey,
            bins,
            hist,
            self_score,
            gamma,
            hue_hist,
            min_size,
            origin,
        })
    }

    /// The template's size in pixels.
    pub fn size(&self) -> Size {
        Size::new(self.grey.cols(), self.grey.rows())
    }

    /// This template re-sampled to `size` (the ±5 % size steps, §3.2).
    pub fn resized(&self, size: Size, cfg: &TttConfig) -> Result<Self, TrackError> {
        let mut bgr = Mat::default();
        imgproc::resize(
            &self.origin,
            &mut bgr,
            size,
            0.0,
            0.0,
            imgproc::INTER_LINEAR,
        )?;
        let mut t = Self::from_patch(bgr, cfg, Some(self.min_size))?;
        t.origin = self.origin.try_clone()?;
        Ok(t)
    }
}

/// Hue (degrees, [0, 360)) and chroma ([0, 1]) of one BGR pixel (HSV/HCV hue).
pub fn hue_chroma(px: Vec3b) -> (f64, f64) {
    let (b, g, r) = (f64::from(px[0]), f64::from(px[1]), f64::from(px[2]));
    let max = r.max(g).max(b);
    let min = r.min(g).min(b);
    let c = max - min;
    if c <= 0.0 {
        return (0.0, 0.0);
    }
    let h = if max == r {
        ((g - b) / c).rem_euclid(6.0)
    } else if max == g {
        (b - r) / c + 2.0
    } else {
        (r - g) / c + 4.0
    };
    (h * 60.0, c / 255.0)
}

/// The hue bin of a hue in degrees.
pub fn hue_bin(hue: f64, bins: u32) -> usize {
    ((hue / 360.0 * f64::from(bins)) as usize).min(bins as usize - 1)
}

/// `bins`-bin hue histogram of a BGR patch, normalised to max 1 (§3.2).
fn hue_histogram(bgr: &Mat, bins: u32) -> Result<Vec<f64>, TrackError> {
    let mut hist = vec![0f64; bins as usize];
    for y in 0..bgr.rows() {
        for &px in bgr.at_row::<Vec3b>(y)? {
            hist[hue_bin(hue_chroma(px).0, bins)] += 1.0;
        }
    }
    let max = hist.iter().cloned().fold(0f64, f64::max).max(1.0);
    hist.iter_mut().for_each(|v| *v /= max);
    Ok(hist)
}

/// Colour statistics of a region for Q (§3.2): h̄ = mean of the reference
/// hue histogram at the region's hue bins, c̄ = the region's mean chroma.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ColourStats {
    /// h̄: mean reference-hue-histogram value over the region's pixels.
    pub hue_mean: f64,
    /// c̄: mean chroma of the region, in [0, 1].
    pub chroma: f64,
}

/// [`ColourStats`] of `region` of `bgr` against the reference hue histogram `reference`.
pub fn colour_stats(bgr: &Mat, region: Rect, reference: &[f64]) -> Result<ColourStats, TrackError> {
    let roi = Mat::roi(bgr, region)?;
    let bins = reference.len() as u32;
    let (mut h, mut c, mut n) = (0f64, 0f64, 0f64);
    for y in 0..roi.rows() {
        for &px in roi.at_row::<Vec3b>(y)? {
            let (hue, chroma) = hue_chroma(px);
            h += reference[hue_bin(hue, bins)];
            c += chroma;
            n += 1.0;
        }
    }
    let n = n.max(1.0);
    Ok(ColourStats {
        hue_mean: h / n,
        chroma: c / n,
    })
}

/// Q = min(h̄_i / h̄₁, 1) · c̄_i (§3.2).
pub fn quality(region: ColourStats, tier1: ColourStats) -> f64 {
    let ratio = if tier1.hue_mean > 0.0 {
        (region.hue_mean / tier1.hue_mean).min(1.0)
    } else {
        1.0
    };
    ratio * region.chroma
}
