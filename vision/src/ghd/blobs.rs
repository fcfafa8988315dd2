//! Stage 2a of GHD: blob filtering with curve templates (vision.md §2.2).
//!
//! A head and a pair of shoulders both look, at the right scale, like an arch:
//! an upper-left corner (template C₁) and an upper-right corner (C₂) on the
//! same row. Each 3×3 template is slid over every scaled orientation map and
//! scored by the weighted difference ψ; C₁ and C₂ hits on one row are joined
//! ("horizontal filling") and the connected filled cells are the blobs. When
//! fewer than two blobs form, the tolerance ω grows by 0.5 up to 2.

use serde::{Deserialize, Serialize};

use super::check::{check, count, ordered, POSITIVE};
use super::geom::{fold_diff, Region, PHI};
use super::gradients::ScaledMap;
use super::GhdError;

/// A 3×3 orientation template: the used cells as (row, column, θ in degrees);
/// the unused cells (∅) are simply absent.
pub type Template = &'static [(usize, usize, f32)];

/// C₁, the upper-left corner: [[∅, 116.57, 90], [153.43, ∅, ∅], [180, ∅, ∅]] (§2.2).
pub const C1: Template = &[(0, 1, 116.57), (0, 2, 90.0), (1, 0, 153.43), (2, 0, 180.0)];

/// C₂, the upper-right corner: [[90, 63.43, ∅], [∅, ∅, 26.57], [∅, ∅, 0]] (§2.2).
pub const C2: Template = &[(0, 0, 90.0), (0, 1, 63.43), (1, 2, 26.57), (2, 2, 0.0)];

/// Tunables of blob filtering (vision.md §2.2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct BlobConfig {
    /// Base curve threshold in degrees: a curve is detected where ψ ≤ `curve_threshold_deg` · ω
    /// (spec: T_c = 30° · ω). Above 0: ψ ≥ 0, so a threshold of 0 keeps exact matches only.
    pub curve_threshold_deg: f32,
    /// Starting tolerance ω (spec: 1), above 0.
    pub omega_start: f32,
    /// Increment of ω when fewer than `min_blobs` blobs formed (spec: 0.5): above 0, and
    /// large enough that `omega_max` is reached in at most [`MAX_OMEGA_STEPS`] steps
    /// (each step reruns the blob search over all eight maps; at 0 the retry never ends).
    pub omega_step: f32,
    /// Largest ω tried (spec: 2), at least `omega_start`.
    pub omega_max: f32,
    /// Fewer blobs than this triggers the retry (spec: 2), at least 1.
    pub min_blobs: usize,
}

/// The most ω steps [`BlobConfig::validate`] allows from `omega_start` to `omega_max`
/// (the spec takes two: ω = 1, 1.5, 2).
pub const MAX_OMEGA_STEPS: f32 = 32.0;

impl BlobConfig {
    /// Every field in the range its doc comment gives, or [`GhdError::Config`] naming it.
    pub fn validate(&self) -> Result<(), GhdError> {
        check("curve_threshold_deg", self.curve_threshold_deg, POSITIVE)?;
        check("omega_start", self.omega_start, POSITIVE)?;
        check("omega_max", self.omega_max, POSITIVE)?;
        let (start, max, step) = (self.omega_start, self.omega_max, self.omega_step);
        let got = format!("{max} < omega_start {start}");
        ordered("omega_max", max >= start, "≥ omega_start", got)?;
        check("omega_step", step, POSITIVE)?;
        let steps = (max - start) / step;
        let got = format!("{step} ({steps} steps from {start} to {max})");
        let order = format!("≥ (omega_max − omega_start) / {MAX_OMEGA_STEPS}");
        ordered("omega_step", steps <= MAX_OMEGA_STEPS, &order, got)?;
        // Below half an f32 unit of `omega_max`, ω + step == ω and ω stops growing.
        let got = format!("{step} at omega_max {max}");
        let order = "large enough to change ω at omega_max (f32)";
        ordered("omega_step", max + step > max, order, got)?;
        count("min_blobs", self.min_blobs)
    }
}

impl Default for BlobConfig {
    fn default() -> Self {
        Self {
            curve_threshold_deg: 30.0,
            omega_start: 1.0,
            omega_step: 0.5,
            omega_max: 2.0,
            min_blobs: 2,
        }
    }
}

/// Which curve template matched.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Curve {
    /// Upper-left corner C₁.
    C1,
    /// Upper-right corner C₂.
    C2,
}

/// One template hit: the top-left cell of the 3×3 window on the map of block size `step`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CurveHit {
    /// Which template.
    pub curve: Curve,
    /// Block size of the map (working pixels per cell).
    pub step: usize,
    /// Row of the window's top-left cell.
    pub row: usize,
    /// Column of the window's top-left cell.
    pub col: usize,
    /// The weighted difference ψ at this window, degrees.
    pub psi: f32,
}

/// A blob: connected cells filled between a C₁ and a C₂ hit, in working pixels.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Blob {
    /// Bounding box of the filled cells.
    pub region: Region,
    /// Centroid of the filled cells (x, y).
    pub centroid: (f64, f64),
    /// Block size of the map it was found on.
    pub step: usize,
}

/// What blob filtering produced, with the ω that was finally used.
#[derive(Debug, Clone, Default)]
pub struct BlobResult {
    /// All blobs of all scales.
    pub blobs: Vec<Blob>,
    /// All curve hits of the final ω (debug layer).
    pub hits: Vec<CurveHit>,
    /// The tolerance ω at which the retry loop stopped.
    pub omega: f32,
}

/// The weighted difference ψ = R · Σ Δθ / Σ r_p of the template with its
/// top-left cell at (`row`, `col`) (§2.2); infinite where all used cells are flat.
pub fn weighted_difference(map: &ScaledMap, t: Template, row: usize, col: usize) -> f32 {
    let (mut sum_d, mut sum_r) = (0.0f32, 0.0f32);
    for &(r, c, theta) in t {
        let (y, x) = (row + r, col + c);
        sum_d += fold_diff(theta, map.orientation.at(x, y));
        sum_r += map.magnitude.at(x, y);
    }
    if sum_r > 0.0 {
        map.max_magnitude * sum_d / sum_r
    } else {
        f32::INFINITY
    }
}

/// Every window of `map` where template `t` scores ψ ≤ `threshold`, as (row, col, ψ).
pub fn match_template(map: &ScaledMap, t: Template, threshold: f32) -> Vec<(usize, usize, f32)> {
    let (w, h) = (map.orientation.w, map.orientation.h);
    match_template_in(map, t, threshold, (0, 0, w, h))
}

/// [`match_template`] restricted to windows whose top-left cell lies in
/// `cells = (col0, row0, col1, row1)` (exclusive ends; clipped to the map).
pub fn match_template_in(
    map: &ScaledMap,
    t: Template,
    threshold: f32,
    cells: (usize, usize, usize, usize),
) -> Vec<(usize, usize, f32)> {
    let (w, h) = (map.orientation.w, map.orientation.h);
    let (c0, r0, c1, r1) = cells;
    let mut out = Vec::new();
    for row in r0..r1.min(h.saturating_sub(2)) {
        for col in c0..c1.min(w.saturating_sub(2)) {
            let psi = weighted_difference(map, t, row, col);
            if psi <= threshold {
                out.push((row, col, psi));
            }
        }
    }
    out
}

/// Horizontal filling on one map: each C₁ hit joins the nearest C₂ hit on the
/// same row at or to its right, when they are at most T_d = H·φ/(2φ+1) cells
/// apart (H = map height); the 3×3 windows of both and everything between
/// are filled. Returns the filled cells (row-major, map size).
fn fill_rows(map: &ScaledMap, c1: &[(usize, usize, f32)], c2: &[(usize, usize, f32)]) -> Vec<bool> {
    let (w, h) = (map.orientation.w, map.orientation.h);
    let t_d = h as f64 * PHI / (2.0 * PHI + 1.0);
    let mut filled = vec![false; w * h];
    for &(row, col, _) in c1 {
        let partner = c2
            .iter()
            .filter(|&&(r, c, _)| r == row && c >= col && (c - col) as f64 <= t_d)
            .map(|&(_, c, _)| c)
            .min();
        if let Some(end) = partner {
            for y in row..(row + 3).min(h) {
                filled[y * w + col..y * w + (end + 3).min(w)].fill(true);
            }
        }
    }
    filled
}

/// Connected components (4-neighbour) of the filled cells, as blobs in working pixels.
fn components(filled: &[bool], w: usize, h: usize, step: usize) -> Vec<Blob> {
    let mut seen = vec![false; filled.len()];
    let mut blobs = Vec::new();
    let mut stack = Vec::new();
    for start in 0..filled.len() {
        if !filled[start] || seen[start] {
            continue;
        }
        let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
        let (mut sx, mut sy, mut n) = (0.0, 0.0, 0.0);
        seen[start] = true;
        stack.push(start);
        while let Some(i) = stack.pop() {
            let (x, y) = (i % w, i / w);
            (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
            sx += x as f64 + 0.5;
            sy += y as f64 + 0.5;
            n += 1.0;
            let mut visit = |j: usize| {
                if filled[j] && !seen[j] {
                    seen[j] = true;
                    stack.push(j);
                }
            };
            if x > 0 {
                visit(i - 1);
            }
            if x + 1 < w {
                visit(i + 1);
            }
            if y > 0 {
                visit(i - w);
            }
            if y + 1 < h {
                visit(i + w);
            }
        }
        let s = step as f64;
        blobs.push(Blob {
            region: Region::new(
                x0 as f64 * s,
                y0 as f64 * s,
                (x1 - x0 + 1) as f64 * s,
                (y1 - y0 + 1) as f64 * s,
            ),
            centroid: (sx / n * s, sy / n * s),
            step,
        });
    }
    blobs
}

/// Blobs of every map at one tolerance ω, and the hits that made them.
fn blobs_at(maps: &[ScaledMap], threshold: f32) -> (Vec<Blob>, Vec<CurveHit>) {
    let mut blobs = Vec::new();
    let mut hits = Vec::new();
    for map in maps {
        let c1 = match_template(map, C1, threshold);
        let c2 = match_template(map, C2, threshold);
        let filled = fill_rows(map, &c1, &c2);
        blobs.extend(components(
            &filled,
            map.orientation.w,
            map.orientation.h,
            map.step,
        ));
        for (curve, list) in [(Curve::C1, &c1), (Curve::C2, &c2)] {
            hits.extend(list.iter().map(|&(row, col, psi)| CurveHit {
                curve,
                step: map.step,
                row,
                col,
                psi,
            }));
        }
    }
    (blobs, hits)
}

/// Blob filtering with the ω retry loop (§2.2): ω starts at `omega_start`
/// and grows by `omega_step` while fewer than `min_blobs` blobs form, up to `omega_max`.
/// The loop ends for a config that passes [`BlobConfig::validate`].
pub fn find_blobs(maps: &[ScaledMap], cfg: &BlobConfig) -> BlobResult {
    let mut omega = cfg.omega_start;
    loop {
        let (blobs, hits) = blobs_at(maps, cfg.curve_threshold_deg * omega);
        let step = cfg.omega_step;
        if blobs.len() >= cfg.min_blobs || omega + step > cfg.omega_max + 1e-6 {
            return BlobResult { blobs, hits, omega };
        }
        omega += step;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ghd::geom::Plane;

    /// A map whose every cell has magnitude 1 and orientation `f(x, y)`.
    fn map_from(w: usize, h: usize, f: impl Fn(usize, usize) -> f32) -> ScaledMap {
        let data = (0..h)
            .flat_map(|y| (0..w).map(move |x| (x, y)))
            .map(|(x, y)| f(x, y))
            .collect();
        ScaledMap {
            step: 1,
            magnitude: Plane::filled(w, h, 1.0),
            orientation: Plane { w, h, data },
            max_magnitude: 1.0,
        }
    }

    /// Write a template's angles into a map at (row, col).
    fn stamp(map: &mut ScaledMap, t: Template, row: usize, col: usize) {
        for &(r, c, theta) in t {
            let w = map.orientation.w;
            map.orientation.data[(row + r) * w + col + c] = theta % 180.0;
        }
    }

    #[test]
    fn perfect_match_has_zero_weighted_difference() {
        let mut m = map_from(5, 5, |_, _| 45.0);
        stamp(&mut m, C1, 1, 1);
        assert_eq!(weighted_difference(&m, C1, 1, 1), 0.0);
        stamp(&mut m, C2, 0, 0);
        assert_eq!(weighted_difference(&m, C2, 0, 0), 0.0);
    }

    #[test]
    fn weighted_difference_scales_with_weak_edges() {
        let mut m = map_from(3, 3, |_, _| 0.0);
        stamp(&mut m, C1, 0, 0);
        m.orientation.data[2] = 60.0; // cell (0, 2): 30° off
                                      // ψ = R · ΣΔθ / Σr = 1 · 30 / 4.
        assert!((weighted_difference(&m, C1, 0, 0) - 7.5).abs() < 1e-4);
        m.magnitude = Plane::filled(3, 3, 0.5);
        // Half-strength edges under the same R double ψ.
        assert!((weighted_difference(&m, C1, 0, 0) - 15.0).abs() < 1e-4);
    }

    /// Orientation of an ideal drawn outline: the gradient direction of a
    /// filled rounded box (head over shoulders) at each cell.
    fn head_and_shoulders() -> ScaledMap {
        // 24 × 48 cells (T_d = 48·φ/(2φ+1) ≈ 18 cells): head arch at columns
        // 9..14 from row 2; shoulder arch at columns 3..20 from row 9.
        let mut m = map_from(24, 48, |_, _| 45.0);
        m.magnitude = Plane::filled(24, 48, 0.05);
        let put = |m: &mut ScaledMap, t: Template, row: usize, col: usize| {
            stamp(m, t, row, col);
            for &(r, c, _) in t {
                m.magnitude.data[(row + r) * 24 + col + c] = 1.0;
            }
        };
        put(&mut m, C1, 2, 9);
        put(&mut m, C2, 2, 12);
        put(&mut m, C1, 9, 3);
        put(&mut m, C2, 9, 18);
        m
    }

    #[test]
    fn drawn_head_and_shoulders_give_c1_c2_hits_at_the_corners() {
        let m = head_and_shoulders();
        let c1: Vec<_> = match_template(&m, C1, 30.0)
            .into_iter()
            .map(|(r, c, _)| (r, c))
            .collect();
        let c2: Vec<_> = match_template(&m, C2, 30.0)
            .into_iter()
            .map(|(r, c, _)| (r, c))
            .collect();
        assert_eq!(c1, vec![(2, 9), (9, 3)]);
        assert_eq!(c2, vec![(2, 12), (9, 18)]);
    }

    #[test]
    fn horizontal_filling_makes_a_head_blob_and_a_shoulder_blob() {
        let m = head_and_shoulders();
        let (blobs, hits) = blobs_at(std::slice::from_ref(&m), 30.0);
        assert_eq!(hits.len(), 4);
        assert_eq!(blobs.len(), 2);
        let head = blobs.iter().find(|b| b.region.y == 2.0).map(|b| b.region);
        let shoulders = blobs.iter().find(|b| b.region.y == 9.0).map(|b| b.region);
        assert_eq!(head, Some(Region::new(9.0, 2.0, 6.0, 3.0)));
        assert_eq!(shoulders, Some(Region::new(3.0, 9.0, 18.0, 3.0)));
    }

    #[test]
    fn blob_config_rejects_what_would_stall_or_skip_the_retry() {
        assert!(BlobConfig::default().validate().is_ok());
        let d = BlobConfig::default;
        let cases = [
            (
                BlobConfig {
                    omega_step: 0.0,
                    ..d()
                },
                "omega_step: must be > 0 and finite, got 0",
            ),
            (
                BlobConfig {
                    omega_step: 1e-3,
                    ..d()
                },
                "omega_step: must be ≥ (omega_max − omega_start) / 32",
            ),
            (
                BlobConfig {
                    omega_start: 2.0,
                    omega_step: 1e-9,
                    ..d()
                },
                "omega_step: must be large enough to change ω at omega_max",
            ),
            (
                BlobConfig {
                    omega_max: 0.5,
                    ..d()
                },
                "omega_max: must be ≥ omega_start, got 0.5 < omega_start 1",
            ),
            (
                BlobConfig {
                    curve_threshold_deg: f32::NAN,
                    ..d()
                },
                "curve_threshold_deg: must be > 0 and finite, got NaN",
            ),
            (
                BlobConfig {
                    omega_start: f32::INFINITY,
                    ..d()
                },
                "omega_start: must be > 0 and finite, got inf",
            ),
            (
                BlobConfig {
                    min_blobs: 0,
                    ..d()
                },
                "min_blobs: must be ≥ 1, got 0",
            ),
        ];
        crate::ghd::check::assert_each_rejected(cases, BlobConfig::validate);
    }

    #[test]
    fn omega_grows_until_two_blobs_or_the_limit() {
        // A flat image (no edges): no blobs at any ω, so the loop stops at ω = 2.
        let mut m = map_from(12, 12, |_, _| 0.0);
        m.magnitude = Plane::filled(12, 12, 0.0);
        m.max_magnitude = 0.0;
        let r = find_blobs(&[m], &BlobConfig::default());
        assert_eq!(r.omega, 2.0);
        // The drawn figure forms its two blobs at ω = 1.
        let r = find_blobs(&[head_and_shoulders()], &BlobConfig::default());
        assert_eq!((r.omega, r.blobs.len()), (1.0, 2));
    }
}
