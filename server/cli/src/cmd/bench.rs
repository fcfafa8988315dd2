//! `pursuit bench pipeline --data SEQ_DIR [--width 640] [--frames N] [--json OUT]`
//! (evaluation.md): time the station's per-frame loop on a tracking sequence;
//! `pursuit bench latency --scenario FILE`: frame-to-PCMD latency in the simulator.

use std::path::PathBuf;

use pursuit_lab::bench::pipeline::{self, PipelineConfig};
use pursuit_lab::eval::report;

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
    /// Frame-to-PCMD latency in the simulator: runs a mission and times each frame from its
    /// arrival at the link to the PCMD it caused arriving at the simulator (p50/p95/p99 ms).
    Latency(LatencyArgs),
}

/// Arguments of `pursuit bench latency`.
#[derive(clap::Args)]
struct LatencyArgs {
    /// Scenario file (TOML), e.g. drone/scenarios/standby.toml.
    #[arg(long)]
    scenario: PathBuf,
    /// Simulated seconds to fly.
    #[arg(long, default_value_t = 30.0)]
    duration: f64,
    /// Simulated seconds per wall second (default: the scenario's).
    #[arg(long)]
    time_scale: Option<f64>,
    /// Folder of people photos (default: $PURSUIT_SHARED/data/persons/ccp).
    #[arg(long)]
    persons_dir: Option<PathBuf>,
    /// Record video and blackbox into this folder while flying (the station's recorder), to
    /// compare the latency with a run without.
    #[arg(long, value_name = "DIR")]
    record: Option<PathBuf>,
    /// Also write the JSON here.
    #[arg(long)]
    json: Option<PathBuf>,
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
        What::Latency(a) => {
            // As in the station: one viewer on the video, so every frame is drawn and encoded.
            let opts = pursuit_lab::mission::MissionOptions {
                record: a.record,
                viewer: true,
                ..super::mission::options(a.scenario, Some(a.duration), a.time_scale, a.persons_dir)
            };
            let out = super::mission::run_mission(&opts)?;
            let latency = out
                .latency
                .ok_or_else(|| anyhow::anyhow!("the scenario ran no pursuit loop"))?;
            report::emit_json(&latency, a.json.as_deref())
        }
    }
}
