//! Calibration mission (issue 9 "Must show", drone.md §4.2): the scripted flight in exact
//! 0.05 m steps from 0.5 to 1.5 m, seen through the H.264 stream, recovers the simulator's
//! focal length within 2 %.

mod mission_support;

#[test]
fn calibration_recovers_the_focal_length_within_2_percent() {
    let r = mission_support::run("calibration", 31.0, 1.0);
    let c = r.calibration.expect("a calibration report");
    assert_eq!(c.true_focal_px, 560.0);
    assert_eq!(c.steps.len(), 21);
    assert!(c.steps.iter().all(|s| s.frames > 0));
    assert!(c.focal_error_pct < 2.0, "f = {} px", c.focal_px);
    assert!(r.score.is_none());
}
