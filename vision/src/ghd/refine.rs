//! Upper-body refinement by garment colour — the `ghd-garment` variant.
//!
//! Why: the faithful pipeline sizes the upper body from the block table alone
//! (a φ-proportioned box from the head width), and on street photos even a
//! perfectly placed φ box often overlaps the labelled upper body by less
//! than 0.5; the template, centred in that box, then often
//! holds background. The upper body *is* the upper garment, so this step
//! grows the garment from seeds on the chest (just below the shoulder line,
//! centre and both sides, so an open jacket and the shirt under it both
//! count) by colour similarity in Lab, inside a search window set by the
//! same proportions (two shoulder widths wide, from the shoulder line down
//! `max_height_heads` head widths), and takes the robust bounding box of the
//! grown pixels. When growing fails (too few pixels) the faithful box stays.

use opencv::core::{Mat, Point, Rect, Scalar, Size, CV_8UC1};
use opencv::imgproc;
use opencv::prelude::*;
use serde::{Deserialize, Serialize};

use super::geom::{Region, PHI};
use super::GhdError;

/// Tunables of the garment refinement.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RefineConfig {
    /// Largest Lab difference (8-bit units) to the seed for the lightness channel.
    pub lightness_range: f64,
    /// Largest Lab difference (8-bit units) to the seed for the a and b channels.
    pub chroma_range: f64,
    /// Seed row below the shoulder centroid, in head widths.
    pub seed_below_shoulder: f64,
    /// Side seeds at X_h ± this many head widths.
    pub seed_side: f64,
    /// Search window height below the shoulder line, in head widths.
    pub max_height_heads: f64,
    /// A row (column) counts for the box when it holds at least this share of
    /// the fullest row's (column's) grown pixels.
    pub coverage: f64,
}

impl Default for RefineConfig {
    fn default() -> Self {
        Self {
            lightness_range: 28.0,
            chroma_range: 10.0,
            seed_below_shoulder: 0.9,
            seed_side: 0.7,
            max_height_heads: 2.0 * PHI * PHI,
            coverage: 0.25,
        }
    }
}

/// The robust bounding box of the non-zero pixels of `mask` (rows and columns
/// below `coverage` of the fullest one are ignored), in mask pixels.
fn robust_bbox(
    mask: &[u8],
    w: usize,
    h: usize,
    coverage: f64,
) -> Option<(usize, usize, usize, usize)> {
    let rows: Vec<usize> = (0..h)
        .map(|y| mask[y * w..(y + 1) * w].iter().filter(|&&v| v != 0).count())
        .collect();
    let cols: Vec<usize> = (0..w)
        .map(|x| (0..h).filter(|&y| mask[y * w + x] != 0).count())
        .collect();
    let span = |v: &[usize]| {
        let max = *v.iter().max()? as f64;
        let keep = |c: &usize| *c as f64 >= coverage * max && *c > 0;
        Some((v.iter().position(keep)?, v.iter().rposition(keep)? + 1))
    };
    let (x0, x1) = span(&cols)?;
    let (y0, y1) = span(&rows)?;
    Some((x0, y0, x1, y1))
}

/// Grow the garment from chest seeds and return its box (working pixels), or
/// None when too little grew. `xh`, `wh`: head centroid x and width; `ys`,
/// `hs`: shoulder centroid y and height.
pub fn garment_box(
    bgr: &Mat,
    xh: f64,
    wh: f64,
    ys: f64,
    hs: f64,
    cfg: &RefineConfig,
) -> Result<Option<Region>, GhdError> {
    let (iw, ih) = (bgr.cols().max(0) as usize, bgr.rows().max(0) as usize);
    let shoulder_w = wh * PHI * PHI;
    let top = ys - hs / 2.0;
    let window = Region::new(
        xh - shoulder_w,
        top,
        2.0 * shoulder_w,
        cfg.max_height_heads * wh,
    )
    .clipped(iw as f64, ih as f64);
    let (x0, y0, x1, y1) = window.pixel_bounds(iw, ih);
    let (w, h) = (x1 - x0, y1 - y0);
    if w < 8 || h < 8 || wh < 2.0 {
        return Ok(None);
    }
    let roi = Mat::roi(bgr, Rect::new(x0 as i32, y0 as i32, w as i32, h as i32))?;
    let mut blurred = Mat::default();
    imgproc::gaussian_blur_def(&roi, &mut blurred, Size::new(5, 5), 0.0)?;
    let mut lab = Mat::default();
    imgproc::cvt_color_def(&blurred, &mut lab, imgproc::COLOR_BGR2Lab)?;
    let mut mask =
        Mat::new_rows_cols_with_default(h as i32 + 2, w as i32 + 2, CV_8UC1, Scalar::all(0.0))?;
    let seed_y = ys + cfg.seed_below_shoulder * wh - y0 as f64;
    let range = Scalar::new(cfg.lightness_range, cfg.chroma_range, cfg.chroma_range, 0.0);
    let flags = 4 | (255 << 8) | imgproc::FLOODFILL_FIXED_RANGE | imgproc::FLOODFILL_MASK_ONLY;
    for dx in [0.0, -cfg.seed_side, cfg.seed_side] {
        let sx = xh + dx * wh - x0 as f64;
        if sx < 0.0 || seed_y < 0.0 || sx >= w as f64 || seed_y >= h as f64 {
            continue;
        }
        let seed = Point::new(sx as i32, seed_y as i32);
        imgproc::flood_fill_mask(
            &mut lab,
            &mut mask,
            seed,
            Scalar::all(0.0),
            None,
            range,
            range,
            flags,
        )?;
    }
    let inner = Mat::roi(&mask, Rect::new(1, 1, w as i32, h as i32))?.try_clone()?;
    let data = inner.data_bytes()?;
    let grown = data.iter().filter(|&&v| v != 0).count() as f64;
    if grown < wh * wh / 2.0 {
        return Ok(None);
    }
    Ok(
        robust_bbox(data, w, h, cfg.coverage).map(|(bx0, by0, bx1, by1)| {
            Region::new(
                (x0 + bx0) as f64,
                (y0 + by0) as f64,
                (bx1 - bx0) as f64,
                (by1 - by0) as f64,
            )
        }),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use opencv::core::CV_8UC3;

    #[test]
    fn robust_bbox_ignores_thin_leaks() {
        let (w, h) = (20, 20);
        let mut m = vec![0u8; w * h];
        for y in 5..15 {
            for x in 4..12 {
                m[y * w + x] = 1;
            }
        }
        m[19 * w + 19] = 1; // a one-pixel leak far away
        assert_eq!(robust_bbox(&m, w, h, 0.25), Some((4, 5, 12, 15)));
        assert_eq!(robust_bbox(&[0; 4], 2, 2, 0.25), None);
    }

    #[test]
    fn grows_a_uniform_garment_and_stops_at_its_edge() {
        // Grey background, a red "shirt" box 60..140 × 100..220.
        let mut img = Mat::new_rows_cols_with_default(300, 200, CV_8UC3, Scalar::all(128.0))
            .unwrap_or_default();
        imgproc::rectangle(
            &mut img,
            Rect::new(60, 100, 80, 120),
            Scalar::new(30.0, 30.0, 200.0, 0.0),
            -1,
            imgproc::LINE_8,
            0,
        )
        .unwrap_or_default();
        let r = garment_box(&img, 100.0, 30.0, 100.0, 10.0, &RefineConfig::default())
            .unwrap_or_default();
        let r = r.unwrap_or_default();
        assert!(
            (r.x - 60.0).abs() <= 3.0 && (r.right() - 140.0).abs() <= 3.0,
            "{r:?}"
        );
        assert!((r.bottom() - 220.0).abs() <= 3.0, "{r:?}");
    }
}
