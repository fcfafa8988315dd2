//! The calibration template detector (drone.md §4.2): red, green and blue squares of 55 mm in
//! a row, red in the middle. Each square is found with AMT (vision.md §1.2) at its hue; the
//! largest connected region of the mask is the square and its size is √(area).
//!
//! Sub-pixel refinement (`DepthConfig::subpixel_edges`, on by default): a binary mask counts
//! an edge pixel wholly in or out, so √(mask area) of an axis-aligned square is off by up to a
//! pixel — 6 % at 2 m, where the square is 15 px. The refined area counts the mask's interior
//! (eroded by one pixel) plus, for every pixel of the one-pixel band around the mask edge, its
//! share of square colour by linear unmixing between the interior's mean colour and the mean
//! colour of the ring just outside. On the drawn pinhole frames of this module's tests
//! (f = 560 px, 0.5–2 m in 0.1 m steps at fractional positions) plain √(mask area) errs by
//! several percent at the far end (and the quantised green/blue sizes fail the 2 % parallel
//! check), while the refined area stays far below the 1.7 % target; the tests print both worst
//! errors and the recovered f (`cargo test -p pursuit-vision --lib depth::template --
//! --nocapture`).
use opencv::core::{Mat, Vec3b, CV_32S};
use opencv::imgproc;
use opencv::prelude::*;
use serde::{Deserialize, Serialize};

use super::{DepthConfig, DepthError};
use crate::colour::{amt, ColourConfig, Selection};

/// One square of the template as measured in the image.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SquareMeasure {
    /// Side length h, px (sub-pixel).
    pub side_px: f64,
    /// Centre of the mask region (x, y), px.
    pub centre: (f64, f64),
    /// Pixels in the binary mask region.
    pub mask_area: usize,
}

/// A template seen parallel to the image plane.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TemplateSample {
    /// The red (middle) square — the one calibration and depth use.
    pub red: SquareMeasure,
    /// The green square.
    pub green: SquareMeasure,
    /// The blue square.
    pub blue: SquareMeasure,
}

/// Find the template in a BGR 8-bit image and measure its squares. Fails when a square is
/// missing, when red is not between green and blue, or when green and blue differ by more than
/// `cfg.parallel_tolerance` (the planes are not parallel, drone.md §4.2).
pub fn detect_template(
    img: &Mat,
    cfg: &DepthConfig,
    colour: &ColourConfig,
) -> Result<TemplateSample, DepthError> {
    let red = measure_square(img, cfg.red_hue, "red", cfg, colour)?;
    let green = measure_square(img, cfg.green_hue, "green", cfg, colour)?;
    let blue = measure_square(img, cfg.blue_hue, "blue", cfg, colour)?;
    let between = (green.centre.0 - red.centre.0) * (blue.centre.0 - red.centre.0) < 0.0;
    if !between {
        return Err(DepthError::Layout);
    }
    let mean = (green.side_px + blue.side_px) / 2.0;
    if (green.side_px - blue.side_px).abs() > cfg.parallel_tolerance * mean {
        return Err(DepthError::NotParallel {
            green: green.side_px,
            blue: blue.side_px,
            tolerance: cfg.parallel_tolerance,
        });
    }
    Ok(TemplateSample { red, green, blue })
}

/// AMT at `hue`, largest 8-connected region of the mask, its (refined) √area.
pub fn measure_square(
    img: &Mat,
    hue: f64,
    name: &'static str,
    cfg: &DepthConfig,
    colour: &ColourConfig,
) -> Result<SquareMeasure, DepthError> {
    let mask = amt(img, hue, Selection::Adaptive, colour)?.mask;
    let (mut labels, mut stats, mut centroids) = (Mat::default(), Mat::default(), Mat::default());
    let n = imgproc::connected_components_with_stats(
        &mask,
        &mut labels,
        &mut stats,
        &mut centroids,
        8,
        CV_32S,
    )?;
    let area_of = |i: i32| stats.at_2d::<i32>(i, imgproc::CC_STAT_AREA).copied();
    let mut best = None;
    for i in 1..n {
        let a = area_of(i)?;
        if best.is_none_or(|(_, b)| a > b) {
            best = Some((i, a));
        }
    }
    let Some((id, area)) = best else {
        return Err(DepthError::SquareNotFound(name));
    };
    let bbox = opencv::core::Rect::new(
        *stats.at_2d::<i32>(id, imgproc::CC_STAT_LEFT)?,
        *stats.at_2d::<i32>(id, imgproc::CC_STAT_TOP)?,
        *stats.at_2d::<i32>(id, imgproc::CC_STAT_WIDTH)?,
        *stats.at_2d::<i32>(id, imgproc::CC_STAT_HEIGHT)?,
    );
    let refined = if cfg.subpixel_edges {
        super_area(img, &labels, id, bbox)?
    } else {
        None
    };
    Ok(SquareMeasure {
        side_px: refined.unwrap_or(f64::from(area)).sqrt(),
        centre: (
            *centroids.at_2d::<f64>(id, 0)?,
            *centroids.at_2d::<f64>(id, 1)?,
        ),
        mask_area: area as usize,
    })
}

/// A boolean grid over a window of the image.
struct Grid {
    w: usize,
    h: usize,
    cells: Vec<bool>,
}

impl Grid {
    fn get(&self, x: isize, y: isize) -> bool {
        x >= 0
            && y >= 0
            && (x as usize) < self.w
            && (y as usize) < self.h
            && self.cells[y as usize * self.w + x as usize]
    }

    /// 3×3 erosion (`all`) or dilation (not `all`).
    fn morph(&self, all: bool) -> Grid {
        let mut cells = vec![false; self.cells.len()];
        for y in 0..self.h as isize {
            for x in 0..self.w as isize {
                let mut hits = (-1..=1).flat_map(|dy| (-1..=1).map(move |dx| (dx, dy)));
                cells[y as usize * self.w + x as usize] = if all {
                    hits.all(|(dx, dy)| self.get(x + dx, y + dy))
                } else {
                    hits.any(|(dx, dy)| self.get(x + dx, y + dy))
                };
            }
        }
        Grid {
            w: self.w,
            h: self.h,
            cells,
        }
    }
}

/// The coverage-refined area of region `id` (see the module docs), or `None` when it cannot be
/// computed (no interior, no outside ring, or no colour contrast).
fn super_area(
    img: &Mat,
    labels: &Mat,
    id: i32,
    bbox: opencv::core::Rect,
) -> Result<Option<f64>, DepthError> {
    // The two one-pixel dilations below (`near`, then `far`) reach two pixels past the
    // region's box: the window read must hold them, or the outside ring would be cut off.
    const PAD: i32 = 2;
    let x0 = (bbox.x - PAD).max(0);
    let y0 = (bbox.y - PAD).max(0);
    let x1 = (bbox.x + bbox.width + PAD).min(img.cols());
    let y1 = (bbox.y + bbox.height + PAD).min(img.rows());
    let (w, h) = ((x1 - x0) as usize, (y1 - y0) as usize);
    let mut colours = Vec::with_capacity(w * h);
    let mut cells = Vec::with_capacity(w * h);
    for y in y0..y1 {
        let lab = &labels.at_row::<i32>(y)?[x0 as usize..x1 as usize];
        let px = &img.at_row::<Vec3b>(y)?[x0 as usize..x1 as usize];
        cells.extend(lab.iter().map(|&l| l == id));
        colours.extend(px.iter().map(|p| [p[0], p[1], p[2]].map(f64::from)));
    }
    let inside = Grid { w, h, cells };
    let interior = inside.morph(true);
    let near = inside.morph(false);
    let far = near.morph(false);
    let mean_where = |pick: &dyn Fn(usize) -> bool| {
        let (mut sum, mut n) = ([0.0; 3], 0usize);
        for (_, c) in colours.iter().enumerate().filter(|(k, _)| pick(*k)) {
            (0..3).for_each(|j| sum[j] += c[j]);
            n += 1;
        }
        (n > 0).then(|| sum.map(|s| s / n as f64))
    };
    let fg = mean_where(&|k| interior.cells[k]);
    let bg = mean_where(&|k| far.cells[k] && !near.cells[k]);
    let (Some(fg), Some(bg)) = (fg, bg) else {
        return Ok(None);
    };
    let d = [fg[0] - bg[0], fg[1] - bg[1], fg[2] - bg[2]];
    let d2 = d.iter().map(|v| v * v).sum::<f64>();
    if d2 < 1.0 {
        return Ok(None);
    }
    let mut area = 0.0;
    for (k, c) in colours.iter().enumerate() {
        if interior.cells[k] {
            area += 1.0;
        } else if near.cells[k] {
            let t = (0..3).map(|j| (c[j] - bg[j]) * d[j]).sum::<f64>() / d2;
            area += t.clamp(0.0, 1.0);
        }
    }
    Ok(Some(area))
}

#[cfg(test)]
mod tests;
