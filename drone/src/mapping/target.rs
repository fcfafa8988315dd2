//! The target's map position from bearing and distance (drone.md §4.3).

use super::{MapPoint, Pose};

/// ε_x = 2 atan(w / 2f), the horizontal field of view in degrees (§4.0: ≈ 59.5° at f = 560,
/// w = 640).
pub fn horizontal_fov_deg(frame_w: f64, focal_px: f64) -> f64 {
    2.0 * (frame_w / (2.0 * focal_px)).atan().to_degrees()
}

/// Target position = drone position + D along the bearing ψ + (T_x/w − ½) ε_x (§4.3): the
/// target is `distance_m` away in the direction of the camera ray through column `cx`.
pub fn target_position(
    drone: &Pose,
    distance_m: f64,
    cx: f64,
    frame_w: f64,
    focal_px: f64,
) -> MapPoint {
    let bearing = drone.psi_deg + (cx / frame_w - 0.5) * horizontal_fov_deg(frame_w, focal_px);
    let b = bearing.to_radians();
    MapPoint {
        x: drone.x + distance_m * b.cos(),
        y: drone.y + distance_m * b.sin(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fov_matches_the_spec() {
        assert!((horizontal_fov_deg(640.0, 560.0) - 59.49).abs() < 0.01);
        assert!((horizontal_fov_deg(360.0, 560.0) - 35.64).abs() < 0.01);
    }

    #[test]
    fn centred_target_lies_along_the_heading() {
        let drone = Pose {
            x: 1.0,
            y: 2.0,
            z: 1.2,
            psi_deg: 90.0,
        };
        let p = target_position(&drone, 3.0, 320.0, 640.0, 560.0);
        assert!(
            (p.x - 1.0).abs() < 1e-9 && (p.y - 5.0).abs() < 1e-9,
            "{p:?}"
        );
    }

    #[test]
    fn right_edge_is_half_the_fov_clockwise() {
        let drone = Pose::default();
        let p = target_position(&drone, 2.0, 640.0, 640.0, 560.0);
        let b = (horizontal_fov_deg(640.0, 560.0) / 2.0).to_radians();
        assert!((p.x - 2.0 * b.cos()).abs() < 1e-9 && (p.y - 2.0 * b.sin()).abs() < 1e-9);
        assert!(p.y > 0.0, "right of a north heading is east");
    }
}
