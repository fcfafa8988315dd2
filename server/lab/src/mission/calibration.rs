//! The calibration mission (drone.md §4.2, issue 9 "calibration recovers f within 2 %"):
//! the scripted flight of the scenario's `[calibration.flight]` — the camera held on the
//! template's axis at exactly `start_m + i·step_m` — seen through the drone's video path
//! (the simulator's renderer, then H.264 Baseline encode and the link's decoder, as the
//! stream does), measured with `vision::depth` and turned into f.
//!
//! The simulator scripts the steps exactly (drone.md §4.2: "the simulator scripts exact
//! steps"): the steps are rendered at their poses rather than flown, because a flown drone
//! drifts and the procedure needs the ΔD the user enters to be true.
//!
//! Hover jitter: a hovering drone never holds a pixel-exact pose, and a sample taken at one
//! exact pose carries the pixel phase of the square's edges (the renderer does not
//! anti-alias the decal, so √area is quantised by up to a pixel — 5 % at 1.5 m, which the
//! 50 mm steps' size differences of 1–2 px turn into a 20 % error in f). Each step is
//! therefore measured over a grid of small sideways and vertical offsets of the camera
//! (`jitter_mm`, ΔD unchanged), which dithers the edge phase out, as a user's hovering does. The recovered f is
//! compared with the scenario camera's focal length (560 px by default, drone.md §3), and
//! every step's depth D = f H / h with the true distance.

use opencv::core::Mat;
use opencv::prelude::*;
use pursuit_drone::sim::world::scenario::CalibrationSpec;
use pursuit_drone::sim::world::{CameraPose, Scenario, World, WorldError};
use pursuit_drone::video::{EncoderConfig, H264Decoder, H264Encoder, VideoError};
use pursuit_vision::colour::ColourConfig;
use pursuit_vision::depth::{self, CalibrationSample, DepthConfig, DepthError};
use serde::{Deserialize, Serialize};

/// Frame period of the stream, s (drone.md §1.3: ~30 fps).
const FRAME_S: f64 = 1.0 / 30.0;

/// Settings of the calibration mission.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct CalibrationConfig {
    /// The jitter grid is this many offsets per axis (frames per step = its square; their
    /// sizes are averaged).
    pub jitter_grid: u32,
    /// Total span of the sideways and vertical hover jitter, mm (1.8 mm ≈ 1 px at 1 m).
    pub jitter_mm: f64,
    /// Pass the frames through H.264 encode + decode like the drone's stream (`false`: the
    /// rendered pixels).
    pub through_codec: bool,
    /// The simulator's encoder settings.
    pub video: EncoderConfig,
    /// Template measurement and f recovery (drone.md §4.2).
    pub depth: DepthConfig,
    /// Colour method settings for the AMT masks.
    pub colour: ColourConfig,
}

impl Default for CalibrationConfig {
    fn default() -> Self {
        Self {
            jitter_grid: 4,
            jitter_mm: 4.0,
            through_codec: false,
            video: EncoderConfig::default(),
            depth: DepthConfig::default(),
            colour: ColourConfig::default(),
        }
    }
}

/// Why the calibration mission failed.
#[derive(Debug, thiserror::Error)]
pub enum CalibrationError {
    /// The scenario has no `[calibration]` template.
    #[error("the scenario has no [calibration] template")]
    NoTemplate,
    /// The world could not be built or rendered.
    #[error(transparent)]
    World(#[from] WorldError),
    /// The codec failed.
    #[error(transparent)]
    Video(#[from] VideoError),
    /// Depth maths failed (e.g. no step changed the size).
    #[error(transparent)]
    Depth(#[from] DepthError),
    /// A step yielded no measurable frame.
    #[error("step {0}: the template was not measured in any frame")]
    Unmeasured(u32),
}

/// One step of the flight.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CalibrationStep {
    /// True camera–template distance, m.
    pub distance_m: f64,
    /// Mean red-square side over the step's measured frames, px.
    pub size_px: f64,
    /// Frames measured (the others failed the template test, e.g. not parallel).
    pub frames: u32,
    /// D = f H / h with the recovered f, m.
    pub depth_m: f64,
    /// |D − true| / true, %.
    pub depth_error_pct: f64,
}

/// The calibration fields of the mission JSON.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CalibrationReport {
    /// Recovered focal length f, px.
    pub focal_px: f64,
    /// The simulator camera's focal length, px.
    pub true_focal_px: f64,
    /// |f − true| / true, %.
    pub focal_error_pct: f64,
    /// Mean depth error over the steps, %.
    pub depth_error_mean_pct: f64,
    /// Largest depth error over the steps, %.
    pub depth_error_max_pct: f64,
    /// Every step.
    pub steps: Vec<CalibrationStep>,
}

/// Renders, measures and calibrates; `progress` is called after each step.
pub fn run(
    scenario: &Scenario,
    persons_dir: Option<&std::path::Path>,
    cfg: &CalibrationConfig,
    mut progress: impl FnMut(u32),
) -> Result<CalibrationReport, CalibrationError> {
    let spec = scenario
        .calibration
        .as_ref()
        .ok_or(CalibrationError::NoTemplate)?;
    let mut world = World::new(scenario, persons_dir)?;
    let mut stream = Stream::new(cfg)?;
    let flight = spec.flight;
    let mut measured = Vec::with_capacity(flight.steps as usize + 1);
    for i in 0..=flight.steps {
        let (size_px, frames) = measure_step(&mut world, &mut stream, spec, i, cfg)?;
        measured.push((flight.distance(i), size_px, frames));
        progress(i + 1);
    }
    let samples: Vec<CalibrationSample> = measured
        .iter()
        .map(|&(_, size_px, _)| CalibrationSample {
            size_px,
            moved_mm: flight.step_m * 1000.0,
        })
        .collect();
    let focal_px = depth::recover_focal_length(&samples, &cfg.depth)?;
    let steps = measured
        .iter()
        .map(|&(distance_m, size_px, frames)| {
            let depth_m = depth::depth_mm(focal_px, size_px, &cfg.depth)? / 1000.0;
            Ok(CalibrationStep {
                distance_m,
                size_px,
                frames,
                depth_m,
                depth_error_pct: 100.0 * (depth_m - distance_m).abs() / distance_m,
            })
        })
        .collect::<Result<Vec<_>, DepthError>>()?;
    let errors: Vec<f64> = steps.iter().map(|s| s.depth_error_pct).collect();
    let true_focal_px = scenario.camera.focal_px;
    Ok(CalibrationReport {
        focal_px,
        true_focal_px,
        focal_error_pct: 100.0 * (focal_px - true_focal_px).abs() / true_focal_px,
        depth_error_mean_pct: errors.iter().sum::<f64>() / errors.len().max(1) as f64,
        depth_error_max_pct: errors.iter().copied().fold(0.0, f64::max),
        steps,
    })
}

/// Step `i`: consecutive frames from the start of its hold; (mean size, frames measured).
fn measure_step(
    world: &mut World,
    stream: &mut Stream,
    spec: &CalibrationSpec,
    i: u32,
    cfg: &CalibrationConfig,
) -> Result<(f64, u32), CalibrationError> {
    let flight = spec.flight;
    let centre = spec.pose_at_distance(flight.distance(i));
    let t0 = f64::from(i) * (flight.hold_s + flight.move_s);
    let mut rendered = Mat::default();
    let mut sizes = Vec::new();
    let n = cfg.jitter_grid.max(1);
    for k in 0..n * n {
        let t = t0 + f64::from(k) * FRAME_S;
        let pose = jittered(&centre, (k % n, k / n), n, cfg.jitter_mm);
        world.render_front(t, &pose, &mut rendered)?;
        let Some(frame) = stream.pass(&rendered)? else {
            continue;
        };
        match depth::detect_template(&frame, &cfg.depth, &cfg.colour) {
            Ok(sample) => sizes.push(sample.red.side_px),
            Err(e) => tracing::debug!("calibration step {i} frame {k}: {e}"),
        }
    }
    if sizes.is_empty() {
        return Err(CalibrationError::Unmeasured(i));
    }
    let n = sizes.len();
    Ok((sizes.iter().sum::<f64>() / n as f64, n as u32))
}

/// The camera moved sideways and up by grid cell `(a, b)` of an `n`×`n` grid spanning
/// `span_mm` (centred on the exact pose; the distance to the template is unchanged).
fn jittered(centre: &CameraPose, (a, b): (u32, u32), n: u32, span_mm: f64) -> CameraPose {
    let offset = |i: u32| {
        if n < 2 {
            0.0
        } else {
            span_mm / 1000.0 * (f64::from(i) / f64::from(n - 1) - 0.5)
        }
    };
    let (s, c) = centre.yaw_deg.to_radians().sin_cos();
    let right = offset(a);
    CameraPose {
        x: centre.x - s * right,
        y: centre.y + c * right,
        z: centre.z + offset(b),
        ..*centre
    }
}

/// The drone's video path: encoder and the link's decoder, or nothing.
struct Stream {
    codec: Option<(H264Encoder, H264Decoder)>,
}

impl Stream {
    fn new(cfg: &CalibrationConfig) -> Result<Self, VideoError> {
        let codec = if cfg.through_codec {
            Some((H264Encoder::drone(&cfg.video)?, H264Decoder::new()?))
        } else {
            None
        };
        Ok(Self { codec })
    }

    /// The frame as the station sees it (`None` while the decoder has nothing to show).
    fn pass(&mut self, bgr: &Mat) -> Result<Option<Mat>, CalibrationError> {
        let Some((enc, dec)) = &mut self.codec else {
            return Ok(Some(bgr.try_clone().map_err(VideoError::from)?));
        };
        let unit = enc.encode_bgr(bgr)?;
        Ok(dec.decode(&unit.annexb)?)
    }
}
