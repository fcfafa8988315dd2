//! Shared per-pixel colour maths (vision.md §1): U, V, C, L, S_V, S_L, I, the hexagonal hue,
//! and the four classic hue spaces HCV, HCL, HSV, HSL, forward and inverse.
//!
//! All values are RGB in [0, 1]; hues are degrees in [0, 360).

use serde::{Deserialize, Serialize};

/// An RGB colour with every channel in [0, 1] (vision.md conventions).
pub type Rgb = [f64; 3];

/// One colour expressed in a hue space: hue (degrees), purity (C or S) and brightness (V, L or B).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Channels {
    /// Hue in degrees, [0, 360); 0 where the hue is undefined.
    pub hue: f64,
    /// Purity channel in [0, 1] (chroma C, saturation S_V / S_L, or HPB purity P).
    pub purity: f64,
    /// Brightness channel in [0, 1] (value V, lightness L, or HPB brightness B).
    pub brightness: f64,
}

/// All the shared per-pixel quantities of vision.md §1 for one colour.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Describe {
    /// U = min(r, g, b).
    pub u: f64,
    /// V = max(r, g, b).
    pub v: f64,
    /// C = V − U (chroma).
    pub c: f64,
    /// L = (V + U) / 2 (lightness).
    pub l: f64,
    /// S_V = C / V (0 if V = 0).
    pub s_v: f64,
    /// S_L = C / (1 − |2L − 1|) (0 if C = 0).
    pub s_l: f64,
    /// I = (r + g + b) / 3 (intensity).
    pub i: f64,
    /// Hexagonal hue in degrees, [0, 360); 0 when C = 0.
    pub h: f64,
}

/// Compute every shared quantity of vision.md §1 for `rgb`.
pub fn describe(rgb: Rgb) -> Describe {
    let [r, g, b] = rgb;
    let u = r.min(g).min(b);
    let v = r.max(g).max(b);
    let c = v - u;
    let l = (v + u) / 2.0;
    Describe {
        u,
        v,
        c,
        l,
        s_v: if v > 0.0 { c / v } else { 0.0 },
        s_l: saturation_l(c, l),
        i: (r + g + b) / 3.0,
        h: hue(rgb, v, c),
    }
}

/// S_L = C / (1 − |2L − 1|), 0 when C = 0 (vision.md §1). The denominator is never 0 when
/// C > 0 because a chromatic colour has 0 < L < 1.
fn saturation_l(c: f64, l: f64) -> f64 {
    if c > 0.0 {
        (c / (1.0 - (2.0 * l - 1.0).abs())).min(1.0)
    } else {
        0.0
    }
}

/// Standard hexagonal hue (vision.md §1) of `rgb` with max `v` and chroma `c`; 0 when `c = 0`.
pub fn hue(rgb: Rgb, v: f64, c: f64) -> f64 {
    if c <= 0.0 {
        return 0.0;
    }
    let [r, g, b] = rgb;
    let sector = if v == r {
        (g - b) / c
    } else if v == g {
        (b - r) / c + 2.0
    } else {
        (r - g) / c + 4.0
    };
    wrap_degrees(60.0 * sector)
}

/// Wrap an angle in degrees into [0, 360).
pub fn wrap_degrees(deg: f64) -> f64 {
    let w = deg.rem_euclid(360.0);
    if w >= 360.0 {
        0.0
    } else {
        w
    }
}

/// Circular distance between two hues in degrees, in [0, 180].
pub fn hue_distance(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(360.0);
    d.min(360.0 - d)
}

/// The colour with hexagonal hue `h`, chroma `c` and minimum `u` (inverse of the hue
/// definition of vision.md §1; the standard hexagon construction).
pub fn from_hue_chroma(h: f64, c: f64, u: f64) -> Rgb {
    let hp = wrap_degrees(h) / 60.0;
    let x = c * (1.0 - ((hp % 2.0) - 1.0).abs());
    let (r, g, b) = match hp as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    [r + u, g + u, b + u]
}

/// The four classic hue spaces of vision.md §1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ClassicSpace {
    /// Hue, chroma C, value V.
    Hcv,
    /// Hue, chroma C, lightness L.
    Hcl,
    /// Hue, saturation S_V, value V.
    Hsv,
    /// Hue, saturation S_L, lightness L.
    Hsl,
}

impl ClassicSpace {
    /// Every classic space, in the order the evaluation lists them.
    pub const ALL: [ClassicSpace; 4] = [Self::Hsv, Self::Hsl, Self::Hcv, Self::Hcl];

    /// The space with the given brightness (L when `lightness`, else V) and purity
    /// (S when `saturation`, else C) — the two choices AMT makes (vision.md §1.2 step 2).
    pub fn from_choice(lightness: bool, saturation: bool) -> Self {
        match (lightness, saturation) {
            (true, true) => Self::Hsl,
            (true, false) => Self::Hcl,
            (false, true) => Self::Hsv,
            (false, false) => Self::Hcv,
        }
    }

    /// Lower-case name (`hsv`, `hsl`, `hcv`, `hcl`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Hcv => "hcv",
            Self::Hcl => "hcl",
            Self::Hsv => "hsv",
            Self::Hsl => "hsl",
        }
    }

    fn uses_lightness(self) -> bool {
        matches!(self, Self::Hcl | Self::Hsl)
    }

    fn uses_saturation(self) -> bool {
        matches!(self, Self::Hsv | Self::Hsl)
    }

    /// RGB → (H, purity, brightness) in this space.
    pub fn forward(self, rgb: Rgb) -> Channels {
        let d = describe(rgb);
        self.from_describe(&d)
    }

    /// Pick this space's channels out of already computed quantities.
    pub fn from_describe(self, d: &Describe) -> Channels {
        let brightness = if self.uses_lightness() { d.l } else { d.v };
        let purity = match (self.uses_saturation(), self.uses_lightness()) {
            (true, true) => d.s_l,
            (true, false) => d.s_v,
            _ => d.c,
        };
        Channels {
            hue: d.h,
            purity,
            brightness,
        }
    }

    /// (H, purity, brightness) → RGB: recover C from the purity, U from the brightness, then
    /// the hexagon (inverse of the definitions of vision.md §1).
    pub fn inverse(self, ch: Channels) -> Rgb {
        let b = ch.brightness;
        let c = match (self.uses_saturation(), self.uses_lightness()) {
            (true, true) => ch.purity * (1.0 - (2.0 * b - 1.0).abs()),
            (true, false) => ch.purity * b,
            _ => ch.purity,
        };
        let u = if self.uses_lightness() {
            b - c / 2.0
        } else {
            b - c
        };
        from_hue_chroma(ch.hue, c, u)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-9
    }

    #[test]
    fn describe_matches_definitions_on_an_orange() {
        let d = describe([1.0, 0.5, 0.25]);
        assert!(close(d.u, 0.25) && close(d.v, 1.0) && close(d.c, 0.75));
        assert!(close(d.l, 0.625) && close(d.s_v, 0.75));
        assert!(close(d.s_l, 0.75 / (1.0 - 0.25)));
        assert!(close(d.i, 1.75 / 3.0));
        assert!(close(d.h, 60.0 * 0.25 / 0.75));
    }

    #[test]
    fn known_values_of_pure_colours_in_every_classic_space() {
        // (rgb, hue, hsv, hsl, hcv, hcl) as (S|C, V|L) pairs worked out by hand.
        let cases: [(Rgb, f64, [f64; 8]); 6] = [
            (
                [1.0, 0.0, 0.0],
                0.0,
                [1.0, 1.0, 1.0, 0.5, 1.0, 1.0, 1.0, 0.5],
            ),
            (
                [0.0, 1.0, 0.0],
                120.0,
                [1.0, 1.0, 1.0, 0.5, 1.0, 1.0, 1.0, 0.5],
            ),
            (
                [0.0, 0.0, 1.0],
                240.0,
                [1.0, 1.0, 1.0, 0.5, 1.0, 1.0, 1.0, 0.5],
            ),
            (
                [0.5, 0.5, 0.5],
                0.0,
                [0.0, 0.5, 0.0, 0.5, 0.0, 0.5, 0.0, 0.5],
            ),
            ([0.0, 0.0, 0.0], 0.0, [0.0; 8]),
            (
                [1.0, 1.0, 1.0],
                0.0,
                [0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0],
            ),
        ];
        let spaces = [
            ClassicSpace::Hsv,
            ClassicSpace::Hsl,
            ClassicSpace::Hcv,
            ClassicSpace::Hcl,
        ];
        for (rgb, h, pb) in cases {
            for (k, space) in spaces.iter().enumerate() {
                let ch = space.forward(rgb);
                assert!(close(ch.hue, h), "{rgb:?} {space:?} hue {}", ch.hue);
                assert!(close(ch.purity, pb[2 * k]), "{rgb:?} {space:?} {ch:?}");
                assert!(
                    close(ch.brightness, pb[2 * k + 1]),
                    "{rgb:?} {space:?} {ch:?}"
                );
            }
        }
    }

    #[test]
    fn classic_round_trip_on_a_grid() {
        let n = 17;
        for space in ClassicSpace::ALL {
            for i in 0..n * n * n {
                let rgb = [
                    (i % n) as f64 / (n - 1) as f64,
                    (i / n % n) as f64 / (n - 1) as f64,
                    (i / n / n) as f64 / (n - 1) as f64,
                ];
                let back = space.inverse(space.forward(rgb));
                for k in 0..3 {
                    assert!(
                        (back[k] - rgb[k]).abs() < 1e-9,
                        "{space:?} {rgb:?} {back:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn hue_distance_wraps() {
        assert!(close(hue_distance(350.0, 10.0), 20.0));
        assert!(close(hue_distance(0.0, 180.0), 180.0));
        assert!(close(wrap_degrees(-30.0), 330.0));
    }
}
