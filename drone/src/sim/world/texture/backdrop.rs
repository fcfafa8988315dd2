//! Backdrops: what stands along the world's edge (with a transparent sky above).

use super::noise::{fbm, hash2, Stream};
use super::{bgr_from_fn, lerp, mask_from_fn, scale, Rgb};
use crate::sim::world::scenario::BackdropKind;
use opencv::core::Mat;

/// Backdrop texels per metre (4 cm: backdrops are seen from ≥ a few metres).
const PX_PER_M: f64 = 25.0;
/// Largest backdrop texture width (px).
const MAX_WIDTH_PX: f64 = 2048.0;

/// A backdrop texture: colour and coverage (255 = solid, 0 = sky).
pub struct Backdrop {
    /// BGR texels; row 0 is the top of the backdrop.
    pub bgr: Mat,
    /// Coverage mask.
    pub mask: Mat,
}

/// Colour of the sky (or the ceiling of a hall), RGB at the zenith and the horizon.
pub fn sky(kind: BackdropKind) -> (Rgb, Rgb) {
    match kind {
        BackdropKind::Hall => ([150.0, 150.0, 146.0], [178.0, 176.0, 170.0]),
        _ => ([118.0, 160.0, 214.0], [206.0, 222.0, 236.0]),
    }
}

/// A backdrop `length_m` long and `height_m` high; `seed` varies each side of the world.
pub fn backdrop(
    kind: BackdropKind,
    length_m: f64,
    height_m: f64,
    seed: u64,
) -> opencv::Result<Backdrop> {
    let ppm = PX_PER_M.min(MAX_WIDTH_PX / length_m);
    let w = (length_m * ppm).ceil().max(2.0) as i32;
    let h = (height_m * ppm).ceil().max(2.0) as i32;
    let m = 1.0 / ppm;
    let layout = Layout::new(kind, length_m, height_m, seed);
    // Texel → (along the wall, height above ground) in metres.
    let at = |c: i32, r: i32| {
        (
            (f64::from(c) + 0.5) * m,
            height_m - (f64::from(r) + 0.5) * m,
        )
    };
    let bgr = bgr_from_fn(w, h, |c, r| {
        let (s, z) = at(c, r);
        layout.colour(s, z)
    })?;
    let mask = mask_from_fn(w, h, |c, r| {
        let (s, z) = at(c, r);
        z <= layout.top(s)
    })?;
    Ok(Backdrop { bgr, mask })
}

/// Buildings along the wall: (start, end, height, facade colour).
struct Layout {
    kind: BackdropKind,
    height_m: f64,
    seed: u64,
    buildings: Vec<(f64, f64, f64, Rgb)>,
}

const FACADES: [Rgb; 6] = [
    [182.0, 160.0, 134.0],
    [150.0, 96.0, 80.0],
    [208.0, 202.0, 188.0],
    [120.0, 124.0, 130.0],
    [196.0, 176.0, 120.0],
    [164.0, 176.0, 170.0],
];

impl Layout {
    fn new(kind: BackdropKind, length_m: f64, height_m: f64, seed: u64) -> Layout {
        let mut rng = Stream::new(seed);
        let mut buildings = Vec::new();
        let mut s = 0.0;
        while s < length_m {
            let w = rng.range(6.0, 14.0);
            let h = height_m * rng.range(0.55, 1.0);
            buildings.push((s, s + w, h, *rng.pick(&FACADES)));
            s += w;
        }
        Layout {
            kind,
            height_m,
            seed,
            buildings,
        }
    }

    fn building(&self, s: f64) -> (f64, f64, f64, Rgb) {
        *self
            .buildings
            .iter()
            .find(|b| s < b.1)
            .unwrap_or(&self.buildings[self.buildings.len() - 1])
    }

    /// Height of the backdrop's top edge at `s`.
    fn top(&self, s: f64) -> f64 {
        match self.kind {
            BackdropKind::Buildings => self.building(s).2,
            BackdropKind::Hall => self.height_m,
            BackdropKind::Trees | BackdropKind::Fence => {
                let crowns = fbm(s, 0.0, 3.0, 4, self.seed + 1) + 0.5;
                self.height_m * (0.55 + 0.45 * crowns.clamp(0.0, 1.0))
            }
        }
    }

    fn colour(&self, s: f64, z: f64) -> Rgb {
        match self.kind {
            BackdropKind::Buildings => self.facade(s, z),
            BackdropKind::Trees => self.foliage(s, z),
            BackdropKind::Fence if z < 1.8 => self.planks(s, z),
            BackdropKind::Fence => self.foliage(s, z),
            BackdropKind::Hall => self.hall_wall(s, z),
        }
    }

    fn facade(&self, s: f64, z: f64) -> Rgb {
        let (x0, _, _, colour) = self.building(s);
        let grain = 1.0 + 0.12 * fbm(s, z, 0.6, 3, self.seed + 2);
        let (u, v) = ((s - x0) % 2.5, z % 3.0);
        if z < 3.0 && (s - x0) > 2.0 && (s - x0) < 3.4 && z < 2.3 {
            return [70.0, 52.0, 40.0]; // door
        }
        if (0.6..1.9).contains(&u) && (0.9..2.4).contains(&v) && z > 3.0 {
            let lit = hash2((s / 2.5) as i64, (z / 3.0) as i64, self.seed);
            let glass = lerp([58.0, 72.0, 88.0], [150.0, 170.0, 186.0], lit);
            return if (u - 1.25).abs() < 0.04 {
                scale(colour, 0.7)
            } else {
                glass
            };
        }
        scale(colour, grain)
    }

    fn foliage(&self, s: f64, z: f64) -> Rgb {
        let leaves = fbm(s, z, 0.7, 4, self.seed + 3)
            + 0.5 * (hash2((s * 20.0) as i64, (z * 20.0) as i64, self.seed) - 0.5);
        let trunk = (s % 4.0 - 2.0).abs() < 0.15 && z < 2.5;
        if trunk {
            return scale([84.0, 64.0, 48.0], 1.0 + 0.2 * leaves);
        }
        scale(
            lerp(
                [36.0, 70.0, 34.0],
                [88.0, 120.0, 52.0],
                (leaves + 0.5).clamp(0.0, 1.0),
            ),
            1.0,
        )
    }

    fn planks(&self, s: f64, z: f64) -> Rgb {
        let plank = (s / 0.15).floor();
        let gap = (s / 0.15 - plank) < 0.08;
        let tone = 1.0 + 0.25 * (hash2(plank as i64, 0, self.seed) - 0.5);
        let grain = 0.15 * fbm(s * 8.0, z, 0.5, 3, self.seed + 4);
        if gap {
            [50.0, 40.0, 30.0]
        } else {
            scale([150.0, 112.0, 76.0], tone + grain)
        }
    }

    fn hall_wall(&self, s: f64, z: f64) -> Rgb {
        let grain = 1.0 + 0.06 * fbm(s, z, 0.4, 3, self.seed + 5);
        if (s % 9.0) > 7.8 && z < 2.1 {
            return scale([120.0, 90.0, 64.0], grain); // door
        }
        if z < 1.0 {
            return scale([120.0, 132.0, 140.0], grain); // dado
        }
        if (z - 1.0).abs() < 0.03 {
            return [70.0, 70.0, 72.0];
        }
        scale([214.0, 206.0, 186.0], grain)
    }
}
