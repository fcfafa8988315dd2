//! Target acquisition (vision.md §4): find *the* person of the photo among the
//! people GHD sees in a live frame.
//!
//! Both tests of drone.md §4.4 must hold: the human detector found a person, and
//! that person's upper-body square matches the photo template under the TTT
//! detection test (P ≥ T₂ and the saliency test) at scales 0.8, 1.0 and 1.25;
//! the station's test also asks the matched window to share colours with the
//! template ([`AcquireConfig::station`], vision.md §4.1).
//! The winning region is cut from the *live* frame (not the photo) to become the
//! tracker's tier-1 template, and k = upper-body height / square side is kept for
//! the distance estimate D = f · 0.276 H_T / (k · side) (drone.md §4.1).
//!
//! Design decision: scoring works on plain candidate squares
//! ([`score_squares`]), so it is tested on constructed frames without GHD, and
//! [`acquire`] only glues GHD's multi-person output to it.

use opencv::core::{Mat, Rect, Size};
use opencv::imgproc;
use opencv::prelude::*;
use serde::{Deserialize, Serialize};

use crate::ghd::{Detection, Ghd, GhdError, Region};
use crate::tracker::TrackError;
use crate::ttt::template::colour_shares;
use crate::ttt::{match_template, TttConfig};

/// Why acquisition could not run. A frame without a matching person is not an
/// error (it is an [`Acquisition`] with no target).
#[derive(Debug, thiserror::Error)]
pub enum AcquireError {
    /// GHD found no person in the target photo.
    #[error("no person found in the photo")]
    NoPerson,
    /// The person found is too small to give a usable template.
    #[error("the person in the photo is too small: template side {0} px (need at least {1} px)")]
    TooSmall(i32, i32),
    /// The human detector failed.
    #[error(transparent)]
    Ghd(#[from] GhdError),
    /// The template test failed.
    #[error(transparent)]
    Track(#[from] TrackError),
    /// An OpenCV call failed.
    #[error("opencv: {0}")]
    Cv(#[from] opencv::Error),
}

/// Tunables of acquisition (vision.md §4). `Default` is the spec.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct AcquireConfig {
    /// Template scales tried against each candidate (vision.md §4: 0.8, 1.0, 1.25).
    pub scales: Vec<f64>,
    /// The search region around a candidate's square grows by this fraction of
    /// its side on every side, so a square GHD placed a little off still matches.
    pub search_margin: f64,
    /// Smallest usable template side in pixels (the TTT minimum, vision.md §3.4).
    pub min_side: i32,
    /// The TTT thresholds used by the detection test (T₁, T₂, T₃, bins).
    pub ttt: TttConfig,
    /// Least colour overlap of the matched window with the template for a pass
    /// ([`SquareScore::colour_overlap`], vision.md §4.1; 0 = no such test, the spec's).
    pub min_colour_overlap: f64,
}

impl Default for AcquireConfig {
    fn default() -> Self {
        Self {
            scales: vec![0.8, 1.0, 1.25],
            search_margin: 0.5,
            min_side: 16,
            ttt: TttConfig::faithful(),
            min_colour_overlap: 0.0,
        }
    }
}

/// Template scales of the station's test ([`AcquireConfig::station`]).
const STATION_SCALES: usize = 9;

/// Least colour overlap of the station's test ([`AcquireConfig::station`], vision.md §4.1).
/// Why 0.4: the overlap is the share of the window's colours that the template has too;
/// the same garment under the simulator's light and compression kept at least 0.52 of
/// them in every view acquired on the development photos, while a window of one of the
/// template's colours keeps only that colour's share (0.25 for the black sleeve that
/// photo 0092's template matched on a look-alike).
const STATION_MIN_COLOUR_OVERLAP: f64 = 0.4;

/// Bins per RGB channel of the station test's colour histogram ([`AcquireConfig::station`];
/// the tracker's: 16).
const STATION_RGB_BINS: u32 = 8;

impl AcquireConfig {
    /// The station's test: the spec's scale range 0.8–1.25 sampled at nine scales ≈ 5.7 %
    /// apart (geometric) instead of three 25 % apart. Why: most refused views of the right
    /// person fail P ≥ T₂ by a little (I ≈ 0.74, vision.md §4.1), and NCC between two
    /// detailed images falls fast with a scale mismatch: with three scales a person whose
    /// square is 12 % off GHD's is matched 12 % off. Finer steps raise I only where the
    /// template really fits, which is why this does not let other people through the way a
    /// blur did (vision.md §4.1). `pursuit eval acquire`: views acquired 0.70 → 0.76 on dev
    /// and val alike, false acquisitions unchanged (3 dev, 0 val).
    ///
    /// And a coarser colour histogram, 8 bins a channel instead of the tracker's 16
    /// (`STATION_RGB_BINS`). Why: the tracker compares a frame with frames of the same
    /// camera, the acquisition a frame with a photo from another camera, under other light
    /// and before the drone's compression; a garment 16 levels of a channel darker is
    /// another 16-level bin, and C, the colour term, falls to near 0. With 32-level bins
    /// `pursuit eval acquire` acquired the person in more views on both splits and the
    /// look-alikes in no more (vision.md §4.1).
    ///
    /// And the colour overlap test (`STATION_MIN_COLOUR_OVERLAP`). Why: C is one-sided (§3.1):
    /// Σ_window f / Σ_template f reaches 1 for any window whose pixels fall in the template's
    /// most frequent bins, so a small window on a uniform dark patch of another person can
    /// pass with C = 1 when the template holds that dark colour; the overlap of the two
    /// histograms counts only the share the two have in common.
    pub fn station() -> Self {
        let (lo, hi) = (0.8f64, 1.25f64);
        let step = (hi / lo).ln() / (STATION_SCALES - 1) as f64;
        let scales = (0..STATION_SCALES)
            .map(|k| {
                let s = lo * (step * k as f64).exp();
                (s * 1000.0).round() / 1000.0
            })
            .collect();
        Self {
            scales,
            ttt: TttConfig {
                rgb_bins: STATION_RGB_BINS,
                ..TttConfig::faithful()
            },
            min_colour_overlap: STATION_MIN_COLOUR_OVERLAP,
            ..Self::default()
        }
    }

    /// Check the settings: scales positive and finite, the margin in range, the TTT
    /// thresholds valid.
    pub fn validate(&self) -> Result<(), TrackError> {
        let bad = |what: &str| Err(TrackError::Config(what.into()));
        if self.scales.is_empty() || !self.scales.iter().all(|s| s.is_finite() && *s > 0.0) {
            return bad("acquire.scales must be positive numbers, at least one");
        }
        if !(0.0..=2.0).contains(&self.search_margin) {
            return bad("acquire.search_margin must be in 0..=2");
        }
        if self.min_side < 4 {
            return bad("acquire.min_side must be at least 4 pixels");
        }
        if !(0.0..=1.0).contains(&self.min_colour_overlap) {
            return bad("acquire.min_colour_overlap must be in 0..=1");
        }
        self.ttt.validate()
    }
}

/// The target as extracted from its photo: the upper-body template and the
/// part boxes GHD found (photo pixels).
#[derive(Debug, Clone)]
pub struct PhotoTarget {
    /// The template: the largest square centred in the upper body (vision.md §2.4), BGR.
    pub template: Mat,
    /// Where the template was cut from, photo pixels.
    pub square: Rect,
    /// GHD's part boxes in photo pixels.
    pub parts: crate::ghd::Parts,
    /// GHD's probability for this person.
    pub probability: f64,
    /// GHD's segmentation of the person at the photo's size (255 = head, upper or lower
    /// body; vision.md §2.4): what the simulator cuts a placed person out with.
    pub mask: Option<Mat>,
    /// The upper garment of the graph-cut variants at the photo's size (255 = garment).
    pub garment: Option<Mat>,
}

impl PhotoTarget {
    /// Run GHD on `photo` (BGR) and cut the template of the most probable person.
    pub fn from_photo(ghd: &Ghd, photo: &Mat, cfg: &AcquireConfig) -> Result<Self, AcquireError> {
        let detection = ghd.detect(photo)?;
        let best = detection.best.ok_or(AcquireError::NoPerson)?;
        let frame = Rect::new(0, 0, photo.cols(), photo.rows());
        let square = to_rect(&best.parts.template) & frame;
        let side = square.width.min(square.height);
        if side < cfg.min_side {
            return Err(AcquireError::TooSmall(side, cfg.min_side));
        }
        let template = Mat::roi(photo, square)?.try_clone()?;
        let size = photo.size()?;
        let garment = match &best.garment {
            Some(g) => Some(mask_at(g, size)?),
            None => None,
        };
        Ok(Self {
            template,
            square,
            mask: Some(mask_at(&best.mask, size)?),
            garment,
            parts: best.parts,
            probability: best.probability,
        })
    }
}

/// A working-size GHD mask as a binary `Mat` (255 where non-zero) resized to `size`.
fn mask_at(m: &crate::ghd::Mask, size: Size) -> Result<Mat, AcquireError> {
    if m.w == 0 || m.h == 0 || m.data.len() != m.w * m.h {
        return Ok(Mat::zeros_size(size, opencv::core::CV_8UC1)?.to_mat()?);
    }
    let bin: Vec<u8> = m
        .data
        .iter()
        .map(|&v| if v == 0 { 0 } else { 255 })
        .collect();
    let rows = i32::try_from(m.h).unwrap_or(i32::MAX);
    let flat = Mat::from_slice(&bin)?;
    let small = flat.reshape(1, rows)?.try_clone()?;
    let mut out = Mat::default();
    imgproc::resize(&small, &mut out, size, 0.0, 0.0, imgproc::INTER_NEAREST)?;
    Ok(out)
}

/// How one candidate square compares with the photo template.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SquareScore {
    /// The candidate's square as given, frame pixels.
    pub square: Rect,
    /// The best-matching window near it (frame pixels); the tracker's first
    /// template when this candidate is acquired.
    pub matched: Rect,
    /// Combined probability P of that window (vision.md §3.1).
    pub p: f64,
    /// The intensity part I = (NCC + 1)/2 of P. With P, C and P₂ it says which condition
    /// of a failed test failed.
    pub i: f64,
    /// The colour part C of P.
    pub c: f64,
    /// P₂, the best P outside P₁'s neighbourhood (0 when none).
    pub p2: f64,
    /// The colour overlap Σ_b min(h_w(b), h_t(b)) of the matched window's and the
    /// template's joint RGB histograms, each summing to 1: unlike C it is symmetric, so a
    /// window of one of the template's colours only scores that colour's share.
    pub colour_overlap: f64,
    /// Whether it passes the TTT detection test (P ≥ T₂ and saliency) and the colour
    /// overlap is at least [`AcquireConfig::min_colour_overlap`].
    pub passes: bool,
}

/// One person seen in the live frame, with the template test's verdict.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScoredCandidate {
    /// Stable index within this frame (what `POST /api/target/select` names).
    pub id: usize,
    /// GHD's person box, frame pixels.
    pub person: Rect,
    /// GHD's upper-body box, frame pixels.
    pub upper_body: Rect,
    /// GHD's probability that this is a person.
    pub probability: f64,
    /// The template test.
    pub score: SquareScore,
}

impl ScoredCandidate {
    /// k = upper-body height / template side, kept for the distance estimate
    /// (vision.md §4, drone.md §4.1).
    pub fn k_ratio(&self) -> f64 {
        let side = self.score.matched.height.max(1);
        f64::from(self.upper_body.height) / f64::from(side)
    }
}

/// The outcome of acquisition on one frame.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Acquisition {
    /// Every person GHD reported, scored against the photo template.
    pub candidates: Vec<ScoredCandidate>,
    /// Index into `candidates` of the acquired target: the best-scoring
    /// candidate that passes the test; `None` when nobody passes.
    pub target: Option<usize>,
}

impl Acquisition {
    /// The acquired candidate, if any.
    pub fn acquired(&self) -> Option<&ScoredCandidate> {
        self.target.and_then(|i| self.candidates.get(i))
    }
}

/// Score each candidate `square` of `frame` against `template` with the TTT
/// detection test at the configured scales (vision.md §4) and the colour-overlap
/// condition ([`AcquireConfig::min_colour_overlap`]). The template is first
/// resampled to the square's side, then searched in a region around the square;
/// the overlap is asked of the best window found there only.
pub fn score_squares(
    frame: &Mat,
    squares: &[Rect],
    template: &Mat,
    cfg: &AcquireConfig,
) -> Result<Vec<SquareScore>, AcquireError> {
    crate::tracker::check_frame(frame)?;
    crate::tracker::check_frame(template)?;
    let bounds = Rect::new(0, 0, frame.cols(), frame.rows());
    squares
        .iter()
        .map(|&square| score_square(frame, bounds, square, template, cfg))
        .collect()
}

fn score_square(
    frame: &Mat,
    bounds: Rect,
    square: Rect,
    template: &Mat,
    cfg: &AcquireConfig,
) -> Result<SquareScore, AcquireError> {
    let rejected = SquareScore {
        square,
        matched: square,
        ..SquareScore::default()
    };
    let clipped = square & bounds;
    let side = clipped.width.min(clipped.height);
    if side < cfg.min_side {
        return Ok(rejected);
    }
    let margin = (f64::from(side) * cfg.search_margin).round() as i32;
    let region = Rect::new(
        clipped.x - margin,
        clipped.y - margin,
        clipped.width + 2 * margin,
        clipped.height + 2 * margin,
    ) & bounds;
    let mut resized = Mat::default();
    imgproc::resize(
        template,
        &mut resized,
        Size::new(side, side),
        0.0,
        0.0,
        imgproc::INTER_AREA,
    )?;
    let roi = Mat::roi(frame, region)?.try_clone()?;
    let Some(hit) = match_template(&roi, &resized, &cfg.scales, &cfg.ttt)? else {
        return Ok(rejected);
    };
    let matched = Rect::new(
        hit.rect.x + region.x,
        hit.rect.y + region.y,
        hit.rect.width,
        hit.rect.height,
    );
    let overlap = colour_overlap(&resized, &Mat::roi(frame, matched)?, cfg.ttt.rgb_bins)?;
    Ok(SquareScore {
        square,
        matched,
        p: hit.score.p,
        i: hit.score.i,
        c: hit.score.c,
        p2: hit.p2,
        colour_overlap: overlap,
        passes: hit.found && overlap >= cfg.min_colour_overlap,
    })
}

/// Σ_b min(a_b, b_b) over the joint RGB histograms of two BGR patches, each summing to 1
/// ([`SquareScore::colour_overlap`]).
fn colour_overlap(
    a: &impl MatTraitConst,
    b: &impl MatTraitConst,
    rgb_bins: u32,
) -> Result<f64, TrackError> {
    let (ha, hb) = (colour_shares(a, rgb_bins)?, colour_shares(b, rgb_bins)?);
    Ok(ha.iter().zip(&hb).map(|(x, y)| x.min(*y)).sum())
}

/// Pick the acquired target among scored candidates: the highest P that passes.
fn choose(candidates: &[ScoredCandidate]) -> Option<usize> {
    candidates
        .iter()
        .enumerate()
        .filter(|(_, c)| c.score.passes)
        .max_by(|a, b| a.1.score.p.total_cmp(&b.1.score.p))
        .map(|(i, _)| i)
}

/// Score GHD's candidates of one frame against the photo target.
pub fn score_detection(
    frame: &Mat,
    detection: &Detection,
    target: &PhotoTarget,
    cfg: &AcquireConfig,
) -> Result<Acquisition, AcquireError> {
    let squares: Vec<Rect> = detection
        .candidates
        .iter()
        .map(|c| to_rect(&c.parts.template))
        .collect();
    let scores = score_squares(frame, &squares, &target.template, cfg)?;
    let candidates: Vec<ScoredCandidate> = detection
        .candidates
        .iter()
        .zip(scores)
        .enumerate()
        .map(|(id, (c, score))| ScoredCandidate {
            id,
            person: to_rect(&c.parts.person),
            upper_body: to_rect(&c.parts.upper_body),
            probability: c.probability,
            score,
        })
        .collect();
    let target = choose(&candidates);
    Ok(Acquisition { candidates, target })
}

/// Run GHD on `frame` and acquire the photo's person (vision.md §4).
pub fn acquire(
    ghd: &Ghd,
    frame: &Mat,
    target: &PhotoTarget,
    cfg: &AcquireConfig,
) -> Result<Acquisition, AcquireError> {
    let detection = ghd.detect_candidates(frame)?;
    score_detection(frame, &detection, target, cfg)
}

/// [`acquire`] with GHD run on `region` of `frame` only — the surroundings
/// of a tracked person, when the loop re-verifies its track — and the
/// candidates scored on the whole frame (so the search margin around each
/// square is not cut by the crop). GHD's cost grows with the pixels it
/// sees; its face cut-offs do not change below 500 px (vision.md §2.2).
/// A region with no usable area gives an acquisition without candidates.
pub fn acquire_in(
    ghd: &Ghd,
    frame: &Mat,
    region: Rect,
    target: &PhotoTarget,
    cfg: &AcquireConfig,
) -> Result<Acquisition, AcquireError> {
    let region = region & Rect::new(0, 0, frame.cols(), frame.rows());
    if region.width < cfg.min_side || region.height < cfg.min_side {
        return Ok(Acquisition::default());
    }
    let crop = Mat::roi(frame, region)?.try_clone()?;
    let mut detection = ghd.detect_candidates(&crop)?;
    let (dx, dy) = (f64::from(region.x), f64::from(region.y));
    for c in &mut detection.candidates {
        c.parts = c.parts.shifted(dx, dy);
    }
    score_detection(frame, &detection, target, cfg)
}

/// A rectangle as `[x, y, w, h]`, the form the station's JSON (API, reports) gives boxes in.
pub fn xywh(r: Rect) -> [i32; 4] {
    [r.x, r.y, r.width, r.height]
}

/// A GHD region rounded to integer pixels.
pub fn to_rect(r: &Region) -> Rect {
    let x = r.x.round() as i32;
    let y = r.y.round() as i32;
    Rect::new(
        x,
        y,
        (r.x + r.w).round() as i32 - x,
        (r.y + r.h).round() as i32 - y,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use opencv::core::{Scalar, Vec3b, CV_8UC3};

    /// A deterministic textured patch (a pseudo-random colour pattern from `seed`).
    fn texture(side: i32, seed: u32) -> Mat {
        let mut m = Mat::new_rows_cols_with_default(side, side, CV_8UC3, Scalar::all(0.0)).unwrap();
        let mut s = seed.wrapping_mul(2_654_435_761).max(1);
        for y in 0..side {
            for x in 0..side {
                s ^= s << 13;
                s ^= s >> 17;
                s ^= s << 5;
                let block = ((x / 6) * 7 + (y / 6) * 13) as u32 ^ s >> 24;
                let v = Vec3b::from([
                    (block.wrapping_mul(37) % 256) as u8,
                    ((block >> 2).wrapping_mul(91) % 256) as u8,
                    (seed.wrapping_mul(53).wrapping_add(block) % 256) as u8,
                ]);
                *m.at_2d_mut::<Vec3b>(y, x).unwrap() = v;
            }
        }
        m
    }

    fn paste(frame: &mut Mat, patch: &Mat, at: (i32, i32)) {
        let r = Rect::new(at.0, at.1, patch.cols(), patch.rows());
        let mut dst = Mat::roi_mut(frame, r).unwrap();
        patch.copy_to(&mut dst).unwrap();
    }

    fn grey_frame() -> Mat {
        Mat::new_rows_cols_with_default(360, 640, CV_8UC3, Scalar::all(90.0)).unwrap()
    }

    #[test]
    fn the_station_samples_the_spec_range_geometrically_and_includes_one() {
        let s = AcquireConfig::station();
        s.validate().unwrap();
        assert_eq!(s.scales.len(), 9);
        assert_eq!((s.scales[0], s.scales[4], s.scales[8]), (0.8, 1.0, 1.25));
        for w in s.scales.windows(2) {
            let ratio = w[1] / w[0];
            assert!((ratio - 1.057).abs() < 0.002, "{w:?}");
        }
        let spec = AcquireConfig::default().ttt;
        assert_eq!(
            s.ttt,
            TttConfig {
                rgb_bins: 8,
                ..spec
            },
            "the scales and the colour bins differ, nothing else"
        );
        assert_eq!(
            AcquireConfig::default().min_colour_overlap,
            0.0,
            "the spec's test"
        );
        assert_eq!(s.min_colour_overlap, STATION_MIN_COLOUR_OVERLAP);
    }

    /// `side × side` of one BGR colour.
    fn plain(side: i32, bgr: [f64; 3]) -> Mat {
        let colour = Scalar::new(bgr[0], bgr[1], bgr[2], 0.0);
        Mat::new_rows_cols_with_default(side, side, CV_8UC3, colour).unwrap()
    }

    #[test]
    fn the_colour_overlap_is_the_share_of_colours_both_patches_hold() {
        // A template a quarter black and three quarters blue, like a blue top between black
        // sleeves: a black window overlaps it by the black quarter only, whatever C gives
        // it (C reaches 1 where black is the template's most frequent bin).
        const BLACK: [f64; 3] = [5.0, 5.0, 5.0];
        const BLUE: [f64; 3] = [200.0, 40.0, 20.0];
        let mut template = plain(40, BLUE);
        paste(&mut template, &plain(20, BLACK), (0, 0));
        let overlap = |a: &Mat, b: &Mat| colour_overlap(a, b, STATION_RGB_BINS).unwrap();
        let (black, blue) = (plain(24, BLACK), plain(24, BLUE));
        assert!((overlap(&template, &black) - 0.25).abs() < 1e-9);
        assert!(
            (overlap(&black, &template) - 0.25).abs() < 1e-9,
            "symmetric"
        );
        assert!((overlap(&template, &blue) - 0.75).abs() < 1e-9);
        assert!((overlap(&template, &template) - 1.0).abs() < 1e-9);
        assert_eq!(overlap(&black, &blue), 0.0);
    }

    #[test]
    fn a_window_that_shares_too_little_colour_is_refused_whatever_p_says() {
        // The frame holds the target's pattern in grey: the same structure, none of its
        // colours. With the thresholds of P at 0 only the colour overlap can refuse it.
        let target = texture(48, 7);
        let mut grey = Mat::default();
        imgproc::cvt_color_def(&target, &mut grey, imgproc::COLOR_BGR2GRAY).unwrap();
        let mut seen = Mat::default();
        imgproc::cvt_color_def(&grey, &mut seen, imgproc::COLOR_GRAY2BGR).unwrap();
        let mut frame = grey_frame();
        paste(&mut frame, &seen, (300, 120));
        // GHD's square a little off the pattern: the overlap is the matched window's.
        let square = [Rect::new(306, 126, 48, 48)];
        let open = AcquireConfig {
            ttt: TttConfig {
                probability: 0.0,
                saliency: 0.0,
                ..AcquireConfig::station().ttt
            },
            min_colour_overlap: 0.0,
            ..AcquireConfig::station()
        };
        let gated = AcquireConfig {
            min_colour_overlap: STATION_MIN_COLOUR_OVERLAP,
            ..open.clone()
        };
        let a = score_squares(&frame, &square, &target, &open).unwrap()[0];
        let b = score_squares(&frame, &square, &target, &gated).unwrap()[0];
        assert!(a.passes && a.i > 0.99, "{a:?}");
        assert_eq!(a.matched, Rect::new(300, 120, 48, 48));
        assert!(a.colour_overlap < STATION_MIN_COLOUR_OVERLAP, "{a:?}");
        assert!(!b.passes, "{b:?}");
        assert_eq!((a.matched, a.colour_overlap), (b.matched, b.colour_overlap));
        // The target itself keeps all of its colours.
        paste(&mut frame, &target, (300, 120));
        let c = score_squares(&frame, &square, &target, &gated).unwrap()[0];
        assert!(c.passes && c.colour_overlap > 0.99, "{c:?}");
    }

    #[test]
    fn the_station_test_passes_a_garment_another_camera_sees_a_little_darker() {
        // Channels 80–89 in the photo, 66–75 in the frame: another 16-level bin, the same
        // 32-level one; the pattern is the same (NCC 1).
        let mut photo = Mat::default();
        texture(48, 11)
            .convert_to(&mut photo, -1, 9.0 / 255.0, 80.0)
            .unwrap();
        let mut seen = Mat::default();
        photo.convert_to(&mut seen, -1, 1.0, -14.0).unwrap();
        let mut frame = grey_frame();
        paste(&mut frame, &seen, (300, 120));
        let square = [Rect::new(300, 120, 48, 48)];
        let spec = score_squares(&frame, &square, &photo, &AcquireConfig::default()).unwrap();
        let station = score_squares(&frame, &square, &photo, &AcquireConfig::station()).unwrap();
        assert!(spec[0].c < 0.05 && !spec[0].passes, "{:?}", spec[0]);
        assert!(station[0].c > 0.95 && station[0].passes, "{:?}", station[0]);
    }

    #[test]
    fn the_matching_square_passes_and_a_distractor_does_not() {
        let target = texture(48, 7);
        let other = texture(48, 99);
        let mut frame = grey_frame();
        paste(&mut frame, &other, (100, 100));
        paste(&mut frame, &target, (400, 150));
        let squares = [Rect::new(100, 100, 48, 48), Rect::new(400, 150, 48, 48)];
        for cfg in [AcquireConfig::default(), AcquireConfig::station()] {
            let scores = score_squares(&frame, &squares, &target, &cfg).unwrap();
            assert!(!scores[0].passes, "distractor passed: {:?}", scores[0]);
            assert!(scores[1].passes, "target failed: {:?}", scores[1]);
            assert_eq!(scores[1].matched, Rect::new(400, 150, 48, 48));
            assert!(scores[1].p > scores[0].p);
        }
    }

    #[test]
    fn a_square_placed_off_still_finds_the_target_nearby() {
        let target = texture(40, 3);
        let mut frame = grey_frame();
        paste(&mut frame, &target, (300, 120));
        let scores = score_squares(
            &frame,
            &[Rect::new(310, 128, 40, 40)],
            &target,
            &AcquireConfig::default(),
        )
        .unwrap();
        assert!(scores[0].passes);
        assert_eq!(scores[0].matched, Rect::new(300, 120, 40, 40));
    }

    #[test]
    fn a_larger_photo_template_is_resampled_to_the_candidate_size() {
        let live = texture(40, 11);
        let mut photo = Mat::default();
        imgproc::resize(
            &live,
            &mut photo,
            Size::new(120, 120),
            0.0,
            0.0,
            imgproc::INTER_NEAREST,
        )
        .unwrap();
        let mut frame = grey_frame();
        paste(&mut frame, &live, (200, 200));
        let scores = score_squares(
            &frame,
            &[Rect::new(200, 200, 40, 40)],
            &photo,
            &AcquireConfig::default(),
        )
        .unwrap();
        assert!(scores[0].p > 0.8, "{:?}", scores[0]);
    }

    #[test]
    fn tiny_or_outside_squares_are_rejected_not_errors() {
        let target = texture(32, 5);
        let frame = grey_frame();
        let squares = [Rect::new(10, 10, 8, 8), Rect::new(700, 400, 40, 40)];
        let scores = score_squares(&frame, &squares, &target, &AcquireConfig::default()).unwrap();
        assert!(scores.iter().all(|s| !s.passes && s.p == 0.0));
    }

    #[test]
    fn settings_out_of_range_are_refused() {
        assert!(AcquireConfig::default().validate().is_ok());
        let with = |f: fn(&mut AcquireConfig)| {
            let mut c = AcquireConfig::default();
            f(&mut c);
            c.validate()
        };
        assert!(with(|c| c.search_margin = f64::NAN).is_err());
        assert!(with(|c| c.scales.clear()).is_err());
        assert!(with(|c| c.scales = vec![1.0, 0.0]).is_err());
        assert!(with(|c| c.search_margin = 3.0).is_err());
        assert!(with(|c| c.min_side = 0).is_err());
        assert!(with(|c| c.min_colour_overlap = 1.5).is_err());
        assert!(with(|c| c.min_colour_overlap = f64::NAN).is_err());
        assert!(with(|c| c.min_colour_overlap = 1.0).is_ok());
        // A joint bin index is a u16: 40³ cells fit, 41³ would wrap.
        assert!(with(|c| c.ttt.rgb_bins = 40).is_ok());
        assert!(with(|c| c.ttt.rgb_bins = 41).is_err());
    }

    #[test]
    fn choose_takes_the_best_passing_candidate() {
        let mk = |id, p, passes| ScoredCandidate {
            id,
            person: Rect::default(),
            upper_body: Rect::new(0, 0, 10, 30),
            probability: 0.5,
            score: SquareScore {
                square: Rect::default(),
                matched: Rect::new(0, 0, 10, 10),
                p,
                passes,
                ..SquareScore::default()
            },
        };
        let c = [mk(0, 0.95, false), mk(1, 0.85, true), mk(2, 0.9, true)];
        assert_eq!(choose(&c), Some(2));
        assert_eq!(choose(&c[..1]), None);
        assert!((c[2].k_ratio() - 3.0).abs() < 1e-12);
    }

    #[test]
    fn a_photo_without_a_person_is_a_clear_error() {
        let ghd = Ghd::new(crate::ghd::GhdConfig::default())
            .expect("face cascade (make deps installs opencv-data)");
        let blank = Mat::new_rows_cols_with_default(200, 200, CV_8UC3, Scalar::all(0.0)).unwrap();
        let err = PhotoTarget::from_photo(&ghd, &blank, &AcquireConfig::default()).unwrap_err();
        assert!(
            matches!(err, AcquireError::NoPerson | AcquireError::TooSmall(..)),
            "{err}"
        );
    }
}
