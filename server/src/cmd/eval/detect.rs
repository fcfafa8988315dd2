//! `pursuit eval detect` (evaluation.md): GHD variants against OpenCV's HOG
//! people detector and Haar upper-body cascade on labelled photos.

use std::path::PathBuf;

use pursuit_server::eval::{detect, report::emit_json};

/// Arguments of `pursuit eval detect`.
#[derive(clap::Args)]
pub struct Args {
    /// Folder laid out like `persons/ccp` (photos/, labels/, labels.json, index.json).
    #[arg(long)]
    data: PathBuf,
    /// Detectors to run, comma separated (default: all — ghd, ghd-..., hog, haar).
    #[arg(long, value_delimiter = ',')]
    detectors: Vec<String>,
    /// Also write the JSON report to this file.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Write a bar chart of the hit rates (SVG) to this file.
    #[arg(long)]
    plot: Option<PathBuf>,
}

/// Run the evaluation, print the JSON and write the optional files.
pub fn run(args: Args) -> anyhow::Result<()> {
    opencv::core::set_num_threads(1)?;
    let report = detect::evaluate(&args.data, &args.detectors)?;
    if let Some(plot) = &args.plot {
        detect::plot(&report, plot)?;
        eprintln!("wrote {}", plot.display());
    }
    emit_json(&report, args.json.as_deref())
}
