//! `pursuit eval detect` (evaluation.md): GHD variants against OpenCV's HOG
//! people detector and Haar upper-body cascade on labelled photos.

use std::path::PathBuf;

use pursuit_lab::eval::split::Split;
use pursuit_lab::eval::{detect, frames, report::emit_json};

/// Arguments of `pursuit eval detect`.
#[derive(clap::Args)]
pub struct Args {
    /// Folder laid out like `persons/ccp` (photos/, labels/, labels.json, index.json).
    #[arg(long, required_unless_present = "print_config")]
    data: Option<PathBuf>,
    /// Score only the photos of this split: `val` = every third photo by number (never
    /// tuned on), `dev` = the others.
    #[arg(long, value_enum)]
    split: Option<Split>,
    /// Detectors to run, comma separated (default: all — ghd, ghd-..., hog, haar).
    /// `ghd-cut-cnn-frames`, the station's detector on live frames, runs only when named:
    /// with `--frames`, it times what the station's GHD thread does per frame.
    #[arg(long, value_delimiter = ',')]
    detectors: Vec<String>,
    /// Extra GHD variants to run, each a JSON `GhdConfig` file (missing fields take
    /// the defaults; the detector is named by its `name` field).
    #[arg(long = "ghd-config")]
    ghd_config: Vec<PathBuf>,
    /// Also time every detector on the images of this folder, each scaled and
    /// centre-cropped to the drone's 640×360 (e.g. `../shared/data/video/vtest_every10th`):
    /// the summary gains `frame_ms_median`, `frame_ms_p90` and `frame_stages_ms_median`.
    #[arg(long, value_name = "DIR")]
    frames: Option<PathBuf>,
    /// Time only every Nth image of `--frames` (in name order), e.g. 15 for one frame in
    /// half a second of a `pursuit sim --record DIR` recording (`--frames DIR/img`).
    #[arg(
        long,
        value_name = "N",
        default_value_t = 1,
        value_parser = clap::value_parser!(u32).range(1..)
    )]
    frame_step: u32,
    /// Also write the JSON report to this file.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Write a bar chart of the hit rates (SVG) to this file.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Print the JSON config of a named GHD variant and exit: a starting point
    /// for a `--ghd-config` file (rename it and change what you test).
    #[arg(long, value_name = "VARIANT")]
    print_config: Option<String>,
}

/// Run the evaluation, print the JSON and write the optional files.
pub fn run(args: Args) -> anyhow::Result<()> {
    if let Some(name) = &args.print_config {
        let cfg = crate::cmd::ghd_variant(name)?;
        println!("{}", serde_json::to_string_pretty(&cfg)?);
        return Ok(());
    }
    let Some(data) = &args.data else {
        anyhow::bail!("--data is required");
    };
    opencv::core::set_num_threads(1)?;
    let extra = args
        .ghd_config
        .iter()
        .map(|p| crate::cmd::ghd_config_file(p))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let frames = match &args.frames {
        Some(dir) => frames::load(dir, args.frame_step as usize)?,
        None => Vec::new(),
    };
    let report = detect::evaluate(data, &args.detectors, &extra, &frames, args.split)?;
    if let Some(plot) = &args.plot {
        detect::plot(&report, plot)?;
        eprintln!("wrote {}", plot.display());
    }
    emit_json(&report, args.json.as_deref())
}
