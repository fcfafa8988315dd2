//! CCE — chroma-based colour enhancement (vision.md §1.1).
//!
//! Grey-ish pixels become exact greys; every other pixel has its chroma stretched to the
//! maximum with the hue kept. Stretching is (x − U)/C on every channel: the max channel goes
//! to 1, the min channel to 0, and the middle one to (m − U)/C, exactly as §1.1 step 2 says —
//! and since the hexagonal hue only depends on (m − U)/C, the hue is unchanged.

use opencv::core::{Mat, Vec3b, CV_8UC3};

use super::image::{for_each_pixel, map_pixels, rgb_of, to_bgr8};
use super::maths::{describe, Rgb};
use super::{ColourConfig, ColourError};

/// Chroma threshold C_T = max(floor, offset − C̄) of §1.1 step 1 (floor 1/8, offset 1/4 by
/// default, from [`ColourConfig`]).
pub fn chroma_threshold(mean_chroma: f64, cfg: &ColourConfig) -> f64 {
    cfg.cce_chroma_floor
        .max(cfg.cce_chroma_offset - mean_chroma)
}

/// Enhance one pixel given the image's threshold `c_t`; `strength` ∈ [0, 1] blends the
/// original (0) and the enhanced colour (1) — the optional extension of §1.1.
pub fn enhance_pixel(rgb: Rgb, c_t: f64, strength: f64) -> Rgb {
    let d = describe(rgb);
    let enhanced = if d.c < c_t || d.c <= 0.0 {
        [d.i; 3]
    } else {
        rgb.map(|x| (x - d.u) / d.c)
    };
    let s = strength.clamp(0.0, 1.0);
    [0, 1, 2].map(|k| (1.0 - s) * rgb[k] + s * enhanced[k])
}

/// Mean chroma C̄ of a BGR 8-bit image.
pub fn mean_chroma(img: &Mat) -> Result<f64, ColourError> {
    let mut sum = 0u64;
    let mut n = 0u64;
    for_each_pixel(img, |px| {
        let hi = px[0].max(px[1]).max(px[2]);
        let lo = px[0].min(px[1]).min(px[2]);
        sum += u64::from(hi - lo);
        n += 1;
    })?;
    Ok(sum as f64 / (255.0 * n.max(1) as f64))
}

/// CCE of a whole BGR 8-bit image (one pass for C̄, one for the pixels), BGR 8-bit out.
pub fn enhance(img: &Mat, cfg: &ColourConfig) -> Result<Mat, ColourError> {
    let c_t = chroma_threshold(mean_chroma(img)?, cfg);
    let strength = cfg.cce_strength;
    map_pixels(img, CV_8UC3, CV_8UC3, |px: &Vec3b| {
        to_bgr8(enhance_pixel(rgb_of(px), c_t, strength))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::colour::maths::hue_distance;
    use opencv::core::{Scalar, CV_8UC3};
    use opencv::prelude::*;

    #[test]
    fn threshold_follows_the_formula() {
        let cfg = ColourConfig::default();
        assert!((chroma_threshold(0.05, &cfg) - 0.2).abs() < 1e-12);
        assert!((chroma_threshold(0.2, &cfg) - 0.125).abs() < 1e-12);
    }

    #[test]
    fn chromatic_pixels_keep_hue_and_get_maximal_chroma() {
        // Every 8-bit colour on a coarse grid, through the whole-image path.
        let mut img =
            Mat::new_rows_cols_with_default(16, 16 * 16, CV_8UC3, Scalar::all(0.0)).expect("mat");
        for r in 0..16 {
            let row = img.at_row_mut::<Vec3b>(r).expect("row");
            for (k, px) in row.iter_mut().enumerate() {
                *px = Vec3b::from([(k % 16 * 17) as u8, (k / 16 * 17) as u8, (r * 17) as u8]);
            }
        }
        let cfg = ColourConfig::default();
        let c_t = chroma_threshold(mean_chroma(&img).expect("mean"), &cfg);
        let out = enhance(&img, &cfg).expect("cce");
        let (mut chromatic, mut grey) = (0, 0);
        for r in 0..16 {
            let a = img.at_row::<Vec3b>(r).expect("row");
            let b = out.at_row::<Vec3b>(r).expect("row");
            for (p, q) in a.iter().zip(b) {
                let (dp, dq) = (describe(rgb_of(p)), describe(rgb_of(q)));
                if dp.c >= c_t {
                    chromatic += 1;
                    assert!(hue_distance(dp.h, dq.h) <= 0.5, "{p:?} -> {q:?}");
                    assert!((dq.c - 1.0).abs() < 1e-12, "chroma not maximal {q:?}");
                } else {
                    grey += 1;
                    assert_eq!(dq.c, 0.0, "{p:?} -> {q:?} not grey");
                    assert!((dq.i - dp.i).abs() <= 0.5 / 255.0 + 1e-12);
                }
            }
        }
        assert!(chromatic > 1000 && grey > 100, "{chromatic} {grey}");
    }

    #[test]
    fn strength_zero_is_the_identity_and_one_the_enhancement() {
        let rgb = [0.6, 0.3, 0.2];
        let same = enhance_pixel(rgb, 0.125, 0.0);
        let full = enhance_pixel(rgb, 0.125, 1.0);
        assert!((0..3).all(|k| (same[k] - rgb[k]).abs() < 1e-12));
        assert!((full[0] - 1.0).abs() < 1e-12 && full[2].abs() < 1e-12);
        assert!((full[1] - 0.25).abs() < 1e-12);
    }
}
