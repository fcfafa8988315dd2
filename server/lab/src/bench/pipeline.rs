//! `pursuit bench pipeline` (evaluation.md): encode a tracking sequence to H.264
//! Baseline as the drone would, then run the station's per-frame loop over it and
//! time each stage — decode, tracker update, control law, mapping step,
//! annotation, JPEG encode — plus the whole loop, OpenCV on one thread.
//!
//! The encode happens before timing starts (it is the drone's work, not the
//! station's). The tracker is the default TTT variant initialised on the first
//! visible ground-truth box (its `init` counts as frame 0's `track` time). The
//! control law and mapping get synthetic navdata (constant altitude, velocity
//! following the commanded surge) because a sequence has none.

use std::path::Path;
use std::time::Instant;

use opencv::core::Mat;
use pursuit_drone::control::{
    pursue, ControlConfig, FlightInputs, Motion, Pcmd, TargetObservation,
};
use pursuit_drone::mapping::{target_position, DeadReckoning, MapConfig, MapPoint};
use pursuit_drone::video::{EncodedFrame, EncoderConfig, H264Decoder, H264Encoder};
use pursuit_vision::tracker::{TrackOutput, Tracker};
use pursuit_vision::ttt::{variants, Adaptive, AdaptiveConfig};
use serde::{Deserialize, Serialize};

use super::annotate::{annotate, Overlay};
use super::frames::{self, BenchFrames};
use super::{PipelineReport, StageRow};
use crate::eval::report;
use crate::eval::track::Sequence;
use pursuit_server::hud;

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
    /// JPEG quality of the published frame (the MJPEG stream's; brief: 80).
    pub jpeg_quality: i32,
    /// The drone-side encoder.
    pub encoder: EncoderConfig,
    /// The tracker (default = the benchmark default, `ttt-adaptive-bgr`).
    pub ttt: AdaptiveConfig,
    /// The control law.
    pub control: ControlConfig,
    /// Dead reckoning and map.
    pub map: MapConfig,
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
            jpeg_quality: 80,
            encoder: EncoderConfig::default(),
            ttt: variants::best(),
            control: ControlConfig::default(),
            map: MapConfig::default(),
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
    let mut state = LoopState::new(cfg)?;
    let mut samples = vec![Vec::with_capacity(stream.len()); STAGES.len() + 1];
    let bar = report::progress(stream.len() as u64, "pipeline");
    let mut total_s = 0.0;
    for (i, unit) in stream.iter().enumerate() {
        let t0 = Instant::now();
        let times = state.step(i, unit, input.init, cfg)?;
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

/// What the loop carries from frame to frame.
struct LoopState {
    decoder: H264Decoder,
    tracker: Adaptive,
    started: bool,
    reckoning: DeadReckoning,
    inputs: FlightInputs,
}

impl LoopState {
    fn new(cfg: &PipelineConfig) -> anyhow::Result<Self> {
        Ok(Self {
            decoder: H264Decoder::new()?,
            tracker: Adaptive::new("ttt", cfg.ttt.clone())?,
            started: false,
            reckoning: DeadReckoning::new(),
            inputs: FlightInputs {
                alt_m: cfg.alt_m,
                battery_pct: 100,
                navdata_age_ms: Some(0),
                flying: true,
                ..FlightInputs::default()
            },
        })
    }

    /// One frame through the loop: per-stage ms in [`STAGES`] order, or `None` when
    /// the decoder had nothing to show for this access unit.
    fn step(
        &mut self,
        i: usize,
        unit: &EncodedFrame,
        init: opencv::core::Rect,
        cfg: &PipelineConfig,
    ) -> anyhow::Result<Option<[f64; 6]>> {
        let (decoded, t_decode) = timed(|| self.decoder.decode(&unit.annexb));
        let Some(mut frame) = decoded? else {
            return Ok(None);
        };
        let (track, t_track) = timed(|| self.track(&frame, init));
        let track = track?;
        let seen = frame_obs(&track);
        let ((motion, distance_m, pcmd), t_control) =
            timed(|| control(&cfg.control, cfg.alt_m, &seen));
        let (target, t_mapping) = timed(|| self.map_step(i, motion, distance_m, seen.cx, cfg));
        // The loop would send the PCMD and publish the map point; keep them alive.
        std::hint::black_box((pcmd, target));
        let overlay = Overlay {
            track,
            motion,
            alt_m: self.inputs.alt_m,
            psi_deg: self.inputs.psi_deg,
        };
        let (drawn, t_annotate) = timed(|| annotate(&mut frame, &overlay));
        drawn?;
        let (jpeg, t_jpeg) = timed(|| hud::encode_jpeg(&frame, cfg.jpeg_quality));
        std::hint::black_box(jpeg?);
        Ok(Some([
            t_decode, t_track, t_control, t_mapping, t_annotate, t_jpeg,
        ]))
    }

    /// `init` on the first decoded frame, `update` afterwards.
    fn track(&mut self, frame: &Mat, init: opencv::core::Rect) -> anyhow::Result<TrackOutput> {
        if self.started {
            return Ok(self.tracker.update(frame)?);
        }
        self.tracker.init(frame, init)?;
        self.started = true;
        Ok(TrackOutput {
            bbox: init,
            confidence: 1.0,
            tier: Some(1),
            found: true,
        })
    }

    /// Dead reckoning with navdata that follows the command (surge at the cap, yaw at
    /// the cap), then the target's map position (drone.md §4.3).
    fn map_step(
        &mut self,
        i: usize,
        motion: Motion,
        distance_m: f64,
        cx: f64,
        cfg: &PipelineConfig,
    ) -> MapPoint {
        let c = &cfg.control;
        let dt_s = cfg.frame_interval_ms as f64 / 1000.0;
        self.inputs.t_ms = i as u64 * cfg.frame_interval_ms;
        self.inputs.vx_mps = motion.u_x * c.surge_cap_mps;
        self.inputs.psi_deg = (self.inputs.psi_deg + motion.u_gamma * c.yaw_cap_dps * dt_s) % 360.0;
        let pose = self.reckoning.step(&cfg.map, &self.inputs);
        let frame_w = f64::from(pursuit_drone::video::DISPLAY_WIDTH);
        target_position(&pose, distance_m, cx, frame_w, c.focal_px)
    }
}

/// The tracked box as the control law's observation (h_T = the box height: the
/// bench has no GHD upper-body ratio k, so k = 1).
fn frame_obs(track: &TrackOutput) -> TargetObservation {
    let b = track.bbox;
    TargetObservation {
        cx: f64::from(b.x) + f64::from(b.width) / 2.0,
        cy: f64::from(b.y) + f64::from(b.height) / 2.0,
        h_px: f64::from(b.height),
        frame_w: f64::from(pursuit_drone::video::DISPLAY_WIDTH),
        frame_h: f64::from(pursuit_drone::video::DISPLAY_HEIGHT),
    }
}

/// The pursuit law (drone.md §4.1) and its PCMD.
fn control(cfg: &ControlConfig, alt_m: f64, seen: &TargetObservation) -> (Motion, f64, Pcmd) {
    let terms = pursue(cfg, seen, alt_m, cfg.target_height_m);
    (terms.motion, terms.distance_m, terms.motion.to_pcmd(cfg))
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
