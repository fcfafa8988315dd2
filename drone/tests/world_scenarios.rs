//! The shipped scenarios load, validate and render; the calibration scene's template
//! measures f·H/D (drone.md §4.2).

mod world_support;

use opencv::core::{self, Mat};
use opencv::prelude::*;
use pursuit_drone::sim::world::{path_pose, Scenario, World};
use std::path::Path;

fn scenario(name: &str) -> Scenario {
    Scenario::load(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenarios")
            .join(format!("{name}.toml")),
    )
    .unwrap()
}

#[test]
fn every_shipped_scenario_loads_and_renders() {
    for name in ["default", "standby", "sentry", "search", "calibration"] {
        let s = scenario(name);
        assert_eq!(s.name, name);
        // With the photos its people name (the shared CCP folder), as a mission renders it.
        let mut w = World::new(&s, Some(world_support::persons_dir().as_path())).unwrap();
        let mut out = Mat::default();
        let pose = path_pose(&w, 1.0);
        w.render_front(1.0, &pose, &mut out).unwrap();
        assert_eq!((out.cols(), out.rows()), (640, 360));
    }
}

#[test]
fn scenario_specifics_hold() {
    let standby = scenario("standby");
    let t = &standby.people[standby.target_index().unwrap()];
    assert!(t.loop_path);
    assert!(t
        .path
        .iter()
        .skip(1)
        .all(|w| w.speed_mps.is_some_and(|v| (0.5..=0.7).contains(&v))));
    let sentry = scenario("sentry");
    assert_eq!(sentry.drone.z, 1.0);
    assert_eq!(sentry.people[sentry.target_index().unwrap()].start_s, 20.0);
    assert_eq!(
        sentry
            .people
            .iter()
            .filter(|p| p.role != pursuit_drone::sim::world::scenario::Role::Target)
            .count(),
        3
    );
    assert_eq!(scenario("search").mission.patrol.len(), 4);
}

#[test]
fn calibration_flight_sees_the_red_square_at_f_h_over_d() {
    let mut s = scenario("calibration");
    s.camera.noise_sigma = 0.0;
    s.camera.auto_exposure = 0.0;
    let mut w = World::new(&s, None).unwrap();
    let flight = s.calibration.as_ref().unwrap().flight;
    let mut out = Mat::default();
    for i in [0, 10, 20] {
        let t = f64::from(i) * (flight.hold_s + flight.move_s) + 0.5;
        let pose = path_pose(&w, t);
        w.render_front(t, &pose, &mut out).unwrap();
        let side = red_side(&out, 560.0 * 0.055 / flight.distance(i));
        let expected = 560.0 * 0.055 / flight.distance(i);
        assert!(
            (side - expected).abs() <= 0.02 * expected,
            "step {i}: {side} vs {expected}"
        );
    }
}

/// Sub-pixel side of the red square at the image centre: red coverage per pixel from the
/// green channel (paper 236 → red 30), summed over a window around the centre that
/// holds the square and some paper only (the green and blue squares lie outside it).
fn red_side(img: &Mat, approx: f64) -> f64 {
    let half = (0.5 * approx + 4.0) as i32;
    let (cx, cy) = (320, 180);
    let mut area = 0.0;
    for y in cy - half..cy + half {
        for x in cx - half..cx + half {
            let p = img.at_2d::<core::Vec3b>(y, x).unwrap();
            area += ((236.0 - f64::from(p[1])) / (236.0 - 30.0)).clamp(0.0, 1.0);
        }
    }
    area.sqrt()
}
