//! Standby mission, reduced duration (issue 9 "Must show"): the target walking away at
//! 0.5 m/s stays in frame (in_frame_ratio ≥ 0.98 from the first acquisition), acquired with
//! no false acquisition. Simulated clock at a quarter of real time: the score counts frames
//! and does not depend on the machine's speed.

mod mission_support;

#[test]
fn standby_keeps_the_walking_target_in_frame() {
    let r = mission_support::run("standby", 24.0, 0.3);
    let s = r.score.expect("a pursuit mission is scored");
    let frames = r.frames.expect("frame counts");
    assert!(frames.scored >= 100, "{frames:?}");
    assert!(s.acquired, "{s:?}");
    assert_eq!(s.false_acquisitions, 0);
    assert!(s.frames_after_acquisition >= 100, "{s:?}");
    assert!(
        s.in_frame_ratio >= 0.98,
        "in_frame_ratio {}",
        s.in_frame_ratio
    );
}
