//! The named TTT variants of `pursuit eval track` (evaluation.md): the faithful
//! references `ttt` ({1, 2, 3}) and `ttt111` ({1, 1, 1}) and the improved
//! `ttt-...`, each the faithful method plus the improvements its name lists:
//! `fast` (work on a frame scaled so the template's short side is 24 px),
//! `coast` (follow the best local window with P ≥ 0.6 when the policy finds
//! nothing), `scale` (±5 % scale search of the output) and `motion` (search
//! centred on the predicted position); `adaptive` replaces the tier policy
//! by the adaptive tracker of [`super::adaptive`] (`-bgr`: NCC on colour).

use super::adaptive::config::AdaptiveConfig;
use super::config::TttConfig;

/// Short side of the template at the working scale of `fast` variants.
const FAST_SIDE: u32 = 24;
/// Minimum P of a coasted window in `coast` variants (between I = 0.5, no
/// correlation, and T₂ = 0.8).
const COAST_P: f64 = 0.6;

/// The faithful method plus the improvements named by `parts` (`fast`, `coast`, `scale`, `motion`).
fn with(parts: &[&str]) -> TttConfig {
    let has = |p: &str| parts.contains(&p);
    TttConfig {
        work_side: has("fast").then_some(FAST_SIDE),
        coast: has("coast").then_some(COAST_P),
        scale_search: has("scale"),
        motion_prior: has("motion"),
        ..TttConfig::faithful()
    }
}

/// The adaptive variant (see [`super::adaptive`]), NCC on colour with `bgr`.
fn adaptive(bgr: bool) -> TttConfig {
    adaptive_with(AdaptiveConfig {
        colour_ncc: bgr,
        ..AdaptiveConfig::default()
    })
}

fn adaptive_with(a: AdaptiveConfig) -> TttConfig {
    TttConfig {
        adaptive: Some(a),
        ..TttConfig::faithful()
    }
}

/// The pursuit loop's tracker, `ttt-adaptive-bgr-stable`: the best benchmark variant with
/// its scale chosen by the stable template ([`AdaptiveConfig::scale_by_stable`]), because
/// in closed loop the person's size drifts slowly with the distance.
pub fn closed_loop() -> TttConfig {
    adaptive_with(AdaptiveConfig {
        colour_ncc: true,
        scale_by_stable: true,
        ..AdaptiveConfig::default()
    })
}

/// Every variant, by name, in report order.
pub fn all() -> Vec<(&'static str, TttConfig)> {
    vec![
        ("ttt", TttConfig::faithful()),
        ("ttt111", TttConfig::faithful_111()),
        ("ttt-fast", with(&["fast"])),
        ("ttt-coast", with(&["coast"])),
        ("ttt-fast-coast", with(&["fast", "coast"])),
        ("ttt-fast-coast-scale", with(&["fast", "coast", "scale"])),
        (
            "ttt-fast-coast-scale-motion",
            with(&["fast", "coast", "scale", "motion"]),
        ),
        ("ttt-adaptive", adaptive(false)),
        ("ttt-adaptive-bgr", adaptive(true)),
        ("ttt-adaptive-bgr-stable", closed_loop()),
    ]
}

/// The configuration of the variant called `name`.
pub fn by_name(name: &str) -> Option<TttConfig> {
    all().into_iter().find(|(n, _)| *n == name).map(|(_, c)| c)
}

/// The best variant on `pursuit eval track` (the benchmark default, [`TttConfig::default`]).
pub fn best() -> TttConfig {
    adaptive(true)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faithful_references_are_the_spec_constants() {
        let t = by_name("ttt").unwrap();
        assert_eq!(
            (t.colour_weight, t.probability, t.saliency, t.overlap),
            (0.25, 0.8, 0.5, 0.25)
        );
        assert_eq!(
            (t.rgb_bins, t.hue_bins, t.size_step, t.min_template),
            (16, 12, 0.05, 16)
        );
        assert_eq!(t.capacities, [1, 2, 3]);
        assert_eq!(by_name("ttt111").unwrap().capacities, [1, 1, 1]);
        assert!(t.work_side.is_none() && t.coast.is_none() && !t.scale_search && !t.motion_prior);
        assert!(t.adaptive.is_none());
    }

    #[test]
    fn every_variant_is_valid_and_named_uniquely() {
        let all = all();
        for (name, cfg) in &all {
            cfg.validate().unwrap();
            assert_eq!(all.iter().filter(|(n, _)| n == name).count(), 1, "{name}");
        }
        assert!(
            all.iter().any(|(_, c)| *c == TttConfig::default()),
            "the default is a listed variant"
        );
    }
}
