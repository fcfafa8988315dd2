//! Stage 3 of GHD: body estimation (vision.md §2.3).
//!
//! From the head (centroid X_h, Y_h, width W_h) and the shoulders (centroid
//! Y_s, height H_s) eleven overlapping blocks are laid out. Three of them are
//! searched for gaps (the armpits, between the legs) with the gap template G;
//! the gaps fix the sides of the upper body (G₁, G₂) and the middle of the
//! legs (G₃), and with them the remaining blocks.

use serde::{Deserialize, Serialize};

use super::blobs::{match_template_in, BlobConfig, Template};
use super::check::{check, ordered, FINITE, POSITIVE};
use super::geom::{Region, PHI};
use super::gradients::ScaledMap;
use super::GhdError;

/// The gap template G = [[∅, −90, ∅], [∅, ∅, ∅], [−26.57, ∅, −153.43]] (§2.3),
/// folded mod 180 like the curve templates.
pub const GAP: Template = &[(0, 1, 90.0), (2, 0, 153.43), (2, 2, 26.57)];

/// Tunables of body estimation (vision.md §2.3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct BodyConfig {
    /// T_G at ω = 1, degrees (spec: 120°).
    pub gap_threshold_deg: f32,
    /// Decrease of T_G per unit of ω above 1 (spec: 60°: T_G = 120° − 60°(ω − 1)).
    /// With `gap_threshold_deg`, T_G must stay above 0 at every ω the blob retry can
    /// reach ([`BodyConfig::validate`]): ψ ≥ 0, so a T_G ≤ 0 finds no gap (at 0 only an
    /// exact match).
    pub gap_threshold_per_omega: f32,
    /// The gap map is the scaled map whose cell is closest to this share of W_h (above 0).
    pub gap_cell_per_head_width: f64,
}

impl BodyConfig {
    /// T_G = `gap_threshold_deg` − `gap_threshold_per_omega` · (ω − 1), degrees (§2.3).
    pub fn gap_threshold(&self, omega: f32) -> f32 {
        self.gap_threshold_deg - self.gap_threshold_per_omega * (omega - 1.0)
    }

    /// Every field finite, the gap cell share above 0 and T_G above 0 over the ω range
    /// of `blobs` (`omega_start` to `omega_max`; T_G is linear in ω, so its two ends),
    /// or [`GhdError::Config`] naming the field.
    pub fn validate(&self, blobs: &BlobConfig) -> Result<(), GhdError> {
        check("gap_threshold_deg", self.gap_threshold_deg, FINITE)?;
        check(
            "gap_threshold_per_omega",
            self.gap_threshold_per_omega,
            FINITE,
        )?;
        check(
            "gap_cell_per_head_width",
            self.gap_cell_per_head_width,
            POSITIVE,
        )?;
        for omega in [blobs.omega_start, blobs.omega_max] {
            let t = self.gap_threshold(omega);
            let got = format!("T_G = {t} at ω = {omega}");
            let order = "such that T_G = gap_threshold_deg − gap_threshold_per_omega · (ω − 1) \
                         > 0 for ω in [blobs.omega_start, blobs.omega_max]";
            ordered("gap_threshold_deg", t > 0.0, order, got)?;
        }
        Ok(())
    }
}

impl Default for BodyConfig {
    fn default() -> Self {
        Self {
            gap_threshold_deg: 120.0,
            gap_threshold_per_omega: 60.0,
            gap_cell_per_head_width: 0.25,
        }
    }
}

/// The measurements the block table is built from (working pixels).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Anchor {
    /// Head centroid x, X_h.
    pub xh: f64,
    /// Head centroid y, Y_h.
    pub yh: f64,
    /// Head width W_h.
    pub wh: f64,
    /// Shoulder centroid y, Y_s.
    pub ys: f64,
    /// Shoulder height H_s.
    pub hs: f64,
}

/// The gap positions: G₁ (left armpit, leftmost), G₂ (right armpit, rightmost), G₃ (legs, mean).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Gaps {
    /// G₁.
    pub g1: f64,
    /// G₂.
    pub g2: f64,
    /// G₃.
    pub g3: f64,
}

impl Gaps {
    /// The symmetric defaults around X_h when no gap is found: the shoulder
    /// edges X_h ∓ W_hφ²/2 (the centres of blocks 1 and 2) and X_h.
    pub fn defaults(a: &Anchor) -> Self {
        let half = a.wh * PHI * PHI / 2.0;
        Self {
            g1: a.xh - half,
            g2: a.xh + half,
            g3: a.xh,
        }
    }
}

/// Blocks 1–5 of the table (§2.3): they need no gaps.
pub fn gap_and_neck_blocks(a: &Anchor) -> [Region; 5] {
    let s = a.wh * PHI * PHI; // shoulder width W_hφ²
    let arm = Region::centred(
        0.0,
        a.ys + (3.0 * s - a.hs) / 4.0,
        a.wh * PHI * (PHI - 1.0),
        (3.0 * s - a.hs) / 2.0,
    );
    let neck_y = (a.yh + a.ys) / 2.0;
    let neck_h = a.ys - a.yh;
    [
        Region {
            x: a.xh - s / 2.0 - arm.w / 2.0,
            ..arm
        },
        Region {
            x: a.xh + s / 2.0 - arm.w / 2.0,
            ..arm
        },
        Region::centred(
            a.xh,
            a.ys + (7.0 * s - 2.0 * a.hs) / 4.0,
            a.wh * PHI,
            s / 2.0,
        ),
        Region::centred(a.xh - a.wh / 4.0, neck_y, a.wh / 2.0, neck_h),
        Region::centred(a.xh + a.wh / 4.0, neck_y, a.wh / 2.0, neck_h),
    ]
}

/// Blocks 6–11 of the table (§2.3) from the gaps.
pub fn body_blocks(a: &Anchor, g: &Gaps) -> [Region; 6] {
    let s = a.wh * PHI * PHI;
    let (g1, g2, g3) = (g.g1, g.g2, g.g3);
    let upper_y = a.ys + (2.0 * s - a.hs) / 4.0;
    let (upper_w, upper_h) = ((g2 - g1) / 2.0, s - a.hs / 2.0);
    let between_y = a.ys + s - a.hs / 2.0;
    let between_w = (s - g1 + g2) / 4.0;
    let lower_y = a.ys + (3.0 * s - a.hs) / 2.0;
    [
        Region::centred((3.0 * g1 + g2) / 4.0, upper_y, upper_w, upper_h),
        Region::centred((g1 + 3.0 * g2) / 4.0, upper_y, upper_w, upper_h),
        Region::centred(
            (3.0 * g1 + g2 + 4.0 * g3 - s) / 8.0,
            between_y,
            between_w,
            s,
        ),
        Region::centred(
            (g1 + 3.0 * g2 + 4.0 * g3 + s) / 8.0,
            between_y,
            between_w,
            s,
        ),
        Region::centred(g3 - s / 4.0, lower_y, s / 2.0, s),
        Region::centred(g3 + s / 4.0, lower_y, s / 2.0, s),
    ]
}

/// All eleven blocks, index 0 = block 1.
pub fn blocks(a: &Anchor, g: &Gaps) -> [Region; 11] {
    let first = gap_and_neck_blocks(a);
    let rest = body_blocks(a, g);
    std::array::from_fn(|i| if i < 5 { first[i] } else { rest[i - 5] })
}

/// The gap hits found for one person, as vertically filled regions.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct GapResult {
    /// The gap positions used (found or default).
    pub gaps: Option<Gaps>,
    /// Vertically filled gap regions (working pixels).
    pub regions: Vec<Region>,
    /// The gap regions that fixed G₁, G₂ and G₃, clipped to their blocks:
    /// these are the gaps removed from the figure (§2.4).
    pub used: Vec<Region>,
}

/// The scaled map used for gaps: the one whose cell is closest to `share · W_h`.
fn gap_map(maps: &[ScaledMap], wh: f64, share: f64) -> Option<&ScaledMap> {
    let want = (wh * share).max(1.0);
    maps.iter()
        .filter(|m| m.orientation.w >= 3 && m.orientation.h >= 3)
        .min_by(|a, b| {
            (a.step as f64 - want)
                .abs()
                .total_cmp(&(b.step as f64 - want).abs())
        })
}

/// Vertical filling: hits in one column whose windows touch or overlap are
/// joined into one region (working pixels).
fn vertical_fill(mut hits: Vec<(usize, usize)>, step: usize) -> Vec<Region> {
    hits.sort_by_key(|&(row, col)| (col, row));
    let s = step as f64;
    let mut out: Vec<Region> = Vec::new();
    let mut last: Option<(usize, usize)> = None; // (col, last row)
    for (row, col) in hits {
        match (last, out.last_mut()) {
            (Some((c, r)), Some(reg)) if c == col && row <= r + 3 => {
                reg.h = (row + 3) as f64 * s - reg.y;
            }
            _ => out.push(Region::new(
                col as f64 * s,
                row as f64 * s,
                3.0 * s,
                3.0 * s,
            )),
        }
        last = Some((col, row));
    }
    out
}

/// Find the gaps of one person (§2.3): G detections with ψ ≤ T_G(ω), filled
/// vertically, then G₁ = leftmost gap x in block 1, G₂ = rightmost in block 2,
/// G₃ = mean in block 3, each falling back to its default.
pub fn find_gaps(maps: &[ScaledMap], a: &Anchor, omega: f32, cfg: &BodyConfig) -> GapResult {
    let defaults = Gaps::defaults(a);
    let Some(map) = gap_map(maps, a.wh, cfg.gap_cell_per_head_width) else {
        return GapResult {
            gaps: Some(defaults),
            ..GapResult::default()
        };
    };
    let threshold = cfg.gap_threshold(omega);
    let blocks = gap_and_neck_blocks(a);
    let s = map.step as f64;
    let search = blocks[0].union(&blocks[1]).union(&blocks[2]);
    // Only windows that can touch the search area are scored (speed; same hits).
    let cells = Region::new(
        search.x - 3.0 * s,
        search.y - 3.0 * s,
        search.w + 3.0 * s,
        search.h + 3.0 * s,
    )
    .scaled(1.0 / s)
    .pixel_bounds(map.orientation.w, map.orientation.h);
    let hits: Vec<(usize, usize)> = match_template_in(map, GAP, threshold, cells)
        .into_iter()
        .map(|(r, c, _)| (r, c))
        .filter(|&(r, c)| {
            search
                .intersect(&Region::new(c as f64 * s, r as f64 * s, 3.0 * s, 3.0 * s))
                .area()
                > 0.0
        })
        .collect();
    let regions = vertical_fill(hits, map.step);
    let inside = |b: &Region| -> Vec<Region> {
        regions
            .iter()
            .map(|g| g.intersect(b))
            .filter(|g| g.area() > 0.0)
            .collect()
    };
    let (left, right, legs) = (inside(&blocks[0]), inside(&blocks[1]), inside(&blocks[2]));
    let g1 = left
        .iter()
        .min_by(|a, b| a.cx().total_cmp(&b.cx()))
        .copied();
    let g2 = right
        .iter()
        .max_by(|a, b| a.cx().total_cmp(&b.cx()))
        .copied();
    let g3 =
        (!legs.is_empty()).then(|| legs.iter().map(Region::cx).sum::<f64>() / legs.len() as f64);
    let mut used: Vec<Region> = g1.into_iter().chain(g2).collect();
    used.extend(legs.iter().copied());
    let gaps = Gaps {
        g1: g1.map(|g| g.cx()).unwrap_or(defaults.g1),
        g2: g2.map(|g| g.cx()).unwrap_or(defaults.g2),
        g3: g3.unwrap_or(defaults.g3),
    };
    GapResult {
        gaps: Some(gaps),
        regions,
        used,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &Region, b: (f64, f64, f64, f64)) {
        let c = (a.cx(), a.cy(), a.w, a.h);
        for (x, y) in [(c.0, b.0), (c.1, b.1), (c.2, b.2), (c.3, b.3)] {
            assert!((x - y).abs() < 1e-9, "{a:?} vs centre/size {b:?}");
        }
    }

    #[test]
    fn block_table_gives_the_listed_geometry() {
        // W_h = 20 → shoulder width S = 20φ² = 52.36; H_s = 10.
        let a = Anchor {
            xh: 100.0,
            yh: 50.0,
            wh: 20.0,
            ys: 90.0,
            hs: 10.0,
        };
        let s = 20.0 * PHI * PHI;
        let g = Gaps {
            g1: 80.0,
            g2: 124.0,
            g3: 102.0,
        };
        let b = blocks(&a, &g);
        let arm_h = (3.0 * s - 10.0) / 2.0;
        close(
            &b[0],
            (
                100.0 - s / 2.0,
                90.0 + arm_h / 2.0,
                20.0 * PHI * (PHI - 1.0),
                arm_h,
            ),
        );
        close(
            &b[1],
            (
                100.0 + s / 2.0,
                90.0 + arm_h / 2.0,
                20.0 * PHI * (PHI - 1.0),
                arm_h,
            ),
        );
        close(
            &b[2],
            (100.0, 90.0 + (7.0 * s - 20.0) / 4.0, 20.0 * PHI, s / 2.0),
        );
        close(&b[3], (95.0, 70.0, 10.0, 40.0));
        close(&b[4], (105.0, 70.0, 10.0, 40.0));
        close(&b[5], (91.0, 90.0 + (2.0 * s - 10.0) / 4.0, 22.0, s - 5.0));
        close(&b[6], (113.0, 90.0 + (2.0 * s - 10.0) / 4.0, 22.0, s - 5.0));
        let between_w = (s + 44.0) / 4.0;
        close(
            &b[7],
            (
                (240.0 + 124.0 + 408.0 - s) / 8.0,
                90.0 + s - 5.0,
                between_w,
                s,
            ),
        );
        close(
            &b[8],
            (
                (80.0 + 372.0 + 408.0 + s) / 8.0,
                90.0 + s - 5.0,
                between_w,
                s,
            ),
        );
        close(
            &b[9],
            (102.0 - s / 4.0, 90.0 + (3.0 * s - 10.0) / 2.0, s / 2.0, s),
        );
        close(
            &b[10],
            (102.0 + s / 4.0, 90.0 + (3.0 * s - 10.0) / 2.0, s / 2.0, s),
        );
    }

    #[test]
    fn default_gaps_make_the_upper_blocks_tile_the_shoulders() {
        let a = Anchor {
            xh: 200.0,
            yh: 40.0,
            wh: 30.0,
            ys: 90.0,
            hs: 12.0,
        };
        let b = body_blocks(&a, &Gaps::defaults(&a));
        let s = 30.0 * PHI * PHI;
        assert!((b[0].x - (200.0 - s / 2.0)).abs() < 1e-9);
        assert!((b[1].right() - (200.0 + s / 2.0)).abs() < 1e-9);
        assert!((b[0].right() - b[1].x).abs() < 1e-9);
    }

    #[test]
    fn body_config_wants_a_gap_threshold_above_zero_at_every_reachable_omega() {
        let (body, blobs) = (BodyConfig::default(), BlobConfig::default());
        assert!(body.validate(&blobs).is_ok());
        assert_eq!(body.gap_threshold(2.0), 60.0, "§2.3: 120° − 60°(ω − 1)");
        let reject = |c: &BodyConfig, b: &BlobConfig| {
            c.validate(b)
                .err()
                .map(|e| e.to_string())
                .unwrap_or_default()
        };
        // With the spec's T_G, ω = 3 leaves no gap threshold.
        let far = BlobConfig {
            omega_max: 3.0,
            ..BlobConfig::default()
        };
        let e = reject(&body, &far);
        assert!(
            e.contains("gap_threshold_deg: must be such that T_G")
                && e.contains("T_G = 0 at ω = 3"),
            "{e}"
        );
        let nan = BodyConfig {
            gap_threshold_per_omega: f32::NAN,
            ..BodyConfig::default()
        };
        let e = reject(&nan, &blobs);
        assert!(
            e.contains("gap_threshold_per_omega: must be finite, got NaN"),
            "{e}"
        );
        let no_cell = BodyConfig {
            gap_cell_per_head_width: 0.0,
            ..BodyConfig::default()
        };
        let e = reject(&no_cell, &blobs);
        assert!(e.contains("gap_cell_per_head_width: must be > 0"), "{e}");
    }

    #[test]
    fn vertical_filling_joins_touching_hits_in_a_column() {
        let r = vertical_fill(vec![(2, 5), (4, 5), (20, 5), (3, 9)], 2);
        assert_eq!(r.len(), 3);
        assert_eq!(r[0], Region::new(10.0, 4.0, 6.0, 10.0));
    }
}
