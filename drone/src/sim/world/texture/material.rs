//! Occluder surface materials (issue 4 item 1: walls, pillars, boxes).

use super::noise::{fbm, hash2};
use super::{bgr_from_fn, scale, Rgb};
use crate::sim::world::scenario::Material;
use opencv::core::Mat;

/// Texels per metre for occluder faces (1 cm: boxes are seen from up close).
const PX_PER_M: f64 = 100.0;
/// Largest side of a face texture (px).
const MAX_SIDE_PX: f64 = 1024.0;

/// A `w_m` × `h_m` face of `material` (row 0 at the top).
pub fn face(material: Material, w_m: f64, h_m: f64, seed: u64) -> opencv::Result<Mat> {
    let ppm = PX_PER_M.min(MAX_SIDE_PX / w_m.max(h_m));
    let w = (w_m * ppm).ceil().max(2.0) as i32;
    let h = (h_m * ppm).ceil().max(2.0) as i32;
    let m = 1.0 / ppm;
    bgr_from_fn(w, h, |c, r| {
        let (x, y) = ((f64::from(c) + 0.5) * m, h_m - (f64::from(r) + 0.5) * m);
        colour(material, x, y, seed)
    })
}

fn colour(material: Material, x: f64, y: f64, seed: u64) -> Rgb {
    let grain = fbm(x, y, 0.3, 4, seed);
    match material {
        Material::Concrete => {
            let pores = hash2((x * 200.0) as i64, (y * 200.0) as i64, seed) - 0.5;
            scale([150.0, 148.0, 142.0], 1.0 + 0.25 * grain + 0.12 * pores)
        }
        Material::Brick => brick(x, y, seed, grain),
        Material::Wood => {
            let plank = (y / 0.12).floor();
            let rings = (fbm(x * 0.2, y * 6.0, 0.5, 3, seed + 1) * 12.0).sin() * 0.08;
            if y / 0.12 - plank < 0.05 {
                [60.0, 44.0, 30.0]
            } else {
                let tone = 1.0 + 0.3 * (hash2(plank as i64, 1, seed) - 0.5);
                scale([164.0, 120.0, 78.0], tone + rings + 0.1 * grain)
            }
        }
        Material::Cardboard => {
            let tape = (y % 0.6 - 0.3).abs() < 0.025;
            if tape {
                scale([196.0, 170.0, 120.0], 1.0 + 0.05 * grain)
            } else {
                scale([170.0, 132.0, 88.0], 1.0 + 0.15 * grain)
            }
        }
        Material::White => scale([226.0, 226.0, 220.0], 1.0 + 0.04 * grain),
    }
}

fn brick(x: f64, y: f64, seed: u64, grain: f64) -> Rgb {
    const W: f64 = 0.225;
    const H: f64 = 0.075;
    let row = (y / H).floor();
    let offset = if row as i64 % 2 == 0 { 0.0 } else { W / 2.0 };
    let col = ((x + offset) / W).floor();
    let (fx, fy) = ((x + offset) / W - col, y / H - row);
    if fx < 0.045 || fy < 0.13 {
        return scale([176.0, 170.0, 160.0], 1.0 + 0.1 * grain); // mortar
    }
    let tone = 1.0 + 0.35 * (hash2(col as i64, row as i64, seed) - 0.5);
    scale([156.0, 78.0, 58.0], tone + 0.15 * grain)
}
