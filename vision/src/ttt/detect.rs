//! TTT detection (vision.md §3.1): for one template, the intensity probability
//! I = (NCC + 1)/2 of every window (OpenCV `TM_CCOEFF_NORMED`), the colour
//! probability C of every window by normalised back projection summed with an
//! integral image, the combined P = I(1 − γ) + γC and both success conditions.

use opencv::core::{Mat, Point, Rect, Size};
use opencv::imgproc;
use opencv::prelude::*;

use super::config::TttConfig;
use super::template::{Prepared, Template};
use crate::tracker::TrackError;

/// The combined probability of one window and its two parts (§3.1).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Score {
    /// P = I(1 − γ) + γC.
    pub p: f64,
    /// I = (NCC + 1)/2.
    pub i: f64,
    /// C = min(Σ_window f / Σ_template f, 1).
    pub c: f64,
}

/// P = I (1 − γ) + γ C (§3.1).
pub fn combine(i: f64, c: f64, gamma: f64) -> f64 {
    i * (1.0 - gamma) + gamma * c
}

/// The best window of a searched region.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// The window (working-scale pixels).
    pub rect: Rect,
    /// Its score P₁ and parts I₁, C₁.
    pub score: Score,
    /// P₂: the best P outside the exclusion neighbourhood of P₁ (0 when none).
    pub p2: f64,
    /// Whether both success conditions hold.
    pub found: bool,
}

/// The two maxima of a P map (§3.1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peak {
    /// Position (column, row) of P₁ in the map.
    pub at: (usize, usize),
    /// P₁, the best value.
    pub p1: f64,
    /// P₂, the best value with |dx| > half.0 or |dy| > half.1 from P₁ (0 when none).
    pub p2: f64,
}

/// P₁ and P₂ of a row-major map of `width` columns. The exclusion
/// neighbourhood of P₁ is the positions within `half` (columns, rows) of it:
/// half a 3×3-template area each way, so P₂ belongs to a different object.
pub fn peak(map: &[f32], width: usize, half: (usize, usize)) -> Peak {
    let (mut best, mut at) = (f32::NEG_INFINITY, 0usize);
    for (k, &v) in map.iter().enumerate() {
        if v > best {
            best = v;
            at = k;
        }
    }
    let (ax, ay) = (at % width.max(1), at / width.max(1));
    let mut p2 = 0f32;
    for (k, &v) in map.iter().enumerate() {
        let (x, y) = (k % width, k / width);
        if (x.abs_diff(ax) > half.0 || y.abs_diff(ay) > half.1) && v > p2 {
            p2 = v;
        }
    }
    Peak {
        at: (ax, ay),
        p1: f64::from(best.max(0.0)),
        p2: f64::from(p2),
    }
}

/// Both success conditions of §3.1: P₁ ≥ T₂ and
/// min((P₁ − P₂)/(1 − P₁), I₁, C₁) ≥ T₃, where P₁ = 1 passes the saliency term.
pub fn is_found(best: Score, p2: f64, cfg: &TttConfig) -> bool {
    if best.p < cfg.probability {
        return false;
    }
    let saliency = if best.p >= 1.0 {
        f64::INFINITY
    } else {
        (best.p - p2) / (1.0 - best.p)
    };
    saliency.min(best.i).min(best.c) >= cfg.saliency
}

/// The exclusion half-widths for a template of `size` (§3.1 "3×3-template-sized").
pub fn exclusion(size: Size, cfg: &TttConfig) -> (usize, usize) {
    let half = |side: i32| (f64::from(side) * cfg.neighbourhood / 2.0).floor() as usize;
    (half(size.width), half(size.height))
}

/// The local search region (§3.1): `search_factor` × the template size,
/// centred on `centre`, shifted inside and clipped to `frame`, never smaller
/// than the template unless the frame is (then the whole frame, where the
/// template is not searched).
pub fn local_region(centre: (f64, f64), size: Size, cfg: &TttConfig, frame: Rect) -> Rect {
    // `max` then `min`, not `clamp(s, f)`, which panics when the template is larger than a
    // frame of another size than the first one.
    let side = |s: i32, f: i32| {
        let wanted = (f64::from(s) * cfg.search_factor).ceil() as i32;
        wanted.max(s).min(f)
    };
    let (w, h) = (
        side(size.width, frame.width),
        side(size.height, frame.height),
    );
    let x = ((centre.0 - f64::from(w) / 2.0).round() as i32).clamp(0, frame.width - w);
    let y = ((centre.1 - f64::from(h) / 2.0).round() as i32).clamp(0, frame.height - h);
    Rect::new(x, y, w, h)
}

/// Fill `integral` ((w+1)·(h+1), row-major) with the integral image of the
/// back projection f[bin(pixel)] of `hist` over `region` of the bin image.
fn back_projection_integral(
    bins: &[u16],
    cols: usize,
    region: Rect,
    hist: &[f32],
    integral: &mut Vec<f64>,
) {
    let (w, h) = (region.width as usize, region.height as usize);
    integral.clear();
    integral.resize((w + 1) * (h + 1), 0.0);
    for y in 0..h {
        let start = (region.y as usize + y) * cols + region.x as usize;
        let mut row = 0f64;
        for (x, &b) in bins[start..start + w].iter().enumerate() {
            row += f64::from(hist[usize::from(b)]);
            integral[(y + 1) * (w + 1) + x + 1] = integral[y * (w + 1) + x + 1] + row;
        }
    }
}

/// C of the window at (x, y) of size (tw, th) from an integral of row stride `stride`.
fn window_colour(
    integral: &[f64],
    stride: usize,
    x: usize,
    y: usize,
    tw: usize,
    th: usize,
    denom: f64,
) -> f64 {
    let at = |xx: usize, yy: usize| integral[yy * stride + xx];
    let sum = at(x + tw, y + th) - at(x + tw, y) - at(x, y + th) + at(x, y);
    if denom > 0.0 {
        (sum / denom).min(1.0)
    } else {
        0.0
    }
}

/// C of every window of the template's size inside `region` (row-major, one
/// value per window position), computed with the back projection and an integral image.
pub fn colour_map(prep: &Prepared, t: &Template, region: Rect) -> Vec<f64> {
    let mut integral = Vec::new();
    back_projection_integral(
        &prep.bins,
        prep.cols() as usize,
        region,
        &t.hist,
        &mut integral,
    );
    let size = t.size();
    let (mw, mh) = (
        (region.width - size.width + 1) as usize,
        (region.height - size.height + 1) as usize,
    );
    let stride = region.width as usize + 1;
    (0..mw * mh)
        .map(|k| {
            let (w, h) = (size.width as usize, size.height as usize);
            window_colour(&integral, stride, k % mw, k / mw, w, h, t.self_score)
        })
        .collect()
}

/// Score of `t` on exactly one window `rect` of the template's size, computed
/// directly (NCC in f64, colour by summing f over the window's pixels).
pub fn score_window(prep: &Prepared, t: &Template, rect: Rect) -> Result<Score, TrackError> {
    let grey = Mat::roi(&prep.grey, rect)?;
    let i = (ncc(&grey, &t.grey)? + 1.0) / 2.0;
    let cols = prep.cols() as usize;
    let mut sum = 0f64;
    for y in rect.y..rect.y + rect.height {
        let start = y as usize * cols + rect.x as usize;
        sum += prep.bins[start..start + rect.width as usize]
            .iter()
            .map(|&b| f64::from(t.hist[usize::from(b)]))
            .sum::<f64>();
    }
    let c = if t.self_score > 0.0 {
        (sum / t.self_score).min(1.0)
    } else {
        0.0
    };
    Ok(Score {
        p: combine(i, c, t.gamma),
        i,
        c,
    })
}

/// NCC of two equally sized grey patches (the `TM_CCOEFF_NORMED` formula of
/// §3.1; 0 when either patch is flat, as OpenCV does).
pub fn ncc(a: &impl MatTraitConst, b: &impl MatTraitConst) -> Result<f64, TrackError> {
    let n = f64::from(a.rows() * a.cols());
    let (mut sa, mut sb) = (0f64, 0f64);
    for y in 0..a.rows() {
        sa += a
            .at_row::<u8>(y)?
            .iter()
            .map(|&v| f64::from(v))
            .sum::<f64>();
        sb += b
            .at_row::<u8>(y)?
            .iter()
            .map(|&v| f64::from(v))
            .sum::<f64>();
    }
    let (ma, mb) = (sa / n, sb / n);
    let (mut num, mut va, mut vb) = (0f64, 0f64, 0f64);
    for y in 0..a.rows() {
        for (&p, &q) in a.at_row::<u8>(y)?.iter().zip(b.at_row::<u8>(y)?) {
            let (da, db) = (f64::from(p) - ma, f64::from(q) - mb);
            num += da * db;
            va += da * da;
            vb += db * db;
        }
    }
    let den = (va * vb).sqrt();
    Ok(if den > f64::EPSILON {
        (num / den).clamp(-1.0, 1.0)
    } else {
        0.0
    })
}

/// Reusable buffers for searching regions (no per-frame allocation once sized).
#[derive(Default)]
pub struct Searcher {
    ncc: Mat,
    integral: Vec<f64>,
    p: Vec<f32>,
}

impl Searcher {
    /// Search `region` of `prep` for `t`: the best window, P₂ and the success test.
    /// `None` when the region is smaller than the template.
    pub fn search(
        &mut self,
        prep: &Prepared,
        t: &Template,
        region: Rect,
        cfg: &TttConfig,
    ) -> Result<Option<Hit>, TrackError> {
        let size = t.size();
        if region.width < size.width || region.height < size.height {
            return Ok(None);
        }
        let grey = Mat::roi(&prep.grey, region)?;
        imgproc::match_template_def(&grey, &t.grey, &mut self.ncc, imgproc::TM_CCOEFF_NORMED)?;
        back_projection_integral(
            &prep.bins,
            prep.cols() as usize,
            region,
            &t.hist,
            &mut self.integral,
        );
        let (mw, mh) = (self.ncc.cols() as usize, self.ncc.rows() as usize);
        let stride = region.width as usize + 1;
        let (tw, th) = (size.width as usize, size.height as usize);
        self.p.clear();
        for y in 0..mh {
            let row = self.ncc.at_row::<f32>(y as i32)?;
            for (x, &v) in row.iter().enumerate() {
                let i = intensity(v);
                let c = window_colour(&self.integral, stride, x, y, tw, th, t.self_score);
                self.p.push(combine(i, c, t.gamma) as f32);
            }
        }
        let pk = peak(&self.p, mw, exclusion(size, cfg));
        let (x, y) = pk.at;
        let i = intensity(*self.ncc.at_2d::<f32>(y as i32, x as i32)?);
        let c = window_colour(&self.integral, stride, x, y, tw, th, t.self_score);
        let score = Score {
            p: combine(i, c, t.gamma),
            i,
            c,
        };
        let rect = Rect::new(
            region.x + x as i32,
            region.y + y as i32,
            size.width,
            size.height,
        );
        Ok(Some(Hit {
            rect,
            score,
            p2: pk.p2,
            found: is_found(score, pk.p2, cfg),
        }))
    }
}

/// I = (NCC + 1)/2 from an OpenCV `TM_CCOEFF_NORMED` value (NaN of flat windows → 0.5).
fn intensity(ncc: f32) -> f64 {
    if ncc.is_finite() {
        (f64::from(ncc).clamp(-1.0, 1.0) + 1.0) / 2.0
    } else {
        0.5
    }
}

/// Result of [`match_template`]: the best window over all scales and whether it
/// passes the TTT detection test.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MatchResult {
    /// Whether the best window passes P ≥ T₂ and the saliency test (§3.1).
    pub found: bool,
    /// The best window in `frame` pixels.
    pub rect: Rect,
    /// The template scale that gave it.
    pub scale: f64,
    /// Its score.
    pub score: Score,
    /// P₂ of that search.
    pub p2: f64,
    /// Top-left of the window (convenience for callers placing a template).
    pub at: Point,
}

/// The TTT detection test of `template` (BGR) over the whole of `frame` (BGR) at
/// each of `scales` (vision.md §4 uses 0.8, 1.0, 1.25): the best-scoring window
/// over the scales, preferring one that passes the test. `None` when the
/// template does not fit the frame at any scale. A `cfg` that fails
/// [`TttConfig::validate`] is an error (its bin counts size the histograms).
pub fn match_template(
    frame: &Mat,
    template: &Mat,
    scales: &[f64],
    cfg: &TttConfig,
) -> Result<Option<MatchResult>, TrackError> {
    cfg.validate()?;
    crate::tracker::check_frame(frame)?;
    crate::tracker::check_frame(template)?;
    let mut prep = Prepared::default();
    prep.load(frame, cfg.rgb_bins)?;
    let base = Template::from_patch(template.try_clone()?, cfg, None)?;
    let mut searcher = Searcher::default();
    let mut best: Option<MatchResult> = None;
    for &scale in scales {
        let size = super::template::scaled_size(base.size(), scale);
        let t = if size == base.size() {
            None
        } else {
            Some(base.resized(size, cfg)?)
        };
        let Some(hit) =
            searcher.search(&prep, t.as_ref().unwrap_or(&base), prep.frame_rect(), cfg)?
        else {
            continue;
        };
        let better = best.is_none_or(|b| (hit.found, hit.score.p) > (b.found, b.score.p));
        if better {
            let at = Point::new(hit.rect.x, hit.rect.y);
            best = Some(MatchResult {
                found: hit.found,
                rect: hit.rect,
                scale,
                score: hit.score,
                p2: hit.p2,
                at,
            });
        }
    }
    Ok(best)
}

/// Score of template `a` on the patch of template `b` (re-sampled to `a`'s
/// size when they differ): the similarity used by S₁₂ and when adding to a tier (§3.2).
pub fn score_template(a: &Template, b: &Template, cfg: &TttConfig) -> Result<Score, TrackError> {
    let resized;
    let b = if a.size() == b.size() {
        b
    } else {
        resized = b.resized(a.size(), cfg)?;
        &resized
    };
    let i = (ncc(&a.grey, &b.grey)? + 1.0) / 2.0;
    let sum: f64 = b
        .bins
        .iter()
        .map(|&k| f64::from(a.hist[usize::from(k)]))
        .sum();
    let c = if a.self_score > 0.0 {
        (sum / a.self_score).min(1.0)
    } else {
        0.0
    };
    Ok(Score {
        p: combine(i, c, a.gamma),
        i,
        c,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg() -> TttConfig {
        TttConfig::faithful()
    }

    /// A 30×30 map of 0.5 with the given peaks.
    fn map(peaks: &[(usize, usize, f32)]) -> Vec<f32> {
        let mut m = vec![0.5f32; 30 * 30];
        for &(x, y, v) in peaks {
            m[y * 30 + x] = v;
        }
        m
    }

    fn found(m: &[f32], i: f64, c: f64) -> bool {
        let pk = peak(m, 30, exclusion(Size::new(4, 4), &cfg()));
        is_found(Score { p: pk.p1, i, c }, pk.p2, &cfg())
    }

    #[test]
    fn success_conditions_on_constructed_maps() {
        // A lone salient peak passes.
        assert!(found(&map(&[(10, 10, 0.95)]), 0.9, 0.9));
        // A rival far away: (0.95 - 0.93) / 0.05 = 0.4 < T3.
        assert!(!found(&map(&[(10, 10, 0.95), (25, 25, 0.93)]), 0.9, 0.9));
        // The same rival inside the 3×3-template neighbourhood (|d| ≤ 6) is ignored.
        assert!(found(&map(&[(10, 10, 0.95), (15, 14, 0.93)]), 0.9, 0.9));
        // Just outside it (|dx| = 7) it counts.
        assert!(!found(&map(&[(10, 10, 0.95), (17, 10, 0.93)]), 0.9, 0.9));
        // Below T2.
        assert!(!found(&map(&[(10, 10, 0.79)]), 0.9, 0.9));
        // P1 = 1 passes the saliency term even against an equal rival.
        assert!(found(&map(&[(10, 10, 1.0), (25, 25, 1.0)]), 1.0, 1.0));
        // I1 or C1 below T3.
        assert!(!found(&map(&[(10, 10, 0.95)]), 0.45, 0.9));
        assert!(!found(&map(&[(10, 10, 0.95)]), 0.9, 0.45));
    }

    #[test]
    fn p2_is_zero_when_no_window_lies_outside_the_neighbourhood() {
        let m = vec![0.9f32; 9];
        let pk = peak(&m, 3, (5, 5));
        assert_eq!((pk.p1, pk.p2), (f64::from(0.9f32), 0.0));
    }

    /// A deterministic textured BGR frame (see [`crate::ttt::synthetic`]).
    pub(crate) fn texture(cols: i32, rows: i32, seed: u64) -> Mat {
        crate::ttt::synthetic::texture(cols, rows, seed, 5, 1.5).unwrap()
    }

    #[test]
    fn colour_map_equals_a_direct_per_window_sum() {
        let frame = texture(48, 40, 7);
        let mut prep = Prepared::default();
        prep.load(&frame, 16).unwrap();
        let t = Template::cut(&prep, Rect::new(5, 6, 11, 9), &cfg(), None).unwrap();
        let region = Rect::new(3, 2, 40, 35);
        let map = colour_map(&prep, &t, region);
        let mw = (region.width - 11 + 1) as usize;
        assert_eq!(map.len(), mw * (35 - 9 + 1) as usize);
        for (k, &c) in map.iter().enumerate() {
            let rect = Rect::new(
                region.x + (k % mw) as i32,
                region.y + (k / mw) as i32,
                11,
                9,
            );
            let direct = score_window(&prep, &t, rect).unwrap().c;
            assert!(
                (c - direct).abs() < 1e-9,
                "window {rect:?}: {c} vs {direct}"
            );
        }
        let own = score_window(&prep, &t, Rect::new(5, 6, 11, 9)).unwrap();
        assert!((own.c - 1.0).abs() < 1e-12 && (own.i - 1.0).abs() < 1e-9);
    }

    #[test]
    fn local_search_equals_full_search_when_the_region_covers_the_frame() {
        let frame = texture(60, 45, 3);
        let mut prep = Prepared::default();
        prep.load(&frame, 16).unwrap();
        let t = Template::cut(&prep, Rect::new(20, 15, 12, 9), &cfg(), None).unwrap();
        let region = local_region((26.0, 19.5), t.size(), &cfg(), prep.frame_rect());
        assert_eq!(region, prep.frame_rect(), "5× a 12×9 template covers 60×45");
        let mut s = Searcher::default();
        let local = s.search(&prep, &t, region, &cfg()).unwrap();
        let full = s.search(&prep, &t, prep.frame_rect(), &cfg()).unwrap();
        assert_eq!(local, full);
        let hit = local.unwrap();
        assert_eq!(hit.rect, Rect::new(20, 15, 12, 9));
        assert!(hit.found);
        // The map agrees with the direct computation at the peak.
        let direct = score_window(&prep, &t, hit.rect).unwrap();
        assert!((direct.p - hit.score.p).abs() < 1e-4);
    }

    #[test]
    fn match_template_finds_a_rescaled_patch() {
        let frame = texture(120, 90, 11);
        let patch = Mat::roi(&frame, Rect::new(40, 30, 25, 25))
            .unwrap()
            .try_clone()
            .unwrap();
        let mut small = Mat::default();
        imgproc::resize(
            &patch,
            &mut small,
            Size::new(20, 20),
            0.0,
            0.0,
            imgproc::INTER_AREA,
        )
        .unwrap();
        let r = match_template(&frame, &small, &[0.8, 1.0, 1.25], &cfg())
            .unwrap()
            .unwrap();
        assert!(r.found, "{r:?}");
        assert_eq!(r.scale, 1.25);
        assert!(
            (r.rect.x - 40).abs() <= 1 && (r.rect.y - 30).abs() <= 1,
            "{r:?}"
        );
    }

    #[test]
    fn a_template_larger_than_the_frame_is_not_searched_not_a_panic() {
        let frame = Rect::new(0, 0, 20, 10);
        let region = local_region((10.0, 5.0), Size::new(30, 8), &cfg(), frame);
        assert_eq!(region, Rect::new(0, 0, 20, 10));
        let mut prep = Prepared::default();
        prep.load(&texture(20, 10, 3), 16).unwrap();
        let big = texture(30, 8, 4);
        let t = Template::from_patch(big, &cfg(), None).unwrap();
        assert!(Searcher::default()
            .search(&prep, &t, region, &cfg())
            .unwrap()
            .is_none());
    }

    #[test]
    fn match_template_refuses_a_config_without_bins() {
        let frame = texture(40, 30, 5);
        let patch = texture(10, 10, 6);
        for bad in [
            TttConfig {
                rgb_bins: 0,
                ..cfg()
            },
            TttConfig {
                hue_bins: 0,
                ..cfg()
            },
        ] {
            let r = match_template(&frame, &patch, &[1.0], &bad);
            assert!(matches!(r, Err(TrackError::Config(_))), "{r:?}");
        }
    }
}
