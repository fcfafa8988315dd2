//! One module per `pursuit` subcommand: argument parsing and output only.

use pursuit_vision::ghd::GhdConfig;

pub mod bench;
pub mod colour;
pub mod decode;
pub mod detect;
pub mod eval;
pub mod mission;
pub mod serve;
pub mod sim;
pub mod track;

/// The GHD variant called `name`, or an error that lists the known ones.
pub fn ghd_variant(name: &str) -> anyhow::Result<GhdConfig> {
    GhdConfig::by_name(name).ok_or_else(|| {
        let known: Vec<String> = GhdConfig::variants().into_iter().map(|v| v.name).collect();
        anyhow::anyhow!("unknown GHD variant {name:?}; known: {}", known.join(","))
    })
}
