//! Every constant of the control law and navigation (drone.md §4.1, §4.3).

use serde::{Deserialize, Serialize};

/// Control-law settings. Defaults are the spec's values; the server aggregates this struct into
/// its one config (`PURSUIT_CONTROL__SURGE_CAP_MPS=1.0`, gcs.md §1.2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ControlConfig {
    /// Camera focal length in px at the stream size (§4.0: 560 at 640x360, or the calibrated f
    /// of §4.2). Used for the distance D and the clearance C.
    pub focal_px: f64,
    /// Autopilot surge cap, m/s (§4.1: 0.75).
    pub surge_cap_mps: f64,
    /// Autopilot heave cap, m/s (§4.1: 0.5).
    pub heave_cap_mps: f64,
    /// Autopilot yaw-rate cap, °/s (§4.1: 60).
    pub yaw_cap_dps: f64,
    /// Drone speed at full PCMD tilt with the configured `euler_angle_max`, m/s (§4.1: ≈ 3).
    pub drone_max_speed_mps: f64,
    /// Drone vertical speed at full gaz (`control:control_vz_max` 1000 mm/s, §4.1).
    pub drone_max_vz_mps: f64,
    /// Drone yaw rate at full PCMD yaw (`control:control_yaw` 2.09 rad/s ≈ 120 °/s, §4.1).
    pub drone_max_yaw_dps: f64,
    /// Target height H_T before any update, m (§4.1 example: 1.75).
    pub target_height_m: f64,
    /// Lower clamp of the target height update, m (§4.1: 1.2).
    pub target_height_min_m: f64,
    /// Upper clamp of the target height update, m (§4.1: 2.2).
    pub target_height_max_m: f64,
    /// The target height is updated at most once per this many ms (§4.1: once a second).
    pub height_update_period_ms: u64,
    /// A map-click / MOV destination is reached within this radius, m (§4.3: 0.3).
    pub arrival_radius_m: f64,
    /// Navigation surge is scaled by min(1, d / this) near the destination, m; 0 disables
    /// (an addition to §4.3 that removes the orbit around the arrival radius, see
    /// [`super::navigate()`]).
    pub approach_slowdown_m: f64,
}

impl Default for ControlConfig {
    fn default() -> Self {
        Self {
            focal_px: 560.0,
            surge_cap_mps: 0.75,
            heave_cap_mps: 0.5,
            yaw_cap_dps: 60.0,
            drone_max_speed_mps: 3.0,
            drone_max_vz_mps: 1.0,
            drone_max_yaw_dps: 120.0,
            target_height_m: 1.75,
            target_height_min_m: 1.2,
            target_height_max_m: 2.2,
            height_update_period_ms: 1000,
            arrival_radius_m: 0.3,
            approach_slowdown_m: 1.0,
        }
    }
}
