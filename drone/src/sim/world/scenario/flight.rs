//! Scripted camera paths for recording, and the calibration scene (issue 4 items 6–7,
//! drone.md §4.2).

use super::super::pose::CameraPose;
use serde::{Deserialize, Serialize};

/// How the recorder (`pursuit sim --record`) moves the camera.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum CameraPath {
    /// Hold one pose (default: above the drone start at the hover altitude, level).
    Hold {
        /// The pose; absent = drone start, 1 m above its surface, level.
        #[serde(default)]
        pose: Option<CameraPose>,
    },
    /// Hold a position but turn (yaw) to keep the target centred, like a hovering pursuit.
    Track {
        /// The position (its yaw is ignored); absent = as for `hold`.
        #[serde(default)]
        pose: Option<CameraPose>,
    },
    /// Linear interpolation between timed poses (held before the first and after the last).
    Keyframes {
        /// Keyframes in increasing time.
        keys: Vec<PoseKey>,
    },
    /// The stepped flight of `[calibration.flight]`.
    Calibration,
}

impl Default for CameraPath {
    fn default() -> Self {
        CameraPath::Hold { pose: None }
    }
}

/// A timed camera pose.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseKey {
    /// Time (s).
    pub t_s: f64,
    /// Pose at that time (`{ x, y, z, yaw_deg, pitch_deg, roll_deg }`, angles default 0).
    pub pose: CameraPose,
}

/// The depth template of drone.md §4.2 on a wall, and the scripted calibration flight.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationSpec {
    /// Template centre north (m).
    pub x: f64,
    /// Template centre east (m).
    pub y: f64,
    /// Template centre height (m).
    pub z: f64,
    /// Direction the template faces (its normal, clockwise from north; 180 = faces south).
    pub facing_deg: f64,
    /// Put a white wall (3 m × 2.5 m) behind the template.
    #[serde(default = "yes")]
    pub wall: bool,
    /// The scripted flight.
    #[serde(default)]
    pub flight: CalibrationFlight,
}

fn yes() -> bool {
    true
}

/// Exact ΔD steps in front of the template, the camera on the template's axis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CalibrationFlight {
    /// First camera-to-template distance (m).
    pub start_m: f64,
    /// Step ΔD (m).
    pub step_m: f64,
    /// Number of steps (samples = steps + 1).
    pub steps: u32,
    /// Time held still at each distance (s).
    pub hold_s: f64,
    /// Time spent moving between distances (s).
    pub move_s: f64,
}

impl Default for CalibrationFlight {
    /// drone.md §4.2's reference: 20 steps of 50 mm from 0.5 m to 1.5 m.
    fn default() -> Self {
        CalibrationFlight {
            start_m: 0.5,
            step_m: 0.05,
            steps: 20,
            hold_s: 1.0,
            move_s: 0.5,
        }
    }
}

impl CalibrationFlight {
    /// Distance at sample `i` (exact by construction).
    pub fn distance(&self, i: u32) -> f64 {
        self.start_m + self.step_m * f64::from(i)
    }

    /// Total flight time (s).
    pub fn duration_s(&self) -> f64 {
        f64::from(self.steps) * (self.hold_s + self.move_s) + self.hold_s
    }

    /// Distance at time `t`, and the sample index when the camera is holding still.
    pub fn at(&self, t: f64) -> (f64, Option<u32>) {
        let period = self.hold_s + self.move_s;
        let t = t.max(0.0);
        let i = ((t / period).floor() as u32).min(self.steps);
        let phase = t - f64::from(i) * period;
        if i == self.steps || phase < self.hold_s {
            return (self.distance(i), Some(i));
        }
        let s = (phase - self.hold_s) / self.move_s.max(1e-9);
        (self.distance(i) + self.step_m * s, None)
    }
}

impl CalibrationSpec {
    /// Camera pose at distance `d` on the template's axis, looking at it.
    pub fn pose_at_distance(&self, d: f64) -> CameraPose {
        let (s, c) = self.facing_deg.to_radians().sin_cos();
        CameraPose::level(
            self.x + c * d,
            self.y + s * d,
            self.z,
            self.facing_deg + 180.0,
        )
    }
}

/// Pose of a keyframed path at `t`.
pub fn interpolate(keys: &[PoseKey], t: f64) -> CameraPose {
    let Some(first) = keys.first() else {
        return CameraPose::default();
    };
    if t <= first.t_s {
        return first.pose;
    }
    for w in keys.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        if t <= b.t_s {
            let s = (t - a.t_s) / (b.t_s - a.t_s).max(1e-9);
            let l = |p: f64, q: f64| p + (q - p) * s;
            // Yaw the short way round.
            let dyaw = (b.pose.yaw_deg - a.pose.yaw_deg + 540.0).rem_euclid(360.0) - 180.0;
            return CameraPose {
                x: l(a.pose.x, b.pose.x),
                y: l(a.pose.y, b.pose.y),
                z: l(a.pose.z, b.pose.z),
                yaw_deg: a.pose.yaw_deg + dyaw * s,
                pitch_deg: l(a.pose.pitch_deg, b.pose.pitch_deg),
                roll_deg: l(a.pose.roll_deg, b.pose.roll_deg),
            };
        }
    }
    keys[keys.len() - 1].pose
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn calibration_flight_holds_at_exact_steps() {
        let f = CalibrationFlight::default();
        assert_eq!(f.at(0.2), (0.5, Some(0)));
        let (d, i) = f.at(1.5 * 3.0 + 0.3);
        assert_eq!(i, Some(3));
        assert!((d - 0.65).abs() < 1e-12);
        let (d, i) = f.at(1.25);
        assert!(i.is_none() && d > 0.5 && d < 0.55);
        assert_eq!(f.at(1e6), (f.distance(20), Some(20)));
        assert!((f.distance(20) - 1.5).abs() < 1e-12);
    }

    #[test]
    fn keyframes_interpolate_and_yaw_wraps() {
        let k = |t: f64, yaw: f64| PoseKey {
            t_s: t,
            pose: CameraPose::level(t, 0.0, 1.0, yaw),
        };
        let keys = [k(0.0, 350.0), k(2.0, 10.0)];
        let p = interpolate(&keys, 1.0);
        assert!((p.x - 1.0).abs() < 1e-12 && (p.yaw_deg - 360.0).abs() < 1e-9);
        assert_eq!(interpolate(&keys, 5.0).x, 2.0);
    }
}
