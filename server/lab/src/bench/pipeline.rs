//! `pursuit bench pipeline` (docs/evaluation.md): encode a tracking sequence to H.264
//! Baseline as the drone would, then run the station's own per-frame loop code over it and
//! time each stage — decode, tracker update, control law, mapping step, annotation, JPEG
//! encode — plus the whole loop, OpenCV on one thread.
//!
//! The loop is the station's: every decoded frame goes through [`PursuitCore::on_frame`] (the
//! station's tracker, flight logic and configuration), then through the task's presentation
//! step ([`annotate::present`]: overlays and HUD strips) and [`encode::jpeg`]. `track`,
//! `mapping` and `control` are the core's own [`StepTimes`] of that call; `total` is the whole
//! frame, the status the loop publishes included.
//!
//! The encode happens before timing starts (it is the drone's work, not the station's). A
//! sequence has no person finder's answer and no navdata, so two things stand in:
//! - `FirstBox` for GHD: the photo is the first visible ground-truth box cut from the first
//!   frame, and the first acquisition finds that box (run on the loop thread, so the lock lands
//!   on frame 0 and the tracker's `init` counts as frame 0's `track` time); after it the
//!   stand-in sees nobody, so refreshes never re-seed and a lost track stays the tracker's own.
//!   GHD itself runs on its own thread in the station and is timed by `pursuit eval detect`.
//! - synthetic navdata: constant altitude, velocity and heading following the last command.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use opencv::core::{Mat, Rect};
use opencv::prelude::*;
use pursuit_drone::command::{AutopilotMode, Command};
use pursuit_drone::control::{FlightInputs, Motion};
use pursuit_drone::link::LinkHealth;
use pursuit_drone::video::{EncodedFrame, EncoderConfig, H264Decoder, H264Encoder};
use pursuit_server::encode;
use pursuit_server::pursuit::acquirer::whole_photo_target;
use pursuit_server::pursuit::annotate;
use pursuit_server::pursuit::status::{PursuitStatus, TickView};
use pursuit_server::pursuit::task::TaskConfig;
use pursuit_server::pursuit::{Acquirer, PursuitConfig, PursuitCore, StepTimes};
use pursuit_server::telemetry::Telemetry;
use pursuit_vision::acquire::{
    AcquireConfig, AcquireError, Acquisition, PhotoTarget, ScoredCandidate, SquareScore,
};
use serde::{Deserialize, Serialize};

use super::frames::{self, BenchFrames};
use super::{PipelineReport, StageRow};
use crate::eval::report;
use crate::eval::track::Sequence;

/// The timed stages in loop order, as named in the JSON (`total` is appended).
pub const STAGES: [&str; 6] = ["decode", "track", "control", "mapping", "annotate", "jpeg"];

/// Every tunable of the pipeline bench.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PipelineConfig {
    /// Width the frames are scaled to before they are fitted to 640×360 (`--width`).
    pub width: i32,
    /// At most this many frames, from the first visible box (`--frames`); all when `None`.
    pub max_frames: Option<usize>,
    /// The drone-side encoder.
    pub encoder: EncoderConfig,
    /// The pursuit core's settings (default: the station's).
    pub pursuit: PursuitConfig,
    /// The loop task's settings: JPEG quality, HUD strips (default: the station's).
    pub task: TaskConfig,
    /// Synthetic navdata altitude, m (the drone's usual pursuit altitude for a 1.75 m person).
    pub alt_m: f64,
    /// Synthetic navdata period, ms (one sample per video frame at 30 fps).
    pub frame_interval_ms: u64,
}

impl Default for PipelineConfig {
    fn default() -> Self {
        Self {
            width: 640,
            max_frames: None,
            encoder: EncoderConfig::default(),
            pursuit: PursuitConfig::default(),
            task: TaskConfig::default(),
            alt_m: 1.2,
            frame_interval_ms: 33,
        }
    }
}

/// Load the sequence in `dir`, encode it and time the loop (progress bars on stderr).
pub fn run(dir: &Path, cfg: &PipelineConfig) -> anyhow::Result<PipelineReport> {
    opencv::core::set_num_threads(1)?;
    let seq = Sequence::load(dir)?;
    let frames = frames::load(&seq, cfg.width, cfg.max_frames)?;
    run_frames(&frames, cfg)
}

/// Encode `input.frames` (640×360 BGR) and time the loop over them.
pub fn run_frames(input: &BenchFrames, cfg: &PipelineConfig) -> anyhow::Result<PipelineReport> {
    let stream = encode(&input.frames, &cfg.encoder)?;
    let first = input
        .frames
        .first()
        .ok_or_else(|| anyhow::anyhow!("no frames to time"))?;
    let mut state = LoopState::new(cfg, first, input.init)?;
    let mut samples = vec![Vec::with_capacity(stream.len()); STAGES.len() + 1];
    let bar = report::progress(stream.len() as u64, "pipeline");
    let mut total_s = 0.0;
    for (i, unit) in stream.iter().enumerate() {
        let t0 = Instant::now();
        let times = state.step(i, unit, cfg)?;
        let loop_s = t0.elapsed().as_secs_f64();
        bar.inc(1);
        let Some(times) = times else { continue };
        total_s += loop_s;
        for (k, t) in times.iter().enumerate() {
            samples[k].push(*t);
        }
        samples[STAGES.len()].push(loop_s * 1e3);
    }
    bar.finish_and_clear();
    let timed = samples[STAGES.len()].len();
    let names = STAGES.iter().copied().chain(["total"]);
    Ok(PipelineReport {
        width: cfg.width,
        frames: timed,
        stages: names
            .zip(&samples)
            .map(|(n, s)| StageRow::from_samples(n, s))
            .collect(),
        loop_fps: if total_s > 0.0 {
            timed as f64 / total_s
        } else {
            0.0
        },
    })
}

/// The sequence as the drone would stream it: H.264 Baseline access units, IDR first.
fn encode(frames: &[Mat], cfg: &EncoderConfig) -> anyhow::Result<Vec<EncodedFrame>> {
    let mut encoder = H264Encoder::drone(cfg)?;
    encoder.request_idr();
    let bar = report::progress(frames.len() as u64, "encode");
    let stream = frames
        .iter()
        .map(|f| {
            bar.inc(1);
            encoder.encode_bgr(f)
        })
        .collect::<Result<Vec<_>, _>>()?;
    bar.finish_and_clear();
    Ok(stream)
}

/// Time `f` in ms.
fn timed<T>(f: impl FnOnce() -> T) -> (T, f64) {
    let t0 = Instant::now();
    let out = f();
    (out, t0.elapsed().as_secs_f64() * 1e3)
}

fn ms(d: std::time::Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

/// GHD's stand-in: the photo is taken whole as the target, and the first acquisition finds
/// the person at `init` (k = 1: the tracked box is the body height the law sees). Every later
/// acquisition (a refresh, or a search after a loss) sees nobody.
struct FirstBox {
    init: Rect,
    found: AtomicBool,
}

impl Acquirer for FirstBox {
    fn photo_target(&self, photo: &Mat, _: &AcquireConfig) -> Result<PhotoTarget, AcquireError> {
        whole_photo_target(photo)
    }

    fn acquire(
        &self,
        _: &Mat,
        _: &PhotoTarget,
        _: &AcquireConfig,
    ) -> Result<Acquisition, AcquireError> {
        if self.found.swap(true, Ordering::Relaxed) {
            return Ok(Acquisition::default());
        }
        let score = SquareScore {
            square: self.init,
            matched: self.init,
            p: 1.0,
            passes: true,
            ..SquareScore::default()
        };
        Ok(Acquisition {
            candidates: vec![ScoredCandidate {
                id: 0,
                person: self.init,
                upper_body: self.init,
                probability: 1.0,
                score,
            }],
            target: Some(0),
        })
    }
}

/// What the loop carries from frame to frame.
struct LoopState {
    decoder: H264Decoder,
    core: PursuitCore<FirstBox>,
    inputs: FlightInputs,
    /// The last tick's motion: the synthetic navdata follows it.
    motion: Motion,
}

impl LoopState {
    /// The station's core with the target cut from `first` at `init`, armed in standby (it
    /// pursues as soon as it sees the target).
    fn new(cfg: &PipelineConfig, first: &Mat, init: Rect) -> anyhow::Result<Self> {
        let pursuit = PursuitConfig {
            // The stand-in answers at once: on the loop thread the lock lands on frame 0.
            acquire_async: false,
            ..cfg.pursuit.clone()
        };
        let finder = FirstBox {
            init,
            found: AtomicBool::new(false),
        };
        let mut core = PursuitCore::with_acquirer(pursuit, finder)?;
        let photo = Mat::roi(first, init)?.try_clone()?;
        core.set_target(&photo)?;
        let arm = Command::Autopilot {
            armed: true,
            mode: Some(AutopilotMode::Standby),
        };
        for r in core.on_commands(vec![arm], 0) {
            r?;
        }
        Ok(Self {
            decoder: H264Decoder::new()?,
            core,
            inputs: FlightInputs {
                alt_m: cfg.alt_m,
                battery_pct: 100,
                navdata_age_ms: Some(0),
                flying: true,
                ..FlightInputs::default()
            },
            motion: Motion::ZERO,
        })
    }

    /// One frame through the loop: per-stage ms in [`STAGES`] order, or `None` when
    /// the decoder had nothing to show for this access unit.
    fn step(
        &mut self,
        i: usize,
        unit: &EncodedFrame,
        cfg: &PipelineConfig,
    ) -> anyhow::Result<Option<[f64; 6]>> {
        let (decoded, t_decode) = timed(|| self.decoder.decode(&unit.annexb));
        let Some(frame) = decoded? else {
            return Ok(None);
        };
        self.navdata(i, cfg);
        let step = self.core.on_frame(&frame, &self.inputs);
        if let Some(e) = &step.vision_error {
            anyhow::bail!("frame {i}: {e}");
        }
        self.motion = step.tick.motion;
        // The loop sends the order and publishes the status every frame.
        std::hint::black_box(step.order);
        let view = TickView {
            tick: &step.tick,
            tracked: step.tracked,
            candidates: &step.candidates,
            vision_error: None,
        };
        let status = PursuitStatus::new(&self.core, 0, view);
        let (shown, t_annotate) = timed(|| {
            let strips = cfg.task.hud.then(|| self.hud_telemetry(i, cfg, &status));
            annotate::present(&frame, &step, strips.as_ref())
        });
        let shown = shown?;
        let (jpeg, t_jpeg) = timed(|| encode::jpeg(&shown, cfg.task.jpeg_quality));
        std::hint::black_box(jpeg?);
        let StepTimes {
            track,
            mapping,
            control,
        } = step.times;
        Ok(Some([
            t_decode,
            ms(track),
            ms(control),
            ms(mapping),
            t_annotate,
            t_jpeg,
        ]))
    }

    /// The navdata of frame `i`: surge and yaw rate at the last command's share of their caps.
    fn navdata(&mut self, i: usize, cfg: &PipelineConfig) {
        let c = &cfg.pursuit.flight.control;
        let dt_s = cfg.frame_interval_ms as f64 / 1000.0;
        self.inputs.t_ms = i as u64 * cfg.frame_interval_ms;
        self.inputs.vx_mps = self.motion.u_x * c.surge_cap_mps;
        self.inputs.psi_deg =
            (self.inputs.psi_deg + self.motion.u_gamma * c.yaw_cap_dps * dt_s) % 360.0;
    }

    /// What the HUD strips show, as the task builds it (no link: a sequence has none).
    fn hud_telemetry(&self, i: usize, cfg: &PipelineConfig, status: &PursuitStatus) -> Telemetry {
        let t = (i as u64 * cfg.frame_interval_ms) as f64 / 1000.0;
        let stale_ms = cfg.pursuit.flight.failsafe.navdata_stale_ms;
        Telemetry::from_link_and_loop(t, None, &LinkHealth::default(), status, stale_ms)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use opencv::core::Vector;
    use opencv::core::{Rect, Scalar, CV_8UC3};
    use opencv::{imgcodecs, imgproc};

    /// A grey 640x360 frame with a red block moving right by 4 px a frame.
    fn frame(i: i32) -> Mat {
        let mut m = Mat::new_rows_cols_with_default(360, 640, CV_8UC3, Scalar::all(90.0)).unwrap();
        let block = Rect::new(200 + 4 * i, 120, 60, 120);
        let red = Scalar::new(30.0, 30.0, 220.0, 0.0);
        imgproc::rectangle(&mut m, block, red, imgproc::FILLED, imgproc::LINE_8, 0).unwrap();
        m
    }

    fn names(report: &PipelineReport) -> Vec<&str> {
        report.stages.iter().map(|s| s.stage.as_str()).collect()
    }

    #[test]
    fn five_generated_frames_give_every_stage_in_order() {
        let input = BenchFrames {
            frames: (0..5).map(frame).collect(),
            init: Rect::new(200, 120, 60, 120),
        };
        let report = run_frames(&input, &PipelineConfig::default()).unwrap();
        assert_eq!(report.frames, 5);
        assert_eq!(report.width, 640);
        assert_eq!(
            names(&report),
            ["decode", "track", "control", "mapping", "annotate", "jpeg", "total"]
        );
        for s in &report.stages {
            assert!(s.p50_ms <= s.p95_ms && s.p95_ms <= s.p99_ms, "{s:?}");
        }
        assert!(report.loop_fps > 0.0);
    }

    #[test]
    fn the_station_core_locks_on_the_first_box_and_pursues_it() {
        let frames: Vec<Mat> = (0..8).map(frame).collect();
        let cfg = PipelineConfig::default();
        let stream = encode(&frames, &cfg.encoder).unwrap();
        let mut state = LoopState::new(&cfg, &frames[0], Rect::new(200, 120, 60, 120)).unwrap();
        for (i, unit) in stream.iter().enumerate() {
            state.step(i, unit, &cfg).unwrap();
        }
        assert!(state.core.locked(), "the tracker is seeded on the box");
        let phase = state.core.pilot().autopilot().phase;
        assert_eq!(phase, pursuit_drone::autopilot::Phase::Pursuing);
    }

    #[test]
    fn a_sequence_folder_is_loaded_limited_and_fitted() {
        let dir = std::env::temp_dir().join(format!("pursuit-bench-{}", std::process::id()));
        let img = dir.join("img");
        std::fs::create_dir_all(&img).unwrap();
        for i in 0..7 {
            let mut small = Mat::default();
            let size = opencv::core::Size::new(320, 180);
            imgproc::resize(&frame(i), &mut small, size, 0.0, 0.0, imgproc::INTER_AREA).unwrap();
            let path = img.join(format!("{:04}.jpg", i + 1));
            imgcodecs::imwrite(&path, &small, &Vector::new()).unwrap();
        }
        // First row invisible, tab and comma separators, CRLF, 1-based boxes.
        let gt =
            "NaN,NaN,NaN,NaN\r\n101\t61\t30\t60\r\n".to_string() + &"101,61,30,60\r\n".repeat(5);
        std::fs::write(dir.join("groundtruth_rect.txt"), gt).unwrap();
        let cfg = PipelineConfig {
            max_frames: Some(5),
            ..PipelineConfig::default()
        };
        let result = run(&dir, &cfg);
        std::fs::remove_dir_all(&dir).unwrap();
        let report = result.unwrap();
        assert_eq!(
            report.frames, 5,
            "starts at the first visible box, stops at --frames"
        );
        assert_eq!(report.stages.len(), STAGES.len() + 1);
    }

    #[test]
    fn a_missing_folder_is_an_error() {
        let err = run(
            Path::new("/nonexistent/pursuit-bench"),
            &PipelineConfig::default(),
        );
        assert!(err.is_err());
    }
}
