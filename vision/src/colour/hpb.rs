//! HPB — hue, purity, brightness colour model, 6 variants (vision.md §1.3), forward and inverse.
//!
//! Every variant is computed in two steps that share code:
//! 1. **type** — where the colour lies as (hue H, relative radius q ∈ [0, 1], height Z):
//!    type I (radius equalising) pushes the cube surface onto the sphere of radius √3/2 around
//!    the cube centre, so q = ρ / √(Z(√3 − Z)) of the pushed point; type II (brightness
//!    preserved) keeps Z and takes q = the colour's chroma relative to the cube's maximum at that
//!    height in direction H.
//! 2. **shape** — the radius at height Z becomes q · R(Z) with R = √(Z(√3 − Z)) (sphere),
//!    √(3 − Z²) (hemisphere) or √3/2 (cylinder); P = ρ / R_max (R_max = √3/2, √3, √3/2), which is
//!    exactly the P = 2√((X²+Y²)/3) resp. √((X²+Y²)/3) of §1.3.
//!
//! For type II the relative chroma has a closed form: along the ray I + t·v (v = rgb − I, I the
//! grey of the same height) the cube is left first by the max or the min channel, so
//! q = max((V − I)/(1 − I), (I − U)/I).

use opencv::core::{Mat, Vec3f, CV_32FC3, CV_8UC3};
use serde::{Deserialize, Serialize};

use super::image::{map_pixels, to_bgr8};
use super::maths::{wrap_degrees, Channels, Rgb};
use super::{ColourError, Space};

const SQRT3: f64 = 1.732_050_807_568_877_2;
const SQRT2: f64 = std::f64::consts::SQRT_2;
const SQRT6: f64 = 2.449_489_742_783_178;

/// One of the six HPB variants of vision.md §1.3.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum HpbVariant {
    /// Sphere, type I (radius equalising).
    Sphere1,
    /// Sphere, type II (brightness preserved).
    Sphere2,
    /// Hemisphere, type I.
    Hemisphere1,
    /// Hemisphere, type II.
    Hemisphere2,
    /// Cylinder, type I (the source's best overall; the `amt-hpb` default).
    Cylinder1,
    /// Cylinder, type II.
    Cylinder2,
}

#[derive(Clone, Copy)]
enum Shape {
    Sphere,
    Hemisphere,
    Cylinder,
}

impl Shape {
    /// Radius of the shape at height Z ∈ [0, √3] (§1.3).
    fn radius(self, z: f64) -> f64 {
        match self {
            Shape::Sphere => (z * (SQRT3 - z)).max(0.0).sqrt(),
            Shape::Hemisphere => (3.0 - z * z).max(0.0).sqrt(),
            Shape::Cylinder => SQRT3 / 2.0,
        }
    }

    /// Largest radius, which maps to P = 1 (§1.3's normalisation of P).
    fn max_radius(self) -> f64 {
        match self {
            Shape::Hemisphere => SQRT3,
            _ => SQRT3 / 2.0,
        }
    }
}

impl HpbVariant {
    /// All six variants in the order of the method names.
    pub const ALL: [HpbVariant; 6] = [
        Self::Sphere1,
        Self::Sphere2,
        Self::Hemisphere1,
        Self::Hemisphere2,
        Self::Cylinder1,
        Self::Cylinder2,
    ];

    /// The method name (`hpb-sphere1` … `hpb-cylinder2`, vision.md §1.3).
    pub fn name(self) -> &'static str {
        match self {
            Self::Sphere1 => "hpb-sphere1",
            Self::Sphere2 => "hpb-sphere2",
            Self::Hemisphere1 => "hpb-hemisphere1",
            Self::Hemisphere2 => "hpb-hemisphere2",
            Self::Cylinder1 => "hpb-cylinder1",
            Self::Cylinder2 => "hpb-cylinder2",
        }
    }

    fn shape(self) -> Shape {
        match self {
            Self::Sphere1 | Self::Sphere2 => Shape::Sphere,
            Self::Hemisphere1 | Self::Hemisphere2 => Shape::Hemisphere,
            Self::Cylinder1 | Self::Cylinder2 => Shape::Cylinder,
        }
    }

    fn radius_equalising(self) -> bool {
        matches!(self, Self::Sphere1 | Self::Hemisphere1 | Self::Cylinder1)
    }

    /// RGB → HPB (H in [0, 360), P and B in [0, 1]).
    pub fn forward(self, rgb: Rgb) -> Channels {
        let (hue, q, z) = if self.radius_equalising() {
            equalise_radius(rgb)
        } else {
            relative_chroma(rgb)
        };
        let shape = self.shape();
        Channels {
            hue,
            purity: (q * shape.radius(z) / shape.max_radius()).min(1.0),
            brightness: (z / SQRT3).clamp(0.0, 1.0),
        }
    }

    /// HPB → RGB, undoing every step of [`HpbVariant::forward`] (with X = ρ cos H,
    /// Y = ρ sin H — §1.3 notes the source's printed inverse swaps sin and cos).
    pub fn inverse(self, ch: Channels) -> Rgb {
        let shape = self.shape();
        let z = ch.brightness * SQRT3;
        let r = shape.radius(z);
        let q = if r > 0.0 {
            ch.purity * shape.max_radius() / r
        } else {
            0.0
        };
        if self.radius_equalising() {
            unequalise_radius(ch.hue, q, z)
        } else {
            from_relative_chroma(ch.hue, q, ch.brightness)
        }
    }
}

/// Rotate RGB so the grey axis is Z (§1.3).
fn rotate([r, g, b]: Rgb) -> [f64; 3] {
    [
        (2.0 * r - g - b) / SQRT6,
        (g - b) / SQRT2,
        (r + g + b) / SQRT3,
    ]
}

/// Inverse of [`rotate`] (the rotation is orthonormal, so its transpose).
fn unrotate([x, y, z]: [f64; 3]) -> Rgb {
    let common = z / SQRT3 - x / SQRT6;
    [
        2.0 * x / SQRT6 + z / SQRT3,
        common + y / SQRT2,
        common - y / SQRT2,
    ]
}

/// atan2 hue in degrees, [0, 360), 0 on the grey axis (red = 0, §1.3).
fn hue_of(x: f64, y: f64) -> f64 {
    if x == 0.0 && y == 0.0 {
        0.0
    } else {
        wrap_degrees(y.atan2(x).to_degrees())
    }
}

/// Radius of the sphere of radius √3/2 around the cube centre at height Z.
fn sphere_radius(z: f64) -> f64 {
    Shape::Sphere.radius(z)
}

/// Scale factor of type I for a direction `v` from the cube centre: √3/(2D) with
/// D = ‖v‖₂ · ½ / ‖v‖∞, i.e. √3 ‖v‖∞ / ‖v‖₂ (depends on the direction only, so the inverse can
/// compute it from the pushed point).
fn equalising_scale(v: [f64; 3]) -> Option<f64> {
    let inf = v[0].abs().max(v[1].abs()).max(v[2].abs());
    if inf == 0.0 {
        return None;
    }
    let two = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    Some(SQRT3 * inf / two)
}

/// Type I: push the colour out from the cube centre onto the sphere (§1.3) → (H, q, Z).
fn equalise_radius(rgb: Rgb) -> (f64, f64, f64) {
    let v = [rgb[0] - 0.5, rgb[1] - 0.5, rgb[2] - 0.5];
    let Some(s) = equalising_scale(v) else {
        return (0.0, 0.0, SQRT3 / 2.0);
    };
    let [x, y, z] = rotate([v[0] * s + 0.5, v[1] * s + 0.5, v[2] * s + 0.5]);
    let r = sphere_radius(z);
    let q = if r > 0.0 {
        (x.hypot(y) / r).min(1.0)
    } else {
        0.0
    };
    (hue_of(x, y), q, z)
}

/// Inverse of [`equalise_radius`].
fn unequalise_radius(hue: f64, q: f64, z: f64) -> Rgb {
    let rho = q * sphere_radius(z);
    let (sin, cos) = hue.to_radians().sin_cos();
    let w = unrotate([rho * cos, rho * sin, z]);
    let v = [w[0] - 0.5, w[1] - 0.5, w[2] - 0.5];
    match equalising_scale(v) {
        Some(s) => [v[0] / s + 0.5, v[1] / s + 0.5, v[2] / s + 0.5],
        None => [0.5; 3],
    }
}

/// How far along `v` from the grey `i` the colour is, relative to the cube surface
/// (1 on the surface): max over channels of v_k/(1 − I) (v_k > 0) and −v_k/I (v_k < 0).
fn surface_fraction(v: [f64; 3], i: f64) -> f64 {
    v.iter().fold(0.0_f64, |acc, &vk| {
        let f = if vk > 0.0 {
            vk / (1.0 - i)
        } else if vk < 0.0 {
            -vk / i
        } else {
            0.0
        };
        acc.max(f)
    })
}

/// Type II: keep Z, take the chroma relative to the cube's maximum at that height (§1.3).
fn relative_chroma(rgb: Rgb) -> (f64, f64, f64) {
    let [x, y, z] = rotate(rgb);
    let i = (rgb[0] + rgb[1] + rgb[2]) / 3.0;
    if i <= 0.0 || i >= 1.0 {
        return (0.0, 0.0, z);
    }
    let v = [rgb[0] - i, rgb[1] - i, rgb[2] - i];
    (hue_of(x, y), surface_fraction(v, i).min(1.0), z)
}

/// Inverse of [`relative_chroma`]: walk from the grey `i` in direction H to fraction `q` of
/// the way to the cube surface.
fn from_relative_chroma(hue: f64, q: f64, i: f64) -> Rgb {
    if q <= 0.0 || i <= 0.0 || i >= 1.0 {
        return [i; 3];
    }
    let (sin, cos) = hue.to_radians().sin_cos();
    let d = unrotate([cos, sin, 0.0]);
    let t = q / surface_fraction(d, i);
    [i + t * d[0], i + t * d[1], i + t * d[2]]
}

/// Whole-image RGB → HPB: a BGR 8-bit `Mat` to a `CV_32FC3` `Mat` of (H, P, B) per pixel
/// (row slices, no per-pixel allocation).
pub fn to_hpb_image(bgr: &Mat, variant: HpbVariant) -> Result<Mat, ColourError> {
    Space::Hpb(variant).channels(bgr)
}

/// Whole-image HPB → RGB: a `CV_32FC3` (H, P, B) `Mat` back to BGR 8-bit.
pub fn from_hpb_image(hpb: &Mat, variant: HpbVariant) -> Result<Mat, ColourError> {
    map_pixels(hpb, CV_32FC3, CV_8UC3, |px: &Vec3f| {
        let rgb = variant.inverse(Channels {
            hue: f64::from(px[0]),
            purity: f64::from(px[1]),
            brightness: f64::from(px[2]),
        });
        to_bgr8(rgb)
    })
}

#[cfg(test)]
mod tests;
