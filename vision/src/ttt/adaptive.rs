//! [`Adaptive`]: the improved TTT tracker behind the [`Tracker`] trait
//! (vision.md §3.5; `ttt-adaptive-bgr`, the best variant and the pursuit loop's tracker):
//! the tiers
//! of vision.md §3 kept to the two that carry the method, with the fixes
//! found by diagnosing where the faithful tracker loses people on real
//! footage (`pursuit eval track` compares them; docs/results.md):
//!
//! - tier 1, the stable template, is the first one and never changes (no
//!   drift); tier 2, the unstable one, is blended with every confident match
//!   (learning rate, `update_min`) instead of replaced by it, so one bad
//!   match cannot take it over. A window's I is the better of the two NCCs.
//! - NCC runs on the three BGR channels ([`window::features`]), not on grey.
//! - The frame is resampled so the template is always ~`template_side` px
//!   (cost independent of the target's size; continuous scales).
//! - The search window is centred on a damped constant-velocity prediction
//!   and P pays a quadratic penalty for distance from it (a similar person
//!   further away loses).
//! - The colour probability is a foreground/background likelihood
//!   ([`colour`]), not the object histogram alone.
//! - Scale: after localisation, the box takes the scale that median flow
//!   measures ([`flow`]: points followed from the last frame, not a template,
//!   which agrees with itself at the box's own size and so let the box lag a
//!   several-fold change). Then the template is matched at ±`scale_step`
//!   around it (tier-2 size re-adjustment of §3.2, every
//!   frame), scored by P plus the box's colour contrast (P's colour part alone
//!   pulls the box onto the target's interior, vision.md §3.5); a changed scale must beat the
//!   current one by the scale prior, and its I must be higher too: the colour
//!   part favours a smaller box at any size, so a change needs the template's
//!   agreement (vision.md §3.5).
//! - While P is below `lost_below` the target is reported lost, the box and
//!   the models are kept, and the search widens (full-frame fallback of §3.1
//!   bounded to a neighbourhood, since a person reappears near where they were lost).
//! - Drift guard (`learn_min_stable`, vision.md §3.5): tier 2 and the colour model learn
//!   only from a box the stable template still recognises (the S₁₂ check of §3.2), so a
//!   box that slid onto background texture is not learned and cannot pull tier 2 after it.

pub mod colour;
pub mod config;
pub mod fft2;
pub mod flow;
pub mod ncc;
pub mod response;
pub mod window;

use opencv::core::{self, Mat, Rect, Size};
use opencv::prelude::*;

use self::colour::{box_mean, ColourModel};
use self::config::AdaptiveConfig;
use self::flow::ScaleFlow;
use self::ncc::{Correlator, Template};
use self::response::{intensity, Peak, Prior, Response};
use self::window::{features, Centre, Sampler};
use crate::tracker::{check_frame, clip_box, TrackError, TrackOutput, Tracker};

/// A relative (width, height) scale of the box.
type Scale = (f64, f64);

/// The current scale.
const UNIT: Scale = (1.0, 1.0);

/// Margin (working pixels) of the windows searched for a scale change: the
/// position is known, only a small shift is allowed, and the margin is the
/// ring against which the colour contrast of the box is measured.
const SCALE_MARGIN: i32 = 3;

/// Mean colour likelihood of the template-sized box at `at` minus that of
/// the rest of the `window` (from the window's likelihood integral).
fn contrast(integral: &[f64], window: Size, tsize: Size, at: (usize, usize)) -> f64 {
    let (w, h) = (window.width as usize, window.height as usize);
    let (tw, th) = (tsize.width as usize, tsize.height as usize);
    let stride = w + 1;
    let inside = box_mean(integral, stride, at.0, at.1, tw, th);
    let ring_area = (w * h - tw * th) as f64;
    if ring_area <= 0.0 {
        return 0.0;
    }
    let total = box_mean(integral, stride, 0, 0, w, h) * (w * h) as f64;
    let ring = (total - inside * (tw * th) as f64) / ring_area;
    inside - ring
}

/// Reused working buffers (no per-frame allocation once sized).
#[derive(Default)]
struct Buffers {
    sampler: Sampler,
    bgr: Mat,
    /// The NCC features of `bgr`: its three channels as f32 ([`features`]).
    features: Mat,
    correlator: Correlator,
    ncc_stable: Mat,
    ncc_adaptive: Mat,
    ncc: Mat,
    integral: Vec<f64>,
    response: Response,
    blend: Mat,
}

impl Buffers {
    /// Sample the `size` window at `centre` and `factor` into `bgr` and its NCC features
    /// into `features`.
    fn sample_features(
        &mut self,
        frame: &Mat,
        centre: Centre,
        factor: (f64, f64),
        size: Size,
    ) -> Result<(), TrackError> {
        self.sampler
            .sample(frame, centre, factor, size, &mut self.bgr)?;
        features(&self.bgr, &mut self.features)
    }
}

/// One search result: the peak, the factor it was searched at and which tier won.
#[derive(Debug, Clone, Copy)]
struct Found {
    peak: Peak,
    /// Colour contrast of the found box: mean likelihood inside minus in
    /// the rest of the searched window (high when the box fits the object).
    contrast: f64,
    centre: Centre,
    /// Relative (width, height) scale of the box it was searched at.
    scale: Scale,
    tier: u8,
    /// I of the stable (tier-1) template at the found box.
    i_stable: f64,
}

/// The adaptive tracker: its settings and, once initialised, its state.
pub struct Adaptive {
    name: String,
    cfg: AdaptiveConfig,
    state: Option<State>,
}

impl Adaptive {
    /// An adaptive tracker called `name` with `cfg` (validated).
    pub fn new(name: impl Into<String>, cfg: AdaptiveConfig) -> Result<Self, TrackError> {
        cfg.validate()?;
        Ok(Self {
            name: name.into(),
            cfg,
            state: None,
        })
    }

    /// The configuration in use.
    pub fn config(&self) -> &AdaptiveConfig {
        &self.cfg
    }
}

impl Tracker for Adaptive {
    fn init(&mut self, frame: &Mat, bbox: Rect) -> Result<(), TrackError> {
        self.state = Some(State::init(&self.cfg, frame, bbox)?);
        Ok(())
    }

    fn update(&mut self, frame: &Mat) -> Result<TrackOutput, TrackError> {
        let state = self.state.as_mut().ok_or(TrackError::NotInitialised)?;
        state.update(frame)
    }

    fn name(&self) -> &str {
        &self.name
    }
}

/// The tracker's state between frames.
struct State {
    cfg: AdaptiveConfig,
    /// Template size in working pixels.
    tsize: Size,
    /// Target box size in frame pixels.
    box_size: (f64, f64),
    centre: Centre,
    velocity: (f64, f64),
    lost: bool,
    /// Tier 1: the first template, never changed.
    stable: Template,
    /// Tier 2: the blended template.
    adaptive: Template,
    colour: ColourModel,
    /// The last frame's window and point grid, for the scale by median flow ([`flow`]).
    flow: ScaleFlow,
    buf: Buffers,
}

impl State {
    /// Start on `bbox` of `frame`.
    fn init(cfg: &AdaptiveConfig, frame: &Mat, bbox: Rect) -> Result<Self, TrackError> {
        check_frame(frame)?;
        let bbox = clip_box(frame, bbox)?;
        let (bw, bh) = (f64::from(bbox.width), f64::from(bbox.height));
        let f = cfg.template_side / (bw * bh).sqrt();
        let tsize = Size::new(
            ((bw * f).round() as i32).max(4),
            ((bh * f).round() as i32).max(4),
        );
        let centre = (
            f64::from(bbox.x) + bw / 2.0 - 0.5,
            f64::from(bbox.y) + bh / 2.0 - 0.5,
        );
        let mut buf = Buffers::default();
        buf.sampler.new_frame();
        let f = (f64::from(tsize.width) / bw, f64::from(tsize.height) / bh);
        buf.sample_features(frame, centre, f, tsize)?;
        let mut me = Self {
            cfg: cfg.clone(),
            tsize,
            box_size: (bw, bh),
            centre,
            velocity: (0.0, 0.0),
            lost: false,
            stable: Template::new(buf.features.try_clone()?)?,
            adaptive: Template::new(buf.features.try_clone()?)?,
            colour: ColourModel::new(cfg.colour_bins),
            flow: ScaleFlow::default(),
            buf,
        };
        me.learn_colour(frame, 1.0)?;
        me.remember_flow(frame)?;
        Ok(me)
    }

    /// Working pixels per frame pixel (x, y) at relative scale `scale` of the current box.
    fn factor(&self, scale: Scale) -> (f64, f64) {
        let (bw, bh) = self.box_size;
        (
            f64::from(self.tsize.width) / (bw * scale.0),
            f64::from(self.tsize.height) / (bh * scale.1),
        )
    }

    /// The template's geometric-mean side in working pixels.
    fn side(&self) -> f64 {
        (f64::from(self.tsize.width) * f64::from(self.tsize.height)).sqrt()
    }

    /// The margin (working pixels) around the template in a search window.
    fn margin(&self) -> i32 {
        let side = self.side();
        let widen = if self.lost { self.cfg.lost_widen } else { 1.0 };
        (side * self.cfg.search_margin * widen).round() as i32
    }

    /// Learn the colour model from a window around the current box.
    fn learn_colour(&mut self, frame: &Mat, rate: f64) -> Result<(), TrackError> {
        let m = self.margin();
        let size = Size::new(self.tsize.width + 2 * m, self.tsize.height + 2 * m);
        let f = self.factor(UNIT);
        let b = &mut self.buf;
        b.sampler.sample(frame, self.centre, f, size, &mut b.bgr)?;
        let object = Rect::new(m, m, self.tsize.width, self.tsize.height);
        self.colour.learn(&b.bgr, object, rate)
    }

    /// Search a window with `margin` around `centre` at `scale`, penalising
    /// distance from the window's middle by `penalty`; a position scores the better of
    /// both tiers.
    fn search(
        &mut self,
        frame: &Mat,
        centre: Centre,
        scale: Scale,
        margin: i32,
        penalty: f64,
    ) -> Result<Option<Found>, TrackError> {
        let f = self.factor(scale);
        let size = Size::new(
            self.tsize.width + 2 * margin,
            self.tsize.height + 2 * margin,
        );
        let radius = self.side() * self.cfg.search_margin;
        let b = &mut self.buf;
        b.sample_features(frame, centre, f, size)?;
        b.correlator.load(&b.features, self.tsize)?;
        b.correlator.ncc(&mut self.stable, &mut b.ncc_stable)?;
        b.correlator.ncc(&mut self.adaptive, &mut b.ncc_adaptive)?;
        core::max(&b.ncc_stable, &b.ncc_adaptive, &mut b.ncc)?;
        self.colour.integral(&b.bgr, &mut b.integral)?;
        let prior = Prior {
            x: f64::from(margin),
            y: f64::from(margin),
            radius,
            penalty,
        };
        let tsize = (self.tsize.width as usize, self.tsize.height as usize);
        let stride = size.width as usize + 1;
        let weight = self.cfg.colour_weight;
        let Some(peak) = b
            .response
            .peak(&b.ncc, &b.integral, stride, tsize, weight, &prior)?
        else {
            return Ok(None);
        };
        let (x, y) = (peak.at.0 as i32, peak.at.1 as i32);
        let contrast = contrast(&b.integral, size, self.tsize, peak.at);
        let adaptive_here = *b.ncc_adaptive.at_2d::<f32>(y, x)?;
        let stable_here = *b.ncc_stable.at_2d::<f32>(y, x)?;
        let tier = if stable_here >= adaptive_here { 1 } else { 2 };
        let moved = (
            (peak.x - f64::from(margin)) / f.0,
            (peak.y - f64::from(margin)) / f.1,
        );
        Ok(Some(Found {
            peak,
            contrast,
            centre: (centre.0 + moved.0, centre.1 + moved.1),
            scale,
            tier,
            i_stable: intensity(stable_here),
        }))
    }

    /// Locate the target in the next frame.
    fn update(&mut self, frame: &Mat) -> Result<TrackOutput, TrackError> {
        check_frame(frame)?;
        self.buf.sampler.new_frame();
        let d = self.cfg.velocity_damping;
        let predicted = (
            self.centre.0 + d * self.velocity.0,
            self.centre.1 + d * self.velocity.1,
        );
        let margin = self.margin();
        let Some(mut best) =
            self.search(frame, predicted, UNIT, margin, self.cfg.motion_penalty)?
        else {
            self.flow.forget();
            return Ok(self.output(None));
        };
        let size_before = self.box_size;
        if let Some(s) = self.flow_scale(frame, best.centre)? {
            self.box_size = (self.box_size.0 * s, self.box_size.1 * s);
        }
        if let Some(found) = self.search_scale(frame, best.centre)? {
            best = found;
        }
        if best.peak.p < self.cfg.lost_below {
            self.lost = true;
            self.velocity = (0.0, 0.0);
            self.box_size = size_before;
            self.flow.forget();
            return Ok(self.output(None));
        }
        self.lost = false;
        self.velocity = (best.centre.0 - self.centre.0, best.centre.1 - self.centre.1);
        self.centre = best.centre;
        self.box_size = (
            self.box_size.0 * best.scale.0,
            self.box_size.1 * best.scale.1,
        );
        let resembles = self.cfg.learn_min_stable.is_none_or(|m| best.i_stable >= m);
        if best.peak.p >= self.cfg.update_min && resembles {
            self.learn(frame)?;
        }
        self.remember_flow(frame)?;
        Ok(self.output(Some(best)))
    }

    /// The working window the flow measures in: the template and half a template side
    /// all round (room for the points' Lucas–Kanade windows at the box's rim).
    fn flow_window(&self) -> Size {
        let m = (self.side() / 2.0).round() as i32;
        Size::new(self.tsize.width + 2 * m, self.tsize.height + 2 * m)
    }

    /// Keep the window around the current box for the next frame's flow.
    fn remember_flow(&mut self, frame: &Mat) -> Result<(), TrackError> {
        if self.cfg.flow_max_step == 0.0 {
            return Ok(());
        }
        let (f, size) = (self.factor(UNIT), self.flow_window());
        let b = &mut self.buf;
        b.sampler.sample(frame, self.centre, f, size, &mut b.bgr)?;
        self.flow.remember(&b.bgr, self.tsize)
    }

    /// The target's scale since the last frame by median flow ([`flow`]), clipped to
    /// 1 ± `flow_max_step`: the window around the localised `centre` at the last frame's
    /// working factor against the one remembered then. Why a scale from points and not
    /// from the templates: vision.md §3.5 (the box lagged a several-fold change).
    fn flow_scale(&mut self, frame: &Mat, centre: Centre) -> Result<Option<f64>, TrackError> {
        let max = self.cfg.flow_max_step;
        if max == 0.0 {
            return Ok(None);
        }
        let (f, size) = (self.factor(UNIT), self.flow_window());
        let b = &mut self.buf;
        b.sampler.sample(frame, centre, f, size, &mut b.bgr)?;
        self.flow.scale(&b.bgr, max)
    }

    /// The scale change around the localised `centre`, if one wins: the box
    /// at ±`scale_step` scored by P (times the scale prior when changed)
    /// plus the weighted colour contrast, among the changes whose I beats the
    /// current scale's. Why the veto: P's colour part C, the mean object
    /// likelihood inside the box, rises as the box shrinks at any size (the
    /// likelihood tapers over the target's rim, and on a drone-view target the
    /// rim is much of it); the template's I peaks at the size it was taken at.
    /// Without the veto the box shrank to ½–⅔ of a small person's side (val
    /// size_log_ratio −0.49, with the veto −0.19, both before the scale by median
    /// flow); scored without C it grew instead (vision.md §3.5).
    fn search_scale(&mut self, frame: &Mat, centre: Centre) -> Result<Option<Found>, TrackError> {
        let (up, down) = (1.0 + self.cfg.scale_step, 1.0 / (1.0 + self.cfg.scale_step));
        let colour = self.cfg.scale_colour;
        let score = |f: &Found, prior: f64| f.peak.p * prior + colour * f.contrast;
        let Some(here) = self.search(frame, centre, UNIT, SCALE_MARGIN, 0.0)? else {
            return Ok(None);
        };
        let mut top = (score(&here, 1.0), None);
        for scale in [(up, up), (down, down)] {
            let Some(found) = self.search(frame, centre, scale, SCALE_MARGIN, 0.0)? else {
                continue;
            };
            let s = score(&found, self.cfg.scale_prior);
            if s > top.0 && found.peak.i > here.peak.i {
                top = (s, Some(found));
            }
        }
        Ok(top.1)
    }

    /// Blend the current patch into the tier-2 template and the colour model.
    fn learn(&mut self, frame: &Mat) -> Result<(), TrackError> {
        let rate = self.cfg.learning_rate;
        let f = self.factor(UNIT);
        let b = &mut self.buf;
        b.sample_features(frame, self.centre, f, self.tsize)?;
        core::add_weighted(
            self.adaptive.image(),
            1.0 - rate,
            &b.features,
            rate,
            0.0,
            &mut b.blend,
            -1,
        )?;
        b.blend = self.adaptive.replace(std::mem::take(&mut b.blend))?;
        self.learn_colour(frame, rate)
    }

    /// The current box in frame pixels (0-based top-left, at least 1×1).
    fn bbox(&self) -> Rect {
        let (bw, bh) = self.box_size;
        let x = self.centre.0 + 0.5 - bw / 2.0;
        let y = self.centre.1 + 0.5 - bh / 2.0;
        Rect::new(
            x.round() as i32,
            y.round() as i32,
            (bw.round() as i32).max(1),
            (bh.round() as i32).max(1),
        )
    }

    fn output(&self, found: Option<Found>) -> TrackOutput {
        TrackOutput {
            bbox: self.bbox(),
            confidence: found.map_or(0.0, |f| f.peak.p),
            tier: found.map(|f| f.tier),
            found: found.is_some(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use opencv::core::{Scalar, CV_8UC3};

    /// A 200×160 grey frame with `obj` pasted at (80, 60).
    fn frame(obj: &Mat) -> Mat {
        let mut m = Mat::new_rows_cols_with_default(160, 200, CV_8UC3, Scalar::all(110.0)).unwrap();
        let mut roi = Mat::roi_mut(&mut m, Rect::new(80, 60, obj.cols(), obj.rows())).unwrap();
        obj.copy_to(&mut roi).unwrap();
        m
    }

    /// The first frame's object, and the second's: the same object with a fifth of another
    /// texture blended in (same place, same colours, a somewhat changed look).
    fn frames() -> (Mat, Mat) {
        let texture = |seed| crate::ttt::synthetic::texture(40, 40, seed, 5, 1.5).unwrap();
        let (obj, other) = (texture(77), texture(5));
        let mut changed = Mat::default();
        core::add_weighted(&obj, 0.8, &other, 0.2, 0.0, &mut changed, -1).unwrap();
        (frame(&obj), frame(&changed))
    }

    /// One scale (no scale search and no flow: the drift guard alone decides).
    fn cfg(guard: Option<f64>) -> AdaptiveConfig {
        AdaptiveConfig {
            scale_step: 0.0,
            flow_max_step: 0.0,
            learn_min_stable: guard,
            ..AdaptiveConfig::default()
        }
    }

    /// Whether one update on the changed frame blended the tier-2 template.
    fn learns(guard: Option<f64>) -> bool {
        let (first, second) = frames();
        let mut s = State::init(&cfg(guard), &first, Rect::new(80, 60, 40, 40)).unwrap();
        let before = s.adaptive.image().try_clone().unwrap();
        let out = s.update(&second).unwrap();
        assert!(out.found, "{out:?}");
        core::norm2_def(&before, s.adaptive.image()).unwrap() > 0.0
    }

    #[test]
    fn the_drift_guard_blocks_learning_below_the_stable_score_and_allows_it_above() {
        // The stable template's I and P at the box the update will find.
        let (first, second) = frames();
        let mut s = State::init(&cfg(None), &first, Rect::new(80, 60, 40, 40)).unwrap();
        s.buf.sampler.new_frame();
        let margin = s.margin();
        let found = s
            .search(&second, s.centre, UNIT, margin, s.cfg.motion_penalty)
            .unwrap()
            .unwrap();
        let i = found.i_stable;
        assert!(
            found.peak.p >= s.cfg.update_min,
            "a confident match (P {:.3}): only the guard can refuse it",
            found.peak.p
        );
        assert!(
            (0.6..0.99).contains(&i),
            "the look changed somewhat: I₁ = {i:.3}"
        );
        assert!(
            learns(None),
            "without the guard a confident match is learned"
        );
        assert!(
            learns(Some(i - 0.02)),
            "I₁ {i:.3} above the threshold: learned"
        );
        assert!(
            !learns(Some(i + 0.02)),
            "I₁ {i:.3} below the threshold: not learned"
        );
    }

    /// Frame `k` of a small, soft-edged target as a drone sees a person: a 12×24 reddish
    /// texture on the grey ground, a tenth of another texture blended in each frame (the look
    /// changes a little, so no scale matches exactly), the frame blurred so that the target's
    /// rim fades into the ground.
    fn small_target(k: u64) -> Mat {
        let texture = |seed| crate::ttt::synthetic::texture(12, 24, seed, 3, 1.0).unwrap();
        let mut obj = Mat::default();
        core::add_weighted(&texture(77), 0.9, &texture(100 + k), 0.1, 0.0, &mut obj, -1).unwrap();
        let mut tinted = Mat::default();
        core::add(
            &obj,
            &Scalar::new(-40.0, -10.0, 70.0, 0.0),
            &mut tinted,
            &core::no_array(),
            -1,
        )
        .unwrap();
        let mut blurred = Mat::default();
        opencv::imgproc::gaussian_blur_def(&frame(&tinted), &mut blurred, Size::new(5, 5), 1.2)
            .unwrap();
        blurred
    }

    #[test]
    fn a_small_soft_edged_target_keeps_its_size_while_its_size_does_not_change() {
        let cfg = crate::ttt::variants::best();
        let mut s = State::init(&cfg, &small_target(0), Rect::new(80, 60, 12, 24)).unwrap();
        for k in 1..=40 {
            let out = s.update(&small_target(k)).unwrap();
            assert!(out.found, "frame {k}: {out:?}");
        }
        let side = (s.box_size.0 * s.box_size.1 / (12.0 * 24.0)).sqrt();
        // Without the template's veto the combined score moved it two steps (1.05²).
        assert!(
            (side - 1.0).abs() < cfg.scale_step / 2.0,
            "the box's side is {side:.3} of the target's"
        );
    }
}
