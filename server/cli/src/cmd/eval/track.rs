//! `pursuit eval track` (evaluation.md): one-pass evaluation of TTT and
//! OpenCV's trackers side by side; JSON to stdout (and `--json`), success plot.

use std::path::PathBuf;

use pursuit_lab::eval::{report, track};

/// Arguments of `pursuit eval track`.
#[derive(clap::Args)]
pub struct Args {
    /// Folder of sequences (each with `img/` and `groundtruth_rect.txt`).
    #[arg(long)]
    data: PathBuf,
    /// Evaluate only these sequence folders (repeatable; default: all).
    #[arg(long = "seq")]
    seqs: Vec<String>,
    /// Comma-separated trackers (default: every tracker: ttt variants, kcf, csrt, mil).
    #[arg(long, value_delimiter = ',')]
    trackers: Vec<String>,
    /// Scale frames (and boxes) down to this width when wider.
    #[arg(long, default_value_t = 640)]
    width: i32,
    /// Also write the JSON report here.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Write the success plot (SVG) here.
    #[arg(long)]
    plot: Option<PathBuf>,
}

/// Run the evaluation and print the report.
pub fn run(args: Args) -> anyhow::Result<()> {
    anyhow::ensure!(args.width > 0, "--width must be positive");
    let dirs = track::sequence_dirs(&args.data, &args.seqs)?;
    let trackers = if args.trackers.is_empty() {
        track::tracker_names()
    } else {
        args.trackers
    };
    let report = track::evaluate(&dirs, &trackers, Some(args.width))?;
    if let Some(plot) = &args.plot {
        track::plot_success(plot, &report.summary)?;
        eprintln!("wrote {}", plot.display());
    }
    report::emit_json(&report, args.json.as_deref())
}
