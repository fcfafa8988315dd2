//! One module per `pursuit` subcommand: argument parsing and output only.

use pursuit_vision::ghd::GhdConfig;

pub mod bench;
pub mod colour;
pub mod config;
pub mod decode;
pub mod detect;
pub mod eval;
pub mod mission;
pub mod replay;
pub mod serve;
pub mod sim;
pub mod track;

/// The GHD variant called `name`, or an error that lists the known ones.
pub fn ghd_variant(name: &str) -> anyhow::Result<GhdConfig> {
    GhdConfig::by_name(name).ok_or_else(|| {
        let known: Vec<String> = GhdConfig::named().into_iter().map(|v| v.name).collect();
        anyhow::anyhow!("unknown GHD variant {name:?}; known: {}", known.join(","))
    })
}

/// A GHD config from a JSON file (missing fields take the defaults;
/// `pursuit eval detect --print-config VARIANT` prints a complete one).
pub fn ghd_config_file(path: &std::path::Path) -> anyhow::Result<GhdConfig> {
    use anyhow::Context;
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("{} is not a GHD config", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_printed_variant_config_loads_back_unchanged_and_bad_files_are_named() {
        let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
        let pure = ghd_variant("ghd-cut-skin-pure").unwrap_or_else(|e| panic!("{e}"));
        let path = dir.path().join("pure.json");
        let text = serde_json::to_string_pretty(&pure).unwrap_or_else(|e| panic!("{e}"));
        std::fs::write(&path, text).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(ghd_config_file(&path).ok(), Some(pure));
        let bad = dir.path().join("bad.json");
        std::fs::write(&bad, "{\"cut\": 3}").unwrap_or_else(|e| panic!("{e}"));
        let err = format!(
            "{:#}",
            ghd_config_file(&bad)
                .err()
                .unwrap_or_else(|| panic!("loaded"))
        );
        assert!(err.contains("bad.json is not a GHD config"), "{err}");
        let missing = format!(
            "{:#}",
            ghd_config_file(&dir.path().join("none.json"))
                .err()
                .unwrap_or_else(|| panic!("loaded"))
        );
        assert!(missing.contains("cannot read"), "{missing}");
        assert!(ghd_variant("ghd-nope").is_err());
    }
}
