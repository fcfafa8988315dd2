//! Dead reckoning from navdata velocities (drone.md §4.3).

use nalgebra::{Rotation2, Vector2};
use serde::{Deserialize, Serialize};

use super::{MapConfig, MapPoint};
use crate::control::FlightInputs;

/// The drone's estimated pose in the map frame.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose {
    /// North, m.
    pub x: f64,
    /// East, m.
    pub y: f64,
    /// Altitude, m (navdata altitude, not integrated).
    pub z: f64,
    /// Heading, degrees clockwise from north.
    pub psi_deg: f64,
}

impl Pose {
    /// The horizontal position.
    pub fn point(&self) -> MapPoint {
        MapPoint {
            x: self.x,
            y: self.y,
        }
    }
}

/// Integrates ΔP_xy = R(ψ) · (vx, vy) · Δt (§4.3).
///
/// With X north, Y east and ψ clockwise from north, R(ψ) maps body forward (vx) and body right
/// (vy, the project's sign convention) to the map: ΔX = vx cos ψ − vy sin ψ,
/// ΔY = vx sin ψ + vy cos ψ — the ordinary rotation matrix, because both frames are
/// (forward/north, right/east) pairs. Each step uses the trapezoid of the previous and the
/// current sample's map velocity, which keeps turns accurate at the 15 Hz demo navdata rate.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DeadReckoning {
    pose: Pose,
    last: Option<(u64, Vector2<f64>)>,
}

impl DeadReckoning {
    /// Starts at the map origin (the take-off point).
    pub fn new() -> Self {
        Self::default()
    }

    /// The current pose estimate.
    pub fn pose(&self) -> Pose {
        self.pose
    }

    /// Resets to the origin (a new take-off point, e.g. after landing and a map reset).
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// Adds one navdata sample and returns the new pose. Samples not newer than the previous one
    /// are ignored for the position (duplicates); gaps are capped at `cfg.max_step_ms`.
    pub fn step(&mut self, cfg: &MapConfig, s: &FlightInputs) -> Pose {
        let velocity = Rotation2::new(s.psi_deg.to_radians()) * Vector2::new(s.vx_mps, s.vy_mps);
        match self.last {
            Some((t, _)) if s.t_ms <= t => {}
            Some((t, previous)) => {
                let dt = (s.t_ms - t).min(cfg.max_step_ms) as f64 / 1000.0;
                let delta = (previous + velocity) * (0.5 * dt);
                self.pose.x += delta.x;
                self.pose.y += delta.y;
                self.last = Some((s.t_ms, velocity));
            }
            None => self.last = Some((s.t_ms, velocity)),
        }
        self.pose.z = s.alt_m;
        self.pose.psi_deg = s.psi_deg;
        self.pose
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(t_ms: u64, vx: f64, vy: f64, psi: f64) -> FlightInputs {
        FlightInputs {
            t_ms,
            alt_m: 1.0,
            vx_mps: vx,
            vy_mps: vy,
            psi_deg: psi,
            ..Default::default()
        }
    }

    #[test]
    fn body_axes_map_to_the_map_frame() {
        let cfg = MapConfig::default();
        // Heading east (90°): forward is +Y, right is −X (south); 0.4 s at 1 m/s.
        for (vx, vy, ex, ey) in [(1.0, 0.0, 0.0, 0.4), (0.0, 1.0, -0.4, 0.0)] {
            let mut dr = DeadReckoning::new();
            dr.step(&cfg, &sample(0, vx, vy, 90.0));
            let p = dr.step(&cfg, &sample(400, vx, vy, 90.0));
            assert!((p.x - ex).abs() < 1e-9 && (p.y - ey).abs() < 1e-9, "{p:?}");
        }
    }

    #[test]
    fn duplicates_are_ignored_and_gaps_capped() {
        let cfg = MapConfig::default();
        let mut dr = DeadReckoning::new();
        dr.step(&cfg, &sample(0, 1.0, 0.0, 0.0));
        dr.step(&cfg, &sample(0, 1.0, 0.0, 0.0));
        assert_eq!(dr.pose().x, 0.0);
        let p = dr.step(&cfg, &sample(10_000, 1.0, 0.0, 0.0));
        assert!(
            (p.x - 0.5).abs() < 1e-9,
            "10 s gap integrated as 0.5 s: {p:?}"
        );
        assert_eq!(p.z, 1.0);
        dr.reset();
        assert_eq!(dr.pose(), Pose::default());
    }
}
