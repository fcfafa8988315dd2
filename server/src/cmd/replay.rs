//! `pursuit replay DIR [--json OUT] [--out annotated.mp4]` (gcs.md §4): re-runs the pursuit
//! loop offline from a recording's blackbox and reports how closely the replayed orders and
//! tracked boxes match the recorded ones (`pursuit_server::recorder::replay`).

use std::path::PathBuf;
use std::time::Instant;

use pursuit_drone::video::{EncoderConfig, H264Encoder, DISPLAY_HEIGHT, DISPLAY_WIDTH};
use pursuit_server::eval::report;
use pursuit_server::recorder::fmp4::{Fmp4Writer, TIMESCALE};
use pursuit_server::recorder::replay::{self, ReplayedFrame};
use serde::Serialize;

/// Arguments of `pursuit replay`.
#[derive(clap::Args)]
pub struct Args {
    /// A recording folder (with blackbox.bin), e.g. ~/.local/share/pursuit/recordings/ID.
    dir: PathBuf,
    /// Also write the JSON here.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Write the replayed annotated frames here (H.264 in fragmented MP4).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// The report plus the replay's own speed.
#[derive(Serialize)]
struct Output {
    #[serde(flatten)]
    report: replay::ReplayReport,
    /// Replayed frame ticks per wall second.
    frames_per_s: f64,
}

/// An annotated output video.
struct Out {
    mp4: Fmp4Writer,
    encoder: H264Encoder,
    error: Option<String>,
}

impl Out {
    fn add(&mut self, f: ReplayedFrame<'_>) {
        if self.error.is_some() {
            return;
        }
        let Some(m) = f.step.annotated.as_ref() else {
            return;
        };
        let pts = f.t_us * u64::from(TIMESCALE) / 1_000_000;
        let written = self
            .encoder
            .encode_bgr(m)
            .map_err(|e| e.to_string())
            .and_then(|e| {
                self.mp4
                    .write(&e.annexb, e.is_idr, pts)
                    .map_err(|e| e.to_string())
            });
        self.error = written.err();
    }
}

/// Replays and reports.
pub fn run(args: Args) -> anyhow::Result<()> {
    let mut out = match &args.out {
        Some(path) => Some(Out {
            mp4: Fmp4Writer::create(path, DISPLAY_WIDTH as u32, DISPLAY_HEIGHT as u32, 1000)?,
            encoder: H264Encoder::drone(&EncoderConfig {
                idr_interval: 30,
                ..EncoderConfig::default()
            })?,
            error: None,
        }),
        None => None,
    };
    let bar = report::progress(0, "replay");
    let started = Instant::now();
    let result = replay::replay(
        &args.dir,
        |f| {
            if let Some(o) = out.as_mut() {
                o.add(f);
            }
        },
        |done, total| {
            bar.set_length(total);
            bar.set_position(done);
        },
    )?;
    bar.finish_and_clear();
    if let Some(o) = out {
        if let Some(e) = o.error {
            anyhow::bail!("annotated output: {e}");
        }
        o.mp4.finish()?;
    }
    let secs = started.elapsed().as_secs_f64().max(1e-9);
    let output = Output {
        frames_per_s: result.frames as f64 / secs,
        report: result,
    };
    report::emit_json(&output, args.json.as_deref())
}
