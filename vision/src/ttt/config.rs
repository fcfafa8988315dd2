//! Every TTT constant and rule of vision.md §3.4 (plus the search-region,
//! saliency-neighbourhood and minimum-size rules of §3.1–§3.2) in one typed
//! config, and the switches of the improved `ttt-...` variants.

use serde::{Deserialize, Serialize};

use super::adaptive::config::AdaptiveConfig;
use crate::tracker::TrackError;

/// TTT settings. [`TttConfig::faithful`] is the method exactly as specified
/// (capacities {1, 2, 3}); [`TttConfig::default`] is the best variant on `pursuit eval track`,
/// which the station uses.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct TttConfig {
    /// T₁, colour weight: γ = f̄ · T₁ (§3.1, §3.4: 0.25).
    pub colour_weight: f64,
    /// T₂, probability threshold for "found" and for similarity S (§3.4: 0.8).
    pub probability: f64,
    /// T₃, saliency threshold, also the colour-quality factor of the size re-adjustment (§3.4: 0.5).
    pub saliency: f64,
    /// T₄, overlap threshold of O_ij (§3.4: 0.25).
    pub overlap: f64,
    /// Bins per RGB channel of the joint colour histogram (§3.4: 16, so 16³ cells).
    pub rgb_bins: u32,
    /// Bins of the hue histogram used by the colour quality Q (§3.4: 12).
    pub hue_bins: u32,
    /// Relative size step of the tier-2 size re-adjustment (§3.2, §3.4: ±5 %).
    pub size_step: f64,
    /// Templates never shrink below min(this, their initial size) pixels a side (§3.2: 16).
    pub min_template: i32,
    /// Capacities of tiers 1, 2, 3 (§3: {1, 2, 3}; {1, 1, 1} is the fast setting).
    pub capacities: [usize; 3],
    /// Local search region side as a multiple of the template side (§3.1: at least 5).
    pub search_factor: f64,
    /// Side of the P₂ exclusion neighbourhood around P₁ in template sides (§3.1: 3×3 templates).
    pub neighbourhood: f64,
    /// Side of the region searched for the ±5 % sizes of p_m, in template
    /// sides around the found region (§3.2 leaves it open; 1.25 allows a shift of
    /// an eighth of the side).
    pub resize_region: f64,
    /// Search the whole frame when the local search fails (§3.1: yes).
    pub full_frame_fallback: bool,
    /// Improvement: run the method on a frame scaled so that the initial
    /// template's shorter side is about this many pixels (`None` = full
    /// resolution, as specified). Speeds every step up by the square of the factor.
    pub work_side: Option<u32>,
    /// Improvement: re-estimate the output box size every frame by matching the
    /// output template at ±`size_step` (the §3.2 p_m search applied to the output).
    pub scale_search: bool,
    /// Improvement: when the policy finds nothing, output the best local window
    /// if its P is at least this (following the target through appearance
    /// changes that break the saliency test) and skip the full-frame search
    /// for it; `None` = report "lost", as specified.
    pub coast: Option<f64>,
    /// Improvement: centre the local search on the position predicted by the
    /// last displacement instead of the last position.
    pub motion_prior: bool,
    /// Improvement: replace the tiered detection/update/tracking by the
    /// adaptive variant ([`super::adaptive`]) with these settings; `None` =
    /// the tiered method of §3.
    pub adaptive: Option<AdaptiveConfig>,
}

impl TttConfig {
    /// The method exactly as specified in vision.md §3 with capacities {1, 2, 3} (`ttt`).
    pub fn faithful() -> Self {
        Self {
            colour_weight: 0.25,
            probability: 0.8,
            saliency: 0.5,
            overlap: 0.25,
            rgb_bins: 16,
            hue_bins: 12,
            size_step: 0.05,
            min_template: 16,
            capacities: [1, 2, 3],
            search_factor: 5.0,
            neighbourhood: 3.0,
            resize_region: 1.25,
            full_frame_fallback: true,
            work_side: None,
            scale_search: false,
            coast: None,
            motion_prior: false,
            adaptive: None,
        }
    }

    /// The faithful method with the fast capacities {1, 1, 1} (`ttt111`).
    pub fn faithful_111() -> Self {
        Self {
            capacities: [1, 1, 1],
            ..Self::faithful()
        }
    }

    /// Check the invariants the algorithm relies on.
    pub fn validate(&self) -> Result<(), TrackError> {
        let bad = |what: &str| Err(TrackError::Config(what.to_string()));
        if !(1..=64).contains(&self.rgb_bins) || !(1..=360).contains(&self.hue_bins) {
            return bad("rgb_bins must be 1..=64 and hue_bins 1..=360");
        }
        if self.capacities.contains(&0) {
            return bad("every tier needs a capacity of at least 1");
        }
        if self.search_factor < 1.0 || self.resize_region < 1.0 || self.neighbourhood < 0.0 {
            return bad("search_factor must be >= 1 and neighbourhood >= 0");
        }
        if !(0.0..1.0).contains(&self.size_step) || self.min_template < 1 {
            return bad("size_step must be in [0, 1) and min_template >= 1");
        }
        if self.coast.is_some_and(|p| !(0.0..=1.0).contains(&p)) {
            return bad("coast must be a probability in [0, 1]");
        }
        if self.work_side == Some(0) {
            return bad("work_side must be positive");
        }
        self.adaptive
            .as_ref()
            .map_or(Ok(()), AdaptiveConfig::validate)
    }
}

impl Default for TttConfig {
    /// The best variant on `pursuit eval track` (see [`super::variants`]).
    fn default() -> Self {
        super::variants::best()
    }
}
