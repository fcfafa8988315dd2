//! `pursuit eval colour|detect|track` (evaluation.md) and `pursuit eval acquire`.

pub mod acquire;
pub mod colour;
pub mod detect;
pub mod track;

use clap::Subcommand;

/// Arguments of `pursuit eval`.
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    what: What,
}

#[derive(Subcommand)]
enum What {
    /// The station's acquisition of each photo's person, placed into a simulated world
    /// and seen from the distances where a pursuit acquires (no closed loop).
    Acquire(acquire::Args),
    /// Colour identification F1 of every colour method on photos with red garments.
    Colour(colour::Args),
    /// Person and upper-body detection of GHD against OpenCV baselines on labelled photos.
    Detect(detect::Args),
    /// One-pass tracking evaluation (success/precision curves, AUC, fps).
    Track(track::Args),
}

/// Run the chosen evaluation.
pub fn run(args: Args) -> anyhow::Result<()> {
    match args.what {
        What::Acquire(a) => acquire::run(a),
        What::Colour(a) => colour::run(a),
        What::Detect(a) => detect::run(a),
        What::Track(a) => track::run(a),
    }
}
