//! Procedural textures: ground, backdrops, occluder materials, generated people and the
//! calibration template. Everything is computed from the scenario seed (no downloads), in
//! metric units so the look does not depend on the texture resolution.
//!
//! Looks were chosen to give trackers and detectors realistic trouble: multi-scale noise
//! (no flat regions for a template to slide on), regular structures (windows, pavers,
//! bricks) that create strong edges, and muted colours close to clothing colours.

pub mod backdrop;
pub mod ground;
pub mod material;
pub mod noise;
pub mod people;
pub mod template;

use opencv::core::{Mat, Scalar, CV_8UC1, CV_8UC3};
use opencv::prelude::*;

/// An RGB colour with components in 0–255 (as floats for shading maths).
pub type Rgb = [f64; 3];

/// A `w`x`h` BGR texture whose texel (x, y) is `f(x, y)` (RGB).
pub fn bgr_from_fn(w: i32, h: i32, f: impl Fn(i32, i32) -> Rgb) -> opencv::Result<Mat> {
    let mut m = Mat::new_rows_cols_with_default(h, w, CV_8UC3, Scalar::all(0.0))?;
    let data = m.data_bytes_mut()?;
    let width = w as usize;
    for (i, px) in data.chunks_exact_mut(3).enumerate() {
        let (x, y) = ((i % width) as i32, (i / width) as i32);
        let c = f(x, y);
        px[0] = sat(c[2]);
        px[1] = sat(c[1]);
        px[2] = sat(c[0]);
    }
    Ok(m)
}

/// A `w`x`h` single-channel mask that is 255 where `f(x, y)`.
pub fn mask_from_fn(w: i32, h: i32, f: impl Fn(i32, i32) -> bool) -> opencv::Result<Mat> {
    let mut m = Mat::new_rows_cols_with_default(h, w, CV_8UC1, Scalar::all(0.0))?;
    let width = w as usize;
    for (i, px) in m.data_bytes_mut()?.iter_mut().enumerate() {
        let (x, y) = ((i % width) as i32, (i / width) as i32);
        *px = if f(x, y) { 255 } else { 0 };
    }
    Ok(m)
}

/// Saturating float → byte.
pub fn sat(v: f64) -> u8 {
    v.round().clamp(0.0, 255.0) as u8
}

/// `c` scaled by `k`.
pub fn scale(c: Rgb, k: f64) -> Rgb {
    [c[0] * k, c[1] * k, c[2] * k]
}

/// Linear blend from `a` (t = 0) to `b` (t = 1).
pub fn lerp(a: Rgb, b: Rgb, t: f64) -> Rgb {
    [
        a[0] + (b[0] - a[0]) * t,
        a[1] + (b[1] - a[1]) * t,
        a[2] + (b[2] - a[2]) * t,
    ]
}

/// OpenCV BGR scalar of an RGB colour.
pub fn bgr_scalar(c: Rgb) -> Scalar {
    Scalar::new(c[2], c[1], c[0], 0.0)
}
