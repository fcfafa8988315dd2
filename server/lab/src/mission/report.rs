//! The mission JSON (evaluation.md `pursuit mission`): `scenario`, `duration_s` and the
//! scored fields of [`Score`] under their evaluation.md names, flattened into one object,
//! plus what a reader needs to judge them (mode, time scale, frame counts, latency). A
//! calibration mission carries the calibration fields (`focal_px`, `focal_error_pct`, …)
//! instead of the pursuit scores.

use serde::Serialize;

use super::calibration::CalibrationReport;
use super::score::Score;
use super::MissionMode;
use crate::bench::latency::LatencyReport;

/// Frame bookkeeping of a pursuit mission.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FrameCounts {
    /// Frames the simulator rendered and streamed during the mission.
    pub rendered: u32,
    /// Frames the loop processed (latest-wins: a slow loop skips frames).
    pub processed: usize,
    /// Processed frames scored against their truth.
    pub scored: usize,
    /// Processed frames whose truth was no longer held by the simulator.
    pub without_truth: usize,
}

/// One mission's JSON.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MissionReport {
    /// Scenario name.
    pub scenario: String,
    /// What was run.
    pub mode: MissionMode,
    /// Simulated seconds the mission ran.
    pub duration_s: f64,
    /// Simulated seconds per wall second.
    pub time_scale: f64,
    /// The evaluation.md scores (pursuit missions).
    #[serde(flatten)]
    pub score: Option<Score>,
    /// Frame counts (pursuit missions).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frames: Option<FrameCounts>,
    /// Frame → PCMD latency at the simulator (pursuit missions).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub latency: Option<LatencyReport>,
    /// The calibration result (calibration missions).
    #[serde(flatten)]
    pub calibration: Option<CalibrationReport>,
}
