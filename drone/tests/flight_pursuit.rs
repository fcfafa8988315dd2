//! The pursuit law (drone.md §4.1) closing the loop on a kinematic drone and a pinhole camera:
//! PCMD values from `Motion::to_pcmd` are turned back into velocities with the drone's manual
//! maxima (3 m/s, 1 m/s, 120 °/s), so the test also checks the cap conversion end to end.
//! It must settle centred, at the target's chest height and at the clearance C.

use pursuit_drone::control::{
    clearance_m, pursue, ControlConfig, TargetObservation, CHEST_RATIO, UPPER_BODY_RATIO,
};

const F: f64 = 560.0;
const W: f64 = 640.0;
const H: f64 = 360.0;
const HT: f64 = 1.75;

#[derive(Debug, Clone, Copy)]
struct Drone {
    x: f64,
    y: f64,
    z: f64,
    psi_deg: f64,
}

/// What the front camera sees of a person standing at `(px, py)`; `None` when behind or out
/// of the frame.
fn observe(d: &Drone, px: f64, py: f64) -> Option<TargetObservation> {
    let (s, c) = d.psi_deg.to_radians().sin_cos();
    let (dx, dy) = (px - d.x, py - d.y);
    let forward = dx * c + dy * s;
    let right = -dx * s + dy * c;
    if forward <= 0.1 {
        return None;
    }
    let cx = W / 2.0 + F * right / forward;
    let cy = H / 2.0 - F * (CHEST_RATIO * HT - d.z) / forward;
    let seen = TargetObservation {
        cx,
        cy,
        h_px: F * UPPER_BODY_RATIO * HT / forward,
        frame_w: W,
        frame_h: H,
    };
    (0.0..=W).contains(&cx).then_some(seen)
}

/// Runs the loop for `seconds` at 30 ms ticks; returns the final drone and the last observation.
fn chase(mut d: Drone, px: f64, py: f64, seconds: f64) -> (Drone, TargetObservation) {
    let cfg = ControlConfig::default();
    let dt = 0.03;
    let mut last = None;
    for _ in 0..(seconds / dt) as usize {
        let seen = observe(&d, px, py).expect("target stays in view");
        let pcmd = pursue(&cfg, &seen, d.z, HT).motion.to_pcmd(&cfg);
        let forward = -f64::from(pcmd.pitch) * cfg.drone_max_speed_mps;
        let (s, c) = d.psi_deg.to_radians().sin_cos();
        d.x += forward * c * dt;
        d.y += forward * s * dt;
        d.z += f64::from(pcmd.gaz) * cfg.drone_max_vz_mps * dt;
        d.psi_deg += f64::from(pcmd.yaw) * cfg.drone_max_yaw_dps * dt;
        assert!(forward.abs() <= cfg.surge_cap_mps + 1e-6, "surge cap");
        assert!(
            f64::from(pcmd.yaw).abs() * cfg.drone_max_yaw_dps <= cfg.yaw_cap_dps + 1e-6,
            "yaw cap"
        );
        last = Some(seen);
    }
    (d, last.expect("at least one tick"))
}

fn assert_settled(d: &Drone, seen: &TargetObservation, px: f64, py: f64) {
    let c = clearance_m(F, H, HT);
    let dist = (px - d.x).hypot(py - d.y);
    assert!(
        (dist - c).abs() < 0.05 * c,
        "distance {dist:.3} m vs clearance {c:.3} m ({d:?})"
    );
    assert!(
        (seen.cx - W / 2.0).abs() < 5.0,
        "centred: T_x = {:.1}",
        seen.cx
    );
    assert!(
        (d.z - CHEST_RATIO * HT).abs() < 0.05,
        "altitude {:.3} m",
        d.z
    );
}

#[test]
fn approaches_a_far_target_off_to_the_right() {
    // Person 6 m north, 2 m east (bearing 18.4°), drone on the ground-ish at 0.8 m.
    let start = Drone {
        x: 0.0,
        y: 0.0,
        z: 0.8,
        psi_deg: 0.0,
    };
    let (d, seen) = chase(start, 6.0, 2.0, 60.0);
    assert_settled(&d, &seen, 6.0, 2.0);
    assert!(
        d.psi_deg > 10.0,
        "turned clockwise towards the target: {}",
        d.psi_deg
    );
}

#[test]
fn backs_off_from_a_target_too_close() {
    // Person 1.2 m ahead and a little left, drone too high.
    let start = Drone {
        x: 0.0,
        y: 0.0,
        z: 1.8,
        psi_deg: 90.0,
    };
    let (d, seen) = chase(start, -0.2, 1.2, 60.0);
    assert_settled(&d, &seen, -0.2, 1.2);
}

#[test]
fn heading_wraps_through_north() {
    // Heading −170° with the person at bearing 170°: 20° anticlockwise (left of centre in
    // the frame), not 340° clockwise — the law turns left, through the ±180° seam.
    let start = Drone {
        x: 0.0,
        y: 0.0,
        z: 1.2,
        psi_deg: -170.0,
    };
    let b = 170f64.to_radians();
    let (px, py) = (5.0 * b.cos(), 5.0 * b.sin());
    let (d, seen) = chase(start, px, py, 60.0);
    assert_settled(&d, &seen, px, py);
    assert!(
        d.psi_deg < -180.0,
        "turned anticlockwise through ±180°: {}",
        d.psi_deg
    );
}
