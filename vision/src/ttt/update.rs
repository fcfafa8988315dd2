//! Template maintenance of vision.md §3.2: the overlap O_ij, adding a region
//! to a tier (replace the least similar, else the found one when full, else
//! append, keeping time order) and the ±5 % size search behind p_m.

use opencv::core::{Rect, Size};

use super::config::TttConfig;
use super::detect::{local_region, score_template, Hit, Searcher};
use super::template::{Prepared, Template};
use crate::tracker::TrackError;

/// O_ij = W_ij H_ij / (min(W_i, W_j) · min(H_i, H_j)) (§3.2), W_ij × H_ij the intersection.
pub fn overlap(a: Rect, b: Rect) -> f64 {
    let w = (a.x + a.width).min(b.x + b.width) - a.x.max(b.x);
    let h = (a.y + a.height).min(b.y + b.height) - a.y.max(b.y);
    if w <= 0 || h <= 0 {
        return 0.0;
    }
    let den = f64::from(a.width.min(b.width)) * f64::from(a.height.min(b.height));
    f64::from(w) * f64::from(h) / den
}

/// Whether two regions overlap in the sense of O_ij ≥ T₄.
pub fn overlaps(a: Rect, b: Rect, cfg: &TttConfig) -> bool {
    overlap(a, b) >= cfg.overlap
}

/// Add `candidate` to `tier` (§3.2): compare it with every template of the
/// tier; if any similarity is below T₂ replace the least similar; else if the
/// tier is full replace the template that was found this frame (the oldest
/// when none of the tier was found); else append. New templates go last, so
/// the tier stays ordered by time (newest last).
pub fn add_to_tier(
    tier: &mut Vec<Template>,
    capacity: usize,
    candidate: Template,
    found: Option<usize>,
    cfg: &TttConfig,
) -> Result<(), TrackError> {
    let mut least: Option<(usize, f64)> = None;
    for (k, t) in tier.iter().enumerate() {
        let p = score_template(t, &candidate, cfg)?.p;
        if least.is_none_or(|(_, q)| p < q) {
            least = Some((k, p));
        }
    }
    let remove = match least {
        Some((k, p)) if p < cfg.probability => Some(k),
        _ if tier.len() >= capacity => Some(found.unwrap_or(0).min(tier.len() - 1)),
        _ => None,
    };
    if let Some(k) = remove {
        tier.remove(k);
    }
    tier.push(candidate);
    Ok(())
}

/// The sizes tried for p_m (§3.2): the template's own, −step and +step, never
/// below its minimum size.
pub fn size_steps(t: &Template, cfg: &TttConfig) -> [Size; 3] {
    let size = t.size();
    let scale = |f: f64| {
        let side = |s: i32, min: i32| ((f64::from(s) * f).round() as i32).max(min.min(s));
        Size::new(
            side(size.width, t.min_size.width),
            side(size.height, t.min_size.height),
        )
    };
    [size, scale(1.0 - cfg.size_step), scale(1.0 + cfg.size_step)]
}

/// p_m = max(p, p⁻, p⁺) (§3.2): `t` at its own size (already found at `hit`)
/// and re-sampled by ±`size_step`, each searched in a small region (`resize_region`
/// × its size) around the hit's centre. Returns the best hit.
pub fn best_size(
    searcher: &mut Searcher,
    prep: &Prepared,
    t: &Template,
    hit: Hit,
    cfg: &TttConfig,
) -> Result<Hit, TrackError> {
    let centre = centre(hit.rect);
    let mut best = hit;
    let frame = prep.frame_rect();
    let local = TttConfig {
        search_factor: cfg.resize_region,
        ..cfg.clone()
    };
    for size in size_steps(t, cfg).into_iter().skip(1) {
        if size == t.size() || size.width > frame.width || size.height > frame.height {
            continue;
        }
        let scaled = t.resized(size, cfg)?;
        let region = local_region(centre, size, &local, frame);
        if let Some(h) = searcher.search(prep, &scaled, region, cfg)? {
            if h.score.p > best.score.p {
                best = h;
            }
        }
    }
    Ok(best)
}

/// Centre of a rectangle.
pub fn centre(r: Rect) -> (f64, f64) {
    (
        f64::from(r.x) + f64::from(r.width) / 2.0,
        f64::from(r.y) + f64::from(r.height) / 2.0,
    )
}
