//! Ground textures covering the whole world rectangle.

use super::noise::{fbm, hash2};
use super::{bgr_from_fn, lerp, sat, scale, Rgb};
use crate::sim::world::scenario::GroundKind;
use opencv::core::{Mat, Size};
use opencv::imgproc;
use opencv::prelude::*;

/// Largest ground texture side (px); bigger worlds get coarser texels.
const MAX_SIDE_PX: f64 = 2048.0;
/// Finest texel (m): 2 cm resolves grass and paver detail at 1 m range.
const MIN_TEXEL_M: f64 = 0.02;

/// A ground texture and its texel size.
pub struct GroundTexture {
    /// BGR texels; texel (0, 0) is the world's north-west corner, columns run east and
    /// rows run south.
    pub bgr: Mat,
    /// Metres per texel (square texels).
    pub texel_m: f64,
}

/// Texel size for a world of `size_m` (north, east).
pub fn texel_size(size_m: [f64; 2]) -> f64 {
    (size_m[0].max(size_m[1]) / MAX_SIDE_PX).max(MIN_TEXEL_M)
}

/// Render the ground of `kind` for a world of `size_m` (north, east).
///
/// The patterned layer is computed at half resolution and upsampled, then a per-texel
/// grain is added at full resolution: 4x fewer noise evaluations (world building stays
/// well under a second) with the same fine detail up close.
pub fn ground(kind: GroundKind, size_m: [f64; 2], seed: u64) -> opencv::Result<GroundTexture> {
    let t = texel_size(size_m);
    let w = (size_m[1] / t).ceil() as i32;
    let h = (size_m[0] / t).ceil() as i32;
    let t2 = 2.0 * t;
    let coarse = bgr_from_fn((w + 1) / 2, (h + 1) / 2, |c, r| {
        let (e, n) = ((f64::from(c) + 0.5) * t2, (f64::from(r) + 0.5) * t2);
        shade(kind, e, n, seed)
    })?;
    let mut bgr = Mat::default();
    imgproc::resize(
        &coarse,
        &mut bgr,
        Size::new(w, h),
        0.0,
        0.0,
        imgproc::INTER_LINEAR,
    )?;
    let amp = grain(kind);
    let width = w as usize;
    for (i, px) in bgr.data_bytes_mut()?.chunks_exact_mut(3).enumerate() {
        let k = 1.0 + amp * (hash2((i % width) as i64, (i / width) as i64, seed ^ 0xA5A5) - 0.5);
        for v in px.iter_mut() {
            *v = sat(f64::from(*v) * k);
        }
    }
    Ok(GroundTexture { bgr, texel_m: t })
}

/// Relative amplitude of the per-texel grain of each ground.
fn grain(kind: GroundKind) -> f64 {
    match kind {
        GroundKind::Grass => 0.35,
        GroundKind::Asphalt => 0.25,
        GroundKind::Gravel => 0.4,
        GroundKind::Paving => 0.1,
        GroundKind::Floor => 0.04,
    }
}

fn shade(kind: GroundKind, x: f64, y: f64, seed: u64) -> Rgb {
    match kind {
        GroundKind::Grass => grass(x, y, seed),
        GroundKind::Asphalt => asphalt(x, y, seed),
        GroundKind::Paving => tiles(x, y, seed, 0.4, [150.0, 146.0, 138.0], 0.18),
        GroundKind::Gravel => gravel(x, y, seed),
        GroundKind::Floor => tiles(x, y, seed, 0.6, [196.0, 190.0, 176.0], 0.06),
    }
}

fn grass(x: f64, y: f64, seed: u64) -> Rgb {
    let patches = fbm(x, y, 4.0, 3, seed);
    let base = lerp(
        [62.0, 112.0, 44.0],
        [118.0, 128.0, 62.0],
        (patches + 0.5).clamp(0.0, 1.0),
    );
    let blades = fbm(x, y, 0.08, 2, seed + 11);
    scale(base, 1.0 + 0.45 * blades)
}

fn asphalt(x: f64, y: f64, seed: u64) -> Rgb {
    let grain = fbm(x, y, 2.0, 3, seed + 5);
    let mut c = scale([92.0, 92.0, 96.0], 1.0 + 0.35 * grain);
    // Painted parking-bay lines every 2.6 m along north, 10 cm wide, on half the area.
    let lx = (x + 1000.0) % 2.6;
    if lx < 0.1 && (y % 12.0) < 5.0 {
        c = scale([225.0, 225.0, 215.0], 1.0 + 0.1 * grain);
    }
    c
}

fn gravel(x: f64, y: f64, seed: u64) -> Rgb {
    let stones = fbm(x, y, 0.05, 2, seed + 1);
    let large = fbm(x, y, 1.5, 3, seed + 3);
    scale([168.0, 150.0, 120.0], 1.0 + 0.5 * stones + 0.3 * large)
}

fn tiles(x: f64, y: f64, seed: u64, size: f64, base: Rgb, var: f64) -> Rgb {
    let (tx, ty) = ((x / size).floor(), (y / size).floor());
    let (fx, fy) = (x / size - tx, y / size - ty);
    let grout = 0.012 / size;
    if fx < grout || fy < grout {
        return scale(base, 0.55);
    }
    let tone = 1.0 + var * (hash2(tx as i64, ty as i64, seed) - 0.5) * 2.0;
    let grain = fbm(x, y, 0.08, 2, seed + 7) * 0.25 + fbm(x, y, 3.0, 2, seed + 9) * 0.3;
    scale(base, tone * (1.0 + grain))
}
