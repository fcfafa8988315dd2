//! `pursuit bench pipeline --data SEQ_DIR [--width 640] [--frames N] [--json OUT]`
//! (evaluation.md): time the station's per-frame loop on a tracking sequence.

use std::path::PathBuf;

use pursuit_server::bench::pipeline::{self, PipelineConfig};
use pursuit_server::eval::report;

/// Arguments of `pursuit bench`.
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    what: What,
}

#[derive(clap::Subcommand)]
enum What {
    /// Encode a sequence to H.264 Baseline, then time decode, tracker update, control
    /// law, mapping step, annotation and JPEG encode per frame (p50/p95/p99 ms) and
    /// the whole loop's fps, OpenCV on one thread. Frames are scaled to --width and
    /// centred on the drone's 640x360 frame (cropped or padded black).
    Pipeline(PipelineArgs),
}

/// Arguments of `pursuit bench pipeline`.
#[derive(clap::Args)]
struct PipelineArgs {
    /// Sequence folder laid out like data/tracking/* (`img/` + `groundtruth_rect.txt`).
    #[arg(long)]
    data: PathBuf,
    /// Scale frames to this width before fitting them to 640x360.
    #[arg(long, default_value_t = 640)]
    width: i32,
    /// Time at most this many frames (from the first frame with a visible box).
    #[arg(long)]
    frames: Option<usize>,
    /// Also write the JSON here.
    #[arg(long)]
    json: Option<PathBuf>,
}

/// Run the chosen benchmark and print its JSON.
pub fn run(args: Args) -> anyhow::Result<()> {
    match args.what {
        What::Pipeline(a) => {
            anyhow::ensure!(a.frames != Some(0), "--frames must be at least 1");
            let cfg = PipelineConfig {
                width: a.width,
                max_frames: a.frames,
                ..PipelineConfig::default()
            };
            let out = pipeline::run(&a.data, &cfg)?;
            report::emit_json(&out, a.json.as_deref())
        }
    }
}
