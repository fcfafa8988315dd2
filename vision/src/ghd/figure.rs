//! Stage 4 of GHD: figure extraction and segmentation (vision.md §2.4).
//!
//! In each block the strongest quarter of the gradient magnitudes is the
//! outline; hollow helper circles guarantee every region has something to
//! fill between; rows are filled between the outermost outline pixels of each
//! region, the head and shoulder blobs are added and the gap regions removed.
//! The filled pixels are then labelled head / upper body / lower body.

use serde::{Deserialize, Serialize};

use super::check::{check, SHARE};
use super::geom::{Mask, Plane, Region, PHI};
use super::GhdError;

/// Segmentation label of the head (head blob + neck blocks 4, 5).
pub const HEAD: u8 = 1;
/// Segmentation label of the upper body (shoulder blob + blocks 6, 7).
pub const UPPER: u8 = 2;
/// Segmentation label of the lower body (blocks 10, 11).
pub const LOWER: u8 = 3;

/// Tunables of figure extraction (vision.md §2.4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct FigureConfig {
    /// Share of each block's pixels kept as outline, by magnitude (spec: top 25 %), in
    /// (0, 1]: 0 would ask for no outline at all (each block's strongest pixels would
    /// still be kept).
    pub outline_share: f64,
}

impl FigureConfig {
    /// `outline_share` in (0, 1], or [`GhdError::Config`] naming it.
    pub fn validate(&self) -> Result<(), GhdError> {
        check("outline_share", self.outline_share, SHARE)
    }
}

impl Default for FigureConfig {
    fn default() -> Self {
        Self {
            outline_share: 0.25,
        }
    }
}

/// The regions of one person the figure is built from (working pixels).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Layout {
    /// Head blob.
    pub head: Region,
    /// Shoulder blob.
    pub shoulder: Region,
    /// The eleven blocks (index 0 = block 1).
    pub blocks: [Region; 11],
}

impl Layout {
    /// The regions that make up the figure and get a helper circle: head, neck
    /// (4, 5), shoulder, upper body (6, 7), between (8, 9), lower body (10, 11).
    pub fn figure_regions(&self) -> Vec<Region> {
        let mut v = vec![self.head, self.shoulder];
        v.extend(self.blocks[3..].iter().copied());
        v
    }
}

/// The figure layers of one person.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Figure {
    /// Outline pixels (top share of magnitude per block, plus helper circles), 255 = on.
    pub outline: Mask,
    /// Filled figure, 255 = on.
    pub filled: Mask,
    /// Labels: 0 none, [`HEAD`], [`UPPER`], [`LOWER`].
    pub labels: Mask,
}

/// Mark the pixels of `r` whose magnitude is in the region's top `share`.
fn outline_block(mag: &Plane, r: &Region, share: f64, out: &mut Mask) {
    let (x0, y0, x1, y1) = r.pixel_bounds(mag.w, mag.h);
    let mut values: Vec<f32> = (y0..y1)
        .flat_map(|y| mag.data[y * mag.w + x0..y * mag.w + x1].iter().copied())
        .collect();
    if values.is_empty() {
        return;
    }
    // `as usize` and `min` keep k inside the block for any share, even out of [0, 1].
    let k = ((values.len() as f64) * (1.0 - share)) as usize;
    let k = k.min(values.len() - 1);
    let (_, cut, _) = values.select_nth_unstable_by(k, f32::total_cmp);
    let cut = cut.max(f32::MIN_POSITIVE);
    for y in y0..y1 {
        for x in x0..x1 {
            if mag.data[y * mag.w + x] >= cut {
                out.data[y * out.w + x] = 255;
            }
        }
    }
}

/// Draw a hollow circle of radius min(W, H)/(2φ) at the centre of `r` (§2.4).
fn helper_circle(r: &Region, out: &mut Mask) {
    let radius = r.w.min(r.h) / (2.0 * PHI);
    if radius < 0.5 {
        return;
    }
    let n = (radius * 8.0).ceil().max(8.0) as usize;
    for i in 0..n {
        let a = i as f64 / n as f64 * std::f64::consts::TAU;
        let (x, y) = (r.cx() + radius * a.cos(), r.cy() + radius * a.sin());
        if x >= 0.0 && y >= 0.0 && (x as usize) < out.w && (y as usize) < out.h {
            out.data[y as usize * out.w + x as usize] = 255;
        }
    }
}

/// Fill each row of `r` between its outermost outline pixels.
fn fill_between(outline: &Mask, r: &Region, filled: &mut Mask) {
    let (x0, y0, x1, y1) = r.pixel_bounds(outline.w, outline.h);
    for y in y0..y1 {
        let row = &outline.data[y * outline.w + x0..y * outline.w + x1];
        let first = row.iter().position(|&v| v != 0);
        let last = row.iter().rposition(|&v| v != 0);
        if let (Some(a), Some(b)) = (first, last) {
            filled.data[y * filled.w + x0 + a..=y * filled.w + x0 + b].fill(255);
        }
    }
}

/// Extract the figure of one person from the working magnitude map (§2.4).
pub fn extract(mag: &Plane, layout: &Layout, gaps: &[Region], cfg: &FigureConfig) -> Figure {
    let mut outline = Mask::new(mag.w, mag.h);
    for b in &layout.blocks {
        outline_block(mag, b, cfg.outline_share, &mut outline);
    }
    let regions = layout.figure_regions();
    for r in &regions {
        helper_circle(r, &mut outline);
    }
    let mut filled = Mask::new(mag.w, mag.h);
    for r in &regions {
        fill_between(&outline, r, &mut filled);
    }
    filled.fill_region(&layout.head, 255);
    filled.fill_region(&layout.shoulder, 255);
    for g in gaps {
        filled.fill_region(g, 0);
    }
    let labels = segment(&filled, layout);
    Figure {
        outline,
        filled,
        labels,
    }
}

/// Label the filled pixels (§2.4): head = head blob + blocks 4, 5; upper body =
/// shoulder blob + blocks 6, 7; lower body = blocks 10, 11. Where the regions
/// overlap the earlier part keeps the pixel (head, then upper, then lower).
pub fn segment(filled: &Mask, layout: &Layout) -> Mask {
    let b = &layout.blocks;
    let parts: [(u8, Vec<Region>); 3] = [
        (HEAD, vec![layout.head, b[3], b[4]]),
        (UPPER, vec![layout.shoulder, b[5], b[6]]),
        (LOWER, vec![b[9], b[10]]),
    ];
    let mut labels = Mask::new(filled.w, filled.h);
    for (label, regions) in parts.iter() {
        for r in regions {
            let (x0, y0, x1, y1) = r.pixel_bounds(filled.w, filled.h);
            for y in y0..y1 {
                for x in x0..x1 {
                    let i = y * filled.w + x;
                    if filled.data[i] != 0 && labels.data[i] == 0 {
                        labels.data[i] = *label;
                    }
                }
            }
        }
    }
    labels
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outline_keeps_the_top_quarter_of_a_block() {
        let data = (0..100).map(|i| i as f32).collect();
        let mag = Plane { w: 10, h: 10, data };
        let mut out = Mask::new(10, 10);
        outline_block(&mag, &Region::new(0.0, 0.0, 10.0, 10.0), 0.25, &mut out);
        assert_eq!(out.data.iter().filter(|&&v| v != 0).count(), 25);
        assert!(out.data[75..].iter().all(|&v| v == 255));
    }

    #[test]
    fn the_outline_share_is_a_share() {
        assert!(FigureConfig::default().validate().is_ok());
        assert!(FigureConfig { outline_share: 1.0 }.validate().is_ok());
        for bad in [0.0, -0.25, 1.5, f64::NAN] {
            let e = FigureConfig { outline_share: bad }
                .validate()
                .err()
                .map(|e| e.to_string())
                .unwrap_or_default();
            assert!(
                e.contains(&format!("outline_share: must be in (0, 1], got {bad}")),
                "{e}"
            );
        }
    }

    #[test]
    fn flat_block_still_fills_thanks_to_the_helper_circle() {
        let mag = Plane::filled(60, 60, 0.0);
        let r = Region::new(10.0, 10.0, 40.0, 40.0);
        let layout = Layout {
            head: Region::default(),
            shoulder: Region::default(),
            blocks: [r; 11],
        };
        let fig = extract(&mag, &layout, &[], &FigureConfig::default());
        assert!(fig.outline.data.iter().any(|&v| v != 0));
        // The circle of radius 40/(2φ) ≈ 12.4 around (30, 30) is filled.
        assert_eq!(fig.filled.data[30 * 60 + 30], 255);
        assert_eq!(fig.filled.data[30 * 60 + 12], 0);
        assert_eq!(fig.labels.data[30 * 60 + 30], HEAD);
    }

    #[test]
    fn gap_regions_are_removed_from_the_figure() {
        let mag = Plane::filled(60, 60, 0.0);
        let r = Region::new(10.0, 10.0, 40.0, 40.0);
        let layout = Layout {
            head: r,
            shoulder: Region::default(),
            blocks: [r; 11],
        };
        let gap = Region::new(25.0, 25.0, 10.0, 10.0);
        let fig = extract(&mag, &layout, &[gap], &FigureConfig::default());
        assert_eq!(fig.filled.data[30 * 60 + 30], 0);
        assert_eq!(fig.filled.data[15 * 60 + 15], 255);
    }
}
