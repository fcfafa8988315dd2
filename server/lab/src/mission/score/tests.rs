//! The scoring definitions on constructed truth: a target whose upper body is the box
//! (100, 100, 40, 40) inside the person box (90, 80, 60, 200), one frame every 0.1 s.

use pursuit_drone::sim::world::scenario::Role;

use super::*;

const DT: f64 = 0.1;

fn truth(visible: f64) -> PersonTruth {
    PersonTruth {
        index: 0,
        name: "target".into(),
        role: Role::Target,
        present: true,
        position_m: [5.0, 0.0, 0.0],
        heading_deg: 0.0,
        speed_mps: 0.6,
        height_m: 1.75,
        distance_m: 5.0,
        depth_m: Some(5.0),
        visible_px: 1000,
        visible_fraction: visible,
        visible_box: Some([90.0, 80.0, 60.0, 200.0]),
        full_box: Some([90.0, 80.0, 60.0, 200.0]),
        upper_box: Some([100.0, 100.0, 40.0, 40.0]),
    }
}

const ON: Rect = Rect {
    x: 105,
    y: 105,
    width: 30,
    height: 30,
};
const OFF: Rect = Rect {
    x: 300,
    y: 105,
    width: 30,
    height: 30,
};

/// Frame `i` at `i · DT` with the target `visible` and the tracker's box `found`.
fn sample(i: usize, visible: f64, found: Option<Rect>) -> Sample {
    Sample {
        time_s: i as f64 * DT,
        found,
        locked_on: None,
        distance_m: found.map(|_| 5.5),
        target: Some(truth(visible)),
        drone: [0.0, 0.0, 1.0],
    }
}

fn ctx() -> ScoreContext {
    ScoreContext {
        cfg: ScoringConfig::default(),
        fence: FailsafeConfig {
            fence_half_side_m: Some(5.0),
            ..FailsafeConfig::default()
        },
        focal_px: 560.0,
        frame_h: 360.0,
    }
}

#[test]
fn ratios_count_from_the_first_acquisition() {
    // 10 frames before anything is acquired (not scored), then 10 locked, 10 lost.
    let mut s: Vec<Sample> = (0..10).map(|i| sample(i, 1.0, None)).collect();
    s.extend((10..20).map(|i| sample(i, 1.0, Some(ON))));
    s[10].locked_on = Some(ON);
    s.extend((20..30).map(|i| sample(i, 0.2, Some(OFF))));
    let r = score(&s, &ctx());
    assert!(r.acquired);
    assert_eq!(r.false_acquisitions, 0);
    assert_eq!(r.frames_after_acquisition, 20);
    assert!(
        (r.in_frame_ratio - 0.5).abs() < 1e-12,
        "{}",
        r.in_frame_ratio
    );
    assert!((r.lock_ratio - 0.5).abs() < 1e-12, "{}", r.lock_ratio);
    assert!((r.time_to_acquire_s.unwrap() - 1.0).abs() < 1e-9);
    assert_eq!(r.first_visible_s, Some(0.0));
    assert!((r.distance_error_mean_m.unwrap() - 0.5).abs() < 1e-12);
    assert_eq!(r.lost_events, 1);
}

#[test]
fn an_acquisition_outside_the_person_box_is_false_and_not_acquired() {
    let mut s: Vec<Sample> = (0..5).map(|i| sample(i, 1.0, Some(OFF))).collect();
    s[0].locked_on = Some(OFF);
    let r = score(&s, &ctx());
    assert!(!r.acquired);
    assert_eq!(r.false_acquisitions, 1);
    assert_eq!(r.time_to_acquire_s, None);
    assert!(!r.reacquired);
    assert_eq!(r.lock_ratio, 0.0);
}

/// Locked, then hidden for `hidden` frames, then visible with the lock back after `delay`
/// frames, and 40 more frames.
fn occlusion(hidden: usize, delay: usize) -> Vec<Sample> {
    let mut s: Vec<Sample> = (0..10).map(|i| sample(i, 1.0, Some(ON))).collect();
    s[0].locked_on = Some(ON);
    let mut i = 10;
    for _ in 0..hidden {
        s.push(sample(i, 0.0, None));
        i += 1;
    }
    for k in 0..delay + 40 {
        s.push(sample(i, 1.0, (k >= delay).then_some(ON)));
        i += 1;
    }
    s
}

#[test]
fn reacquired_within_3_s_of_reappearing() {
    let r = score(&occlusion(30, 25), &ctx());
    assert_eq!(r.occlusions, 1);
    assert!(r.reacquired);
    assert_eq!(r.lost_events, 1);
    let late = score(&occlusion(30, 35), &ctx());
    assert_eq!(late.occlusions, 1);
    assert!(!late.reacquired);
}

#[test]
fn short_gaps_are_not_events() {
    // 3 frames (0.3 s) hidden: below min_gap_s.
    let r = score(&occlusion(3, 0), &ctx());
    assert_eq!(r.occlusions, 0);
    assert_eq!(r.lost_events, 0);
    assert!(r.reacquired);
}

#[test]
fn fence_excursions_and_min_distance() {
    let mut s: Vec<Sample> = (0..10).map(|i| sample(i, 1.0, Some(ON))).collect();
    s[0].locked_on = Some(ON);
    for i in [2, 3, 6] {
        s[i].drone = [6.0, 0.0, 1.0];
    }
    let mut near = truth(1.0);
    near.distance_m = 1.25;
    s[8].target = Some(near);
    let r = score(&s, &ctx());
    assert_eq!(r.geofence_violations, 2);
    assert_eq!(r.min_distance_m, Some(1.25));
    // C for 1.75 m at f = 560, h = 360: 1.75 / (2 · 360/1120) · (2φ+1)/(3φ+1) ≈ 2.30 m.
    let c = pursuit_drone::control::clearance_m(560.0, 360.0, 1.75);
    assert!((r.clearance_error_mean_m.unwrap() - (5.0 - c)).abs() < 1e-9);
}

#[test]
fn nothing_processed_scores_zero() {
    let r = score(&[], &ctx());
    assert!(!r.acquired && !r.reacquired);
    assert_eq!((r.in_frame_ratio, r.lock_ratio), (0.0, 0.0));
    assert_eq!(r.min_distance_m, None);
}
