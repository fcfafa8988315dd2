//! Every constant and rule of the tiered tracker, vision.md §3.4 (plus the search-region,
//! saliency-neighbourhood and minimum-size rules of §3.1–§3.2), in one typed config. The
//! adaptive tracker has its own ([`super::adaptive::config::AdaptiveConfig`]).

use serde::{Deserialize, Serialize};

use crate::tracker::TrackError;

/// Tiered-tracker settings. [`TttConfig::faithful`] (also the default) is the method
/// exactly as specified, capacities {1, 2, 3}; the acquisition test (vision.md §4) uses
/// the same constants.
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
        check_rgb_bins(self.rgb_bins)?;
        if !(1..=360).contains(&self.hue_bins) {
            return bad("hue_bins must be 1..=360");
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
        Ok(())
    }
}

impl Default for TttConfig {
    /// The method as specified ([`TttConfig::faithful`]).
    fn default() -> Self {
        Self::faithful()
    }
}

/// Bins per channel of a joint RGB histogram must be 1..=40: none gives no cells, and a joint
/// bin is a u16 index (template.rs `rgb_bin`), where 40³ = 64 000 cells fit and 41³ do not.
pub(crate) fn check_rgb_bins(bins: u32) -> Result<(), TrackError> {
    if (1..=40).contains(&bins) {
        Ok(())
    } else {
        Err(TrackError::Config(format!(
            "rgb_bins must be 1..=40, got {bins}"
        )))
    }
}
