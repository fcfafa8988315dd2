//! The drone camera's 6-DoF pose and angular rates, in the map frame of drone.md §4.0.

use serde::{Deserialize, Serialize};

/// Pose of the camera in the map frame (drone.md §4.0: X north, Y east, headings clockwise).
///
/// Angles follow the aerospace (NED) convention the AR.Drone reports in navdata: yaw ψ
/// clockwise from north, pitch θ nose up positive, roll φ right wing down positive.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraPose {
    /// North position (m).
    pub x: f64,
    /// East position (m).
    pub y: f64,
    /// Altitude of the camera above the ground (m).
    pub z: f64,
    /// Heading, clockwise from north (degrees).
    pub yaw_deg: f64,
    /// Nose-up pitch (degrees).
    pub pitch_deg: f64,
    /// Right-wing-down roll (degrees).
    pub roll_deg: f64,
}

impl CameraPose {
    /// A level pose at (`x`, `y`, `z`) looking along `yaw_deg`.
    pub fn level(x: f64, y: f64, z: f64, yaw_deg: f64) -> Self {
        CameraPose {
            x,
            y,
            z,
            yaw_deg,
            pitch_deg: 0.0,
            roll_deg: 0.0,
        }
    }
}

/// Angular rates of the drone while the frame is exposed; they drive the rotation motion blur.
///
/// Kept out of [`CameraPose`] so the pose stays the agreed interface; a still camera
/// (`CameraMotion::default()`) renders without blur.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct CameraMotion {
    /// Yaw rate (degrees/s, clockwise positive).
    pub yaw_rate_dps: f64,
    /// Pitch rate (degrees/s, nose up positive).
    pub pitch_rate_dps: f64,
    /// Roll rate (degrees/s, right wing down positive).
    pub roll_rate_dps: f64,
}
