//! The named TTT variants of `pursuit eval track` (evaluation.md): the faithful
//! references `ttt` ({1, 2, 3}) and `ttt111` ({1, 1, 1}) and the improved `ttt-...`.

use super::config::TttConfig;

/// Every variant, by name, in report order.
pub fn all() -> Vec<(&'static str, TttConfig)> {
    let faithful = TttConfig::faithful();
    vec![
        ("ttt", faithful.clone()),
        ("ttt111", TttConfig::faithful_111()),
        ("ttt-fast", TttConfig { work_side: Some(24), ..faithful.clone() }),
        ("ttt-scale", TttConfig { scale_search: true, ..faithful.clone() }),
        ("ttt-fast-scale", TttConfig { work_side: Some(24), scale_search: true, ..faithful.clone() }),
        ("ttt-fast-scale-motion", TttConfig { work_side: Some(24), scale_search: true, motion_prior: true, ..faithful }),
    ]
}

/// The configuration of the variant called `name`.
pub fn by_name(name: &str) -> Option<TttConfig> {
    all().into_iter().find(|(n, _)| *n == name).map(|(_, c)| c)
}

/// The best measured variant (the station's default, [`TttConfig::default`]).
pub fn best() -> TttConfig {
    TttConfig { work_side: Some(24), ..TttConfig::faithful() }
}
