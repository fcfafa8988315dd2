//! `pursuit eval track` (evaluation.md): one-pass evaluation of TTT and
//! OpenCV's trackers side by side; JSON to stdout (and `--json`), success plot.

use std::path::PathBuf;

use pursuit_lab::eval::split::Split;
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
    /// Keep only the sequences of this split: `val` = the validation sequences that are
    /// never tuned on (`eval::track::VALIDATION`), `dev` = all others.
    #[arg(long, value_enum)]
    split: Option<Split>,
    /// Add the per-attribute breakdown (small, fast, scale, occlusion; from the ground
    /// truth) to the JSON and the plot.
    #[arg(long)]
    attributes: bool,
    /// Runs per tracker and sequence: 1 = from the ground truth's first box; up to 9 adds
    /// copies of that box shifted by a twentieth of its side in the eight compass directions
    /// (evaluation.md §2.1). The summary then gives the mean AUC over the starts and
    /// `auc_spread`, the standard deviation over starts: how far one run's AUC may land from
    /// another's.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u8).range(1..=9))]
    starts: u8,
    /// Comma-separated trackers (default: every tracker: ttt variants, kcf, csrt, mil).
    #[arg(long, value_delimiter = ',')]
    trackers: Vec<String>,
    /// Scale frames (and boxes) down to this width when wider.
    #[arg(long, default_value_t = 640)]
    width: i32,
    /// Shrink or grow the scene about the frame's centre over each sequence, to ZOOM times
    /// its size at the start (0.1 to 10), so every target's size changes that much on real
    /// footage: 0.33 ends with each target a third of its side (a drone pulling away); 3
    /// starts at a third and ends at full size (closing in). Frames are never enlarged; the
    /// border is filled with the frame's mean colour.
    #[arg(long)]
    zoom: Option<f64>,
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
    let mut dirs = track::sequence_dirs(&args.data, &args.seqs)?;
    if let Some(split) = args.split {
        dirs.retain(|d| {
            d.file_name()
                .is_some_and(|n| split.keeps(track::in_validation(&n.to_string_lossy())))
        });
        anyhow::ensure!(
            !dirs.is_empty(),
            "no sequence of split {split:?} under {}",
            args.data.display()
        );
    }
    let trackers = if args.trackers.is_empty() {
        track::tracker_names()
    } else {
        args.trackers
    };
    let opts = track::EvalOptions {
        width: Some(args.width),
        split: args.split,
        attributes: args.attributes,
        starts: usize::from(args.starts),
        zoom: args.zoom,
    };
    let report = track::evaluate(&dirs, &trackers, opts)?;
    if let Some(plot) = &args.plot {
        track::plot_success(plot, &report)?;
        eprintln!("wrote {}", plot.display());
    }
    report::emit_json(&report, args.json.as_deref())
}
