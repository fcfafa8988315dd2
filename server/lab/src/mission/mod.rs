//! `pursuit mission` (evaluation.md §2.5): the closed loop in the simulator
//! through the real protocol — photo → acquisition → pursuit — scored with the simulator's
//! ground truth on the simulated clock.
//!
//! [`runner`] spawns the simulator in-process with the scenario, connects the real link
//! (through the stamping AT relay of [`crate::bench::latency`]), builds the pursuit core with
//! the target's photo, arms the autopilot in the mission's mode and runs the loop task for the
//! duration of simulated time; [`score`] scores every processed frame against the truth of
//! that frame; [`calibration`] is the depth-calibration mission; [`report`] is the JSON;
//! [`target_photo`] swaps the target's photo for another of the persons folder.
//!
//! The target photo is the photo the simulator textures the target with
//! (`SimHandle::target_photo`): the persons-folder photo when the scenario names one, else the
//! rendered look of a generated person.

pub mod calibration;
pub mod report;
pub mod runner;
pub mod score;
pub mod target_photo;

use pursuit_drone::command::AutopilotMode;
use pursuit_drone::sim::world::Scenario;
use serde::{Deserialize, Serialize};

use pursuit_server::pursuit::task::TaskConfig;
use pursuit_server::pursuit::PursuitConfig;

pub use report::MissionReport;
pub use runner::{run, MissionError, MissionOptions};

/// What a mission does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MissionMode {
    /// Standby pursuit (drone.md §4.4).
    Standby,
    /// Sentry: landed on a raised spot until the target is acquired.
    Sentry,
    /// Search: patrol the scenario's `[mission] patrol` route.
    Search,
    /// Depth calibration on the scenario's template (drone.md §4.2).
    Calibration,
}

impl MissionMode {
    /// The mode the scenario's content calls for: a calibration template → calibration; a
    /// patrol route → search; a drone starting on a raised surface → sentry; else standby.
    pub fn infer(s: &Scenario) -> Self {
        if s.calibration.is_some() {
            Self::Calibration
        } else if !s.mission.patrol.is_empty() {
            Self::Search
        } else if s.drone.z > 0.0 {
            Self::Sentry
        } else {
            Self::Standby
        }
    }

    /// The autopilot mode it arms (`None` for calibration, which does not fly the loop).
    pub fn autopilot(self) -> Option<AutopilotMode> {
        match self {
            Self::Standby => Some(AutopilotMode::Standby),
            Self::Sentry => Some(AutopilotMode::Sentry),
            Self::Search => Some(AutopilotMode::Search),
            Self::Calibration => None,
        }
    }
}

/// Every tunable of a mission run (one typed section per part).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct MissionConfig {
    /// The pursuit loop (its geofence is replaced by the scenario's world square, less
    /// `fence_margin_m`).
    pub pursuit: PursuitConfig,
    /// The loop task (its `time_scale` is set to the simulator's).
    pub task: TaskConfig,
    /// Scoring definitions.
    pub scoring: score::ScoringConfig,
    /// The calibration mission.
    pub calibration: calibration::CalibrationConfig,
    /// The fence stays this far inside the world's edges (its backdrops), m.
    pub fence_margin_m: f64,
    /// Arrival radius of the patrol waypoints, m (drone.md §4.4).
    pub waypoint_radius_m: f64,
    /// Mission length when neither `--duration` nor the scenario's `duration_s` gives one, s.
    pub default_duration_s: f64,
}

impl Default for MissionConfig {
    fn default() -> Self {
        Self {
            pursuit: PursuitConfig::default(),
            task: TaskConfig::default(),
            scoring: score::ScoringConfig::default(),
            calibration: calibration::CalibrationConfig::default(),
            fence_margin_m: 2.0,
            waypoint_radius_m: 0.5,
            default_duration_s: 60.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shipped(name: &str) -> Scenario {
        let path = format!(
            "{}/../../drone/scenarios/{name}.toml",
            env!("CARGO_MANIFEST_DIR")
        );
        Scenario::load(std::path::Path::new(&path)).expect("shipped scenario")
    }

    #[test]
    fn the_shipped_scenarios_imply_their_modes() {
        assert_eq!(
            MissionMode::infer(&shipped("standby")),
            MissionMode::Standby
        );
        assert_eq!(MissionMode::infer(&shipped("sentry")), MissionMode::Sentry);
        assert_eq!(MissionMode::infer(&shipped("search")), MissionMode::Search);
        assert_eq!(
            MissionMode::infer(&shipped("calibration")),
            MissionMode::Calibration
        );
        assert_eq!(MissionMode::Calibration.autopilot(), None);
        assert_eq!(MissionMode::Sentry.autopilot(), Some(AutopilotMode::Sentry));
    }
}
