//! Development and validation splits of the evaluation data (`--split`): changes are chosen
//! on `dev` and only checked on `val`, so a gain that holds on `val` was not won by tuning on
//! it (evaluation.md: the same commands run again on data nobody tuned on). Each harness
//! says which of its items are validation items; this type only says which side is kept.

use serde::{Deserialize, Serialize};

/// A named subset of a harness's items.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Split {
    /// Every item except the validation ones: what changes are tuned on.
    Dev,
    /// The validation items: never tuned on, only checked.
    Val,
    /// Every item.
    All,
}

impl Split {
    /// Whether an item that is (or is not) a validation item belongs to this split.
    pub fn keeps(self, in_validation: bool) -> bool {
        match self {
            Self::Dev => !in_validation,
            Self::Val => in_validation,
            Self::All => true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dev_and_val_partition_and_all_keeps_everything() {
        for val in [false, true] {
            assert_ne!(Split::Dev.keeps(val), Split::Val.keeps(val));
            assert!(Split::All.keeps(val));
        }
        assert!(Split::Val.keeps(true) && Split::Dev.keeps(false));
    }
}
