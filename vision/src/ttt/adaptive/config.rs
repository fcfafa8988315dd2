//! Tunables of the adaptive TTT variant ([`super::Adaptive`]). The faithful
//! method (vision.md §3) fixes none of these; each says why it has its value.

use serde::{Deserialize, Serialize};

use crate::tracker::TrackError;

/// Settings of the adaptive variant (the defaults are `ttt-adaptive-bgr`'s, the pursuit
/// loop's tracker): a resampled working window, NCC on the BGR channels, a stable
/// tier-1 template plus a blended tier-2 template, a foreground/background
/// colour model, a motion prior, the scale by median flow and a ±`scale_step` scale search.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct AdaptiveConfig {
    /// Geometric-mean side of the template in working pixels. Every frame is
    /// resampled so the target has this size: cost no longer depends on the
    /// target's size in the frame, and 32 px keeps enough detail for NCC.
    pub template_side: f64,
    /// Search margin on each side of the template, in template sides (the
    /// window is the template plus this margin all round). One side covers a
    /// person walking a body width per frame at 10 fps (UAV123 10 fps).
    pub search_margin: f64,
    /// Weight of the colour probability in P = I(1 − w) + wC (vision.md §3.1
    /// uses γ = f̄·T₁ with the object histogram; here C is the fg/bg likelihood
    /// mean, which is informative on its own, so a fixed weight). Why ½: a
    /// drone-view target is a few hundred pixels, and its template matches the
    /// texture next to it (a wakeboarder's spray, a road's markings) as well as
    /// itself, while the fg/bg likelihood, learned with that texture in the
    /// surround, scores it low (vision.md §3.5).
    pub colour_weight: f64,
    /// Bins per RGB channel of the fg/bg colour model (8³ cells: a 32 px
    /// template has ~1000 pixels, too few to fill 16³ cells).
    pub colour_bins: u32,
    /// Penalty on P per squared normalised distance from the predicted
    /// position (distance in units of the search margin): prefers the nearer
    /// of two similar windows, so distractors far away lose.
    pub motion_penalty: f64,
    /// Damping of the constant-velocity prediction (0 = search around the last
    /// position, 1 = full constant velocity).
    pub velocity_damping: f64,
    /// Relative scale step tried on each side of the current scale per frame
    /// (vision.md §3.2 uses ±5 % for the tier-2 size re-adjustment).
    pub scale_step: f64,
    /// P is multiplied by this for a changed scale: a scale change must win
    /// clearly (scale-consistency prior).
    pub scale_prior: f64,
    /// The scale measured by median flow each frame ([`super::flow`], vision.md §3.5) is
    /// clipped to 1 ± this before the ±`scale_step` search refines it; 0 turns the flow
    /// off. Why 0.1: a person's size changes by a few per cent a frame at most at 10 fps
    /// (a several-fold change over a sequence is ≈ 1 % a frame), so a larger step is a
    /// failed measurement, and one step can then cost at most a tenth of the box's side.
    /// It also sets the flow's failure check: no measurement when the points' median
    /// forward–backward error exceeds this many box sides ([`super::flow`]).
    pub flow_max_step: f64,
    /// Weight of the colour contrast (mean fg/bg likelihood inside the box
    /// minus around it) in the choice of scale: P's colour part C favours boxes
    /// that shrink onto the object's interior (vision.md §3.5), the contrast
    /// drops when the box leaves object pixels outside.
    pub scale_colour: f64,
    /// Learning rate of the blended tier-2 template and of the colour model
    /// (slower rates lag behind pose changes, faster ones drift onto the
    /// background).
    pub learning_rate: f64,
    /// Update the models only when P is at least this (a confident match:
    /// no drift from occluded or wrong windows).
    pub update_min: f64,
    /// Blend the tier-2 template and the colour model only when the stable template's I at
    /// the found box is at least this (the similarity check S₁₂ of vision.md §3.2, §3.5): a
    /// box that no longer resembles the first template — the tracker sliding onto
    /// background texture — is not learned, so tier 2 cannot follow it there. ½ is NCC ≥ 0
    /// with the first template: a box that does not correlate with it at all. `None`: no
    /// check.
    pub learn_min_stable: Option<f64>,
    /// Below this P the target is reported lost: the box stays, the models
    /// are frozen and the next search is widened.
    pub lost_below: f64,
    /// Widening of the search margin while lost.
    pub lost_widen: f64,
}

impl Default for AdaptiveConfig {
    fn default() -> Self {
        Self {
            template_side: 32.0,
            search_margin: 1.0,
            colour_weight: 0.5,
            colour_bins: 8,
            motion_penalty: 0.1,
            velocity_damping: 0.6,
            scale_step: 0.05,
            scale_prior: 0.98,
            flow_max_step: 0.1,
            scale_colour: 0.3,
            learning_rate: 0.1,
            update_min: 0.7,
            lost_below: 0.6,
            lost_widen: 2.0,
            learn_min_stable: Some(0.5),
        }
    }
}

impl AdaptiveConfig {
    /// Check the invariants the variant relies on.
    pub fn validate(&self) -> Result<(), TrackError> {
        let bad = |what: &str| Err(TrackError::Config(what.to_string()));
        if !(8.0..=256.0).contains(&self.template_side)
            || !(0.1..=8.0).contains(&self.search_margin)
        {
            return bad("template_side must be 8..=256 and search_margin 0.1..=8");
        }
        if !(1..=32).contains(&self.colour_bins) {
            return bad("colour_bins must be 1..=32");
        }
        let unit = [
            self.colour_weight,
            self.velocity_damping,
            self.learning_rate,
            self.update_min,
            self.lost_below,
            self.scale_prior,
        ];
        if unit.iter().any(|v| !(0.0..=1.0).contains(v)) {
            return bad("weights, damping, rates and probabilities must be in [0, 1]");
        }
        if !(0.0..0.5).contains(&self.scale_step)
            || !(0.0..0.5).contains(&self.flow_max_step)
            || self.motion_penalty < 0.0
            || self.scale_colour < 0.0
        {
            return bad(
                "scale_step and flow_max_step must be in [0, 0.5), motion_penalty and scale_colour >= 0",
            );
        }
        if self.lost_widen < 1.0 {
            return bad("lost_widen must be >= 1");
        }
        if self
            .learn_min_stable
            .is_some_and(|m| !(0.0..=1.0).contains(&m))
        {
            return bad("learn_min_stable must be in [0, 1]");
        }
        Ok(())
    }
}
