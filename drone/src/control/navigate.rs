//! Map-click / MOV navigation (drone.md §4.3): turn first, then go.

use super::{ControlConfig, Motion};
use crate::mapping::MapPoint;

/// Wraps an angle in degrees into [−180°, 180°).
pub fn wrap_deg(angle: f64) -> f64 {
    (angle + 180.0).rem_euclid(360.0) - 180.0
}

/// One navigation step towards a map point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Navigation {
    /// Motion to apply (zero once arrived; no heave: the altitude is held).
    pub motion: Motion,
    /// Whether the drone is within the arrival radius.
    pub arrived: bool,
    /// γ_T, bearing to the point, degrees clockwise from north.
    pub bearing_deg: f64,
    /// Δγ = γ_T − ψ wrapped into [−180°, 180°).
    pub heading_error_deg: f64,
    /// Distance to the point, m.
    pub distance_m: f64,
}

/// Steers from `from` with heading `psi_deg` towards `to` (§4.3): γ_T = atan2(Y_T − Y_D,
/// X_T − X_D) clockwise from north, Δγ = wrap(γ_T − ψ), R_γ = Δγ/360°, u_γ = 2R_γ,
/// u_x = 4(½ − |R_γ|)² · min(1, d / `approach_slowdown_m`); arrived (and no motion) within
/// `radius_m`.
///
/// The approach factor is an addition to §4.3, measured: with the caps of §4.1 the plain law
/// has a stable orbit where the translation turns the bearing as fast as the yaw loop turns
/// the nose — at Δγ = 90° (u_x = ¼ → 0.19 m/s, u_γ = ½ → 30 °/s) its radius is
/// 0.19 / 0.52 = 0.36 m, just outside the 0.3 m arrival radius, and a kinematic drone circled a
/// waypoint forever (test `plain_law_orbits_and_the_approach_factor_arrives`). Slowing the
/// surge linearly within 1 m removes every orbit of radius above 0.36 · d/1 m, so the drone
/// spirals in; it also halves the overshoot at arrival. `approach_slowdown_m = 0` gives the
/// plain §4.3 law.
pub fn navigate(
    cfg: &ControlConfig,
    from: MapPoint,
    psi_deg: f64,
    to: MapPoint,
    radius_m: f64,
) -> Navigation {
    let (dx, dy) = (to.x - from.x, to.y - from.y);
    let distance_m = dx.hypot(dy);
    let bearing_deg = dy.atan2(dx).to_degrees();
    let heading_error_deg = wrap_deg(bearing_deg - psi_deg);
    let arrived = distance_m <= radius_m;
    let r_gamma = heading_error_deg / 360.0;
    let motion = if arrived {
        Motion::ZERO
    } else {
        Motion {
            u_z: 0.0,
            u_gamma: 2.0 * r_gamma,
            u_x: 4.0 * (0.5 - r_gamma.abs()).powi(2) * approach(cfg, distance_m),
        }
    };
    Navigation {
        motion,
        arrived,
        bearing_deg,
        heading_error_deg,
        distance_m,
    }
}

/// The approach factor min(1, d / `approach_slowdown_m`) (1 when disabled).
fn approach(cfg: &ControlConfig, distance_m: f64) -> f64 {
    if cfg.approach_slowdown_m > 0.0 {
        (distance_m / cfg.approach_slowdown_m).min(1.0)
    } else {
        1.0
    }
}

impl ControlConfig {
    /// [`navigate`] with the configured arrival radius (map clicks and MOV commands, §4.3).
    pub fn navigate(&self, from: MapPoint, psi_deg: f64, to: MapPoint) -> Navigation {
        navigate(self, from, psi_deg, to, self.arrival_radius_m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const O: MapPoint = MapPoint { x: 0.0, y: 0.0 };

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-9
    }

    #[test]
    fn wrap_keeps_angles_in_range() {
        for (a, w) in [
            (0.0, 0.0),
            (190.0, -170.0),
            (-190.0, 170.0),
            (540.0, -180.0),
            (359.0, -1.0),
        ] {
            assert!(close(wrap_deg(a), w), "{a} → {}", wrap_deg(a));
        }
    }

    #[test]
    fn straight_ahead_goes_full_surge() {
        let n = navigate(
            &ControlConfig::default(),
            O,
            0.0,
            MapPoint { x: 5.0, y: 0.0 },
            0.3,
        );
        assert!(close(n.bearing_deg, 0.0) && close(n.motion.u_gamma, 0.0));
        assert!(close(n.motion.u_x, 1.0) && !n.arrived);
    }

    #[test]
    fn east_is_a_clockwise_turn() {
        // Point due east, heading north: Δγ = 90°, R_γ = ¼, u_γ = ½, u_x = 4 (¼)² = ¼.
        let n = navigate(
            &ControlConfig::default(),
            O,
            0.0,
            MapPoint { x: 0.0, y: 2.0 },
            0.3,
        );
        assert!(close(n.bearing_deg, 90.0) && close(n.heading_error_deg, 90.0));
        assert!(close(n.motion.u_gamma, 0.5) && close(n.motion.u_x, 0.25));
        // Directly behind: |R_γ| = ½, no surge, full turn.
        let n = navigate(
            &ControlConfig::default(),
            O,
            0.0,
            MapPoint { x: -2.0, y: 0.0 },
            0.3,
        );
        assert!(close(n.motion.u_gamma.abs(), 1.0) && close(n.motion.u_x, 0.0));
    }

    #[test]
    fn heading_error_wraps_across_180() {
        // Heading 170° (south-south-east), point at bearing −170° (south-south-west): the short
        // way is 20° clockwise, not 340° anticlockwise.
        let to = MapPoint {
            x: -10.0 * 170f64.to_radians().cos().abs(),
            y: -10.0 * 170f64.to_radians().sin(),
        };
        let n = navigate(&ControlConfig::default(), O, 170.0, to, 0.3);
        assert!(close(n.bearing_deg, -170.0), "{}", n.bearing_deg);
        assert!(close(n.heading_error_deg, 20.0), "{}", n.heading_error_deg);
        assert!(n.motion.u_gamma > 0.0);
        // And the mirror: heading −170°, point at 170° → 20° anticlockwise.
        let mirror = MapPoint { x: to.x, y: -to.y };
        let n = navigate(&ControlConfig::default(), O, -170.0, mirror, 0.3);
        assert!(close(n.heading_error_deg, -20.0) && n.motion.u_gamma < 0.0);
        assert!(close(n.motion.u_gamma, -2.0 * 20.0 / 360.0));
    }

    #[test]
    fn arrival_radius_stops_the_drone() {
        let cfg = ControlConfig::default();
        let from = MapPoint { x: 1.0, y: 1.0 };
        let inside = cfg.navigate(from, 45.0, MapPoint { x: 1.2, y: 1.2 }); // 0.283 m
        assert!(inside.arrived && inside.motion == Motion::ZERO);
        let outside = cfg.navigate(from, 45.0, MapPoint { x: 1.25, y: 1.25 }); // 0.354 m
        assert!(!outside.arrived);
        assert!(
            (outside.motion.u_x - 0.125f64.sqrt()).abs() < 1e-9,
            "slowed to d/1 m"
        );
    }

    /// Flies a kinematic drone (forward speed and yaw rate from the PCMD caps) from 0.5 m
    /// abeam of a point, nose pointing past it; returns whether it arrived within 60 s.
    fn arrives(cfg: &ControlConfig) -> bool {
        let to = MapPoint { x: 0.0, y: 0.0 };
        let (mut p, mut psi) = (MapPoint { x: -0.5, y: 0.5 }, 0.0f64);
        for _ in 0..2000 {
            let nav = cfg.navigate(p, psi, to);
            if nav.arrived {
                return true;
            }
            let v = nav.motion.u_x * cfg.surge_cap_mps;
            psi += nav.motion.u_gamma * cfg.yaw_cap_dps * 0.03;
            p.x += v * psi.to_radians().cos() * 0.03;
            p.y += v * psi.to_radians().sin() * 0.03;
        }
        false
    }

    #[test]
    fn plain_law_orbits_and_the_approach_factor_arrives() {
        let plain = ControlConfig {
            approach_slowdown_m: 0.0,
            ..ControlConfig::default()
        };
        assert!(!arrives(&plain), "the plain §4.3 law circles at ≈ 0.36 m");
        assert!(arrives(&ControlConfig::default()));
    }
}
