//! The recorder behind `pursuit sim --record DIR --frames N` (issue 4 item 6,
//! evaluation.md): renders N frames along the scenario's camera path and writes DIR in
//! exactly the layout of `shared/data/tracking/*`, so `pursuit eval track` runs on it:
//! `img/0001.jpg ...`, `groundtruth_rect.txt` (the target's visible box, `x,y,w,h`,
//! 1-based, `NaN,NaN,NaN,NaN` when not visible) and `meta.json`; plus `truth.jsonl` with
//! the full [`FrameTruth`] of every frame.

use super::error::WorldError;
use super::pose::{CameraMotion, CameraPose};
use super::scenario::{interpolate, CameraPath};
use super::truth::FrameTruth;
use super::World;
use opencv::core::{Mat, Vector};
use opencv::imgcodecs;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The tracking data's ground-truth convention string (as in its `meta.json`).
pub const GT_CONVENTION: &str =
    "x,y,w,h, 1-based pixel coordinates as published by OTB/UAV123/DTB70";

/// What to record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RecordOptions {
    /// Frames to write.
    pub frames: u32,
    /// Frame rate of the simulated camera (drone.md §3: ~30 fps).
    pub fps: f64,
    /// Simulated time of the first frame (s).
    pub start_s: f64,
    /// Sequence name for `meta.json` (default: `sim_<scenario name>`).
    pub name: Option<String>,
    /// What `meta.json` calls the scenario (its file path, or the built-in name).
    pub scenario_label: Option<String>,
    /// JPEG quality (0–100).
    pub jpeg_quality: i32,
}

impl Default for RecordOptions {
    fn default() -> Self {
        RecordOptions {
            frames: 300,
            fps: 30.0,
            start_s: 0.0,
            name: None,
            scenario_label: None,
            jpeg_quality: 90,
        }
    }
}

/// The `meta.json` of a recorded sequence (the tracking data's fields plus provenance).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SequenceMeta {
    /// Sequence name.
    pub name: String,
    /// Frame count.
    pub frames: u32,
    /// Frame width (px).
    pub width: i32,
    /// Frame height (px).
    pub height: i32,
    /// First image file name.
    pub first_frame_file: String,
    /// Last image file name.
    pub last_frame_file: String,
    /// Seen from a drone.
    pub drone_view: bool,
    /// Rows with `NaN` (target not visible).
    pub nan_rows: u32,
    /// Ground-truth convention.
    pub gt_convention: String,
    /// Scenario file or name.
    pub scenario: String,
    /// Scenario seed.
    pub seed: u64,
    /// Frame rate (fps).
    pub fps: f64,
    /// Producer.
    pub origin: String,
}

/// Camera pose of the scenario's camera path at `t` (for recordings and scripted flights).
pub fn path_pose(world: &World, t: f64) -> CameraPose {
    let s = world.scenario();
    match &s.camera_path {
        CameraPath::Hold { pose } => pose.unwrap_or_else(|| s.hover_pose()),
        CameraPath::Track { pose } => {
            let mut p = pose.unwrap_or_else(|| s.hover_pose());
            if let Some(target) = world.target_position(t) {
                p.yaw_deg = (target.1 - p.y).atan2(target.0 - p.x).to_degrees();
            }
            p
        }
        CameraPath::Keyframes { keys } => interpolate(keys, t),
        CameraPath::Calibration => match &s.calibration {
            Some(c) => c.pose_at_distance(c.flight.at(t).0),
            None => s.hover_pose(),
        },
    }
}

/// Angular rates between two poses `dt` apart (for the rotation blur).
fn rates(a: &CameraPose, b: &CameraPose, dt: f64) -> CameraMotion {
    let wrap = |d: f64| (d + 540.0).rem_euclid(360.0) - 180.0;
    CameraMotion {
        yaw_rate_dps: wrap(b.yaw_deg - a.yaw_deg) / dt,
        pitch_rate_dps: (b.pitch_deg - a.pitch_deg) / dt,
        roll_rate_dps: (b.roll_deg - a.roll_deg) / dt,
    }
}

/// One `groundtruth_rect.txt` line: the target's visible box, 1-based.
pub fn gt_line(truth: &FrameTruth) -> String {
    match truth.target().and_then(|t| t.visible_box) {
        Some([x, y, w, h]) => format!("{},{},{},{}", x + 1.0, y + 1.0, w, h),
        None => "NaN,NaN,NaN,NaN".to_string(),
    }
}

/// Render and write the sequence; `progress` is called after each frame. DIR must not
/// exist or be empty (an existing recording is never overwritten).
pub fn record_sequence(
    world: &mut World,
    dir: &Path,
    opts: &RecordOptions,
    mut progress: impl FnMut(u32),
) -> Result<SequenceMeta, WorldError> {
    let err = |path: &Path, reason: String| WorldError::Record {
        path: path.to_path_buf(),
        reason,
    };
    if opts.frames == 0
        || !(opts.fps > 0.0 && opts.fps.is_finite())
        || !(0..=100).contains(&opts.jpeg_quality)
    {
        return Err(err(
            dir,
            "frames must be ≥ 1, fps > 0 and jpeg_quality 0–100".into(),
        ));
    }
    if dir.exists()
        && std::fs::read_dir(dir)
            .map_err(|e| err(dir, e.to_string()))?
            .next()
            .is_some()
    {
        return Err(err(dir, "the directory exists and is not empty".into()));
    }
    let img_dir = dir.join("img");
    std::fs::create_dir_all(&img_dir).map_err(|e| err(&img_dir, e.to_string()))?;
    let digits = opts.frames.to_string().len().max(4);
    let file = |i: u32| format!("{:0digits$}.jpg", i + 1);
    let mut gt = create(&dir.join("groundtruth_rect.txt"))?;
    let mut jsonl = create(&dir.join("truth.jsonl"))?;
    let params: Vector<i32> = [imgcodecs::IMWRITE_JPEG_QUALITY, opts.jpeg_quality]
        .into_iter()
        .collect();
    let (mut frame, mut nan_rows) = (Mat::default(), 0);
    let dt = 1.0 / opts.fps;
    for i in 0..opts.frames {
        let t = opts.start_s + f64::from(i) * dt;
        let pose = path_pose(world, t);
        let motion = rates(&path_pose(world, t - dt), &pose, dt);
        world.render_front_moving(t, &pose, &motion, &mut frame)?;
        let truth = world.truth(t, &pose);
        let path = img_dir.join(file(i));
        let ok = imgcodecs::imwrite(&path, &frame, &params)?;
        if !ok {
            return Err(err(&path, "JPEG encoder refused the frame".into()));
        }
        let line = gt_line(&truth);
        nan_rows += u32::from(line.starts_with("NaN"));
        writeln!(gt.1, "{line}").map_err(|e| err(&gt.0, e.to_string()))?;
        let json = serde_json::to_string(&truth).map_err(|e| err(&jsonl.0, e.to_string()))?;
        writeln!(jsonl.1, "{json}").map_err(|e| err(&jsonl.0, e.to_string()))?;
        progress(i + 1);
    }
    gt.1.flush().map_err(|e| err(&gt.0, e.to_string()))?;
    jsonl.1.flush().map_err(|e| err(&jsonl.0, e.to_string()))?;
    let s = world.scenario();
    let meta = SequenceMeta {
        name: opts
            .name
            .clone()
            .unwrap_or_else(|| format!("sim_{}", s.name)),
        frames: opts.frames,
        width: super::FRONT_SIZE.0,
        height: super::FRONT_SIZE.1,
        first_frame_file: file(0),
        last_frame_file: file(opts.frames - 1),
        drone_view: true,
        nan_rows,
        gt_convention: GT_CONVENTION.to_string(),
        scenario: opts
            .scenario_label
            .clone()
            .unwrap_or_else(|| s.name.clone()),
        seed: s.seed,
        fps: opts.fps,
        origin: "pursuit sim --record (rendered by drone::sim::world)".to_string(),
    };
    let meta_path = dir.join("meta.json");
    let text = serde_json::to_string_pretty(&meta).map_err(|e| err(&meta_path, e.to_string()))?;
    std::fs::write(&meta_path, text + "\n").map_err(|e| err(&meta_path, e.to_string()))?;
    Ok(meta)
}

fn create(path: &Path) -> Result<(PathBuf, std::io::BufWriter<std::fs::File>), WorldError> {
    let f = std::fs::File::create(path).map_err(|e| WorldError::Record {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    Ok((path.to_path_buf(), std::io::BufWriter::new(f)))
}
