//! The catalogue of named TTT trackers of `pursuit eval track` (evaluation.md): the
//! thesis references `ttt` ({1, 2, 3}) and `ttt111` ({1, 1, 1}), both [`Tiered`], and
//! the improved `ttt-adaptive-bgr` ([`Adaptive`], the best variant and the pursuit loop's
//! tracker).
//!
//! Why only these: the other combinations tried on the tiered method (a working scale,
//! coasting on failed windows, a ±5 % output scale search, a motion prior) stayed far
//! below the adaptive tracker in AUC at lower fps, and are not the thesis reference
//! (docs/results.md), so they were removed rather than kept as options. So was the
//! adaptive tracker on grey NCC (`ttt-adaptive`, with colour weight 0.35 and no drift
//! guard): faster (≈ 1770 against ≈ 1270 fps), but behind on both splits (val AUC 0.250 ±
//! 0.005 against 0.459 ± 0.040, dev 0.568 ± 0.003 against 0.582 ± 0.018, in the last
//! recording that had both, before the scale by median flow; vision.md §3.5).
//! Against KCF's fps on val the colour variant was a tie before the median flow; with the
//! flow's two Lucas–Kanade passes it runs slower than KCF there (docs/results.md,
//! `track-val`).

use super::adaptive::config::AdaptiveConfig;
use super::adaptive::Adaptive;
use super::config::TttConfig;
use super::tiered::Tiered;
use crate::tracker::{TrackError, Tracker};

/// A named tracker's algorithm and settings.
#[derive(Debug, Clone, PartialEq)]
pub enum Variant {
    /// The tiered tracker of vision.md §3.
    Tiered(TttConfig),
    /// The adaptive tracker ([`super::adaptive`]).
    Adaptive(AdaptiveConfig),
}

impl Variant {
    /// A fresh tracker of this variant called `name`.
    pub fn build(&self, name: &str) -> Result<Box<dyn Tracker>, TrackError> {
        Ok(match self {
            Self::Tiered(cfg) => Box::new(Tiered::new(name, cfg.clone())?),
            Self::Adaptive(cfg) => Box::new(Adaptive::new(name, cfg.clone())?),
        })
    }

    /// Check the variant's settings.
    pub fn validate(&self) -> Result<(), TrackError> {
        match self {
            Self::Tiered(cfg) => cfg.validate(),
            Self::Adaptive(cfg) => cfg.validate(),
        }
    }
}

/// The best variant on `pursuit eval track`, `ttt-adaptive-bgr` (vision.md §3.5): the
/// defaults of [`AdaptiveConfig`], which say why each has its value.
pub fn best() -> AdaptiveConfig {
    AdaptiveConfig::default()
}

/// The pursuit loop's tracker: the best variant ([`best`]).
pub fn closed_loop() -> AdaptiveConfig {
    best()
}

/// Every variant, by name, in report order.
pub fn all() -> Vec<(&'static str, Variant)> {
    vec![
        ("ttt", Variant::Tiered(TttConfig::faithful())),
        ("ttt111", Variant::Tiered(TttConfig::faithful_111())),
        ("ttt-adaptive-bgr", Variant::Adaptive(best())),
    ]
}

/// The variant called `name`.
pub fn by_name(name: &str) -> Option<Variant> {
    all().into_iter().find(|(n, _)| *n == name).map(|(_, v)| v)
}

/// A fresh tracker of the variant called `name`; `None` when no variant has that name.
pub fn tracker(name: &str) -> Option<Result<Box<dyn Tracker>, TrackError>> {
    by_name(name).map(|v| v.build(name))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faithful_references_are_the_spec_constants() {
        let Some(Variant::Tiered(t)) = by_name("ttt") else {
            panic!("ttt is the tiered tracker");
        };
        assert_eq!(
            (t.colour_weight, t.probability, t.saliency, t.overlap),
            (0.25, 0.8, 0.5, 0.25)
        );
        assert_eq!(
            (t.rgb_bins, t.hue_bins, t.size_step, t.min_template),
            (16, 12, 0.05, 16)
        );
        assert_eq!(t.capacities, [1, 2, 3]);
        let Some(Variant::Tiered(fast)) = by_name("ttt111") else {
            panic!("ttt111 is the tiered tracker");
        };
        assert_eq!(fast.capacities, [1, 1, 1]);
    }

    #[test]
    fn every_variant_is_valid_named_uniquely_and_builds_under_its_name() {
        let all = all();
        for (name, v) in &all {
            v.validate().unwrap();
            assert_eq!(all.iter().filter(|(n, _)| n == name).count(), 1, "{name}");
            assert_eq!(tracker(name).unwrap().unwrap().name(), *name);
        }
        assert!(tracker("ttt-nope").is_none());
        assert!(
            all.iter()
                .any(|(_, v)| *v == Variant::Adaptive(closed_loop())),
            "the loop's tracker is a listed variant"
        );
    }
}
