//! Sentry mission, reduced duration (issue 9 "Must show"): the drone waits on its 1 m
//! platform while three distractors pass, and acquires the target that arrives after 20 s
//! with 0 false acquisitions.

mod mission_support;

#[test]
fn sentry_acquires_the_target_and_no_distractor() {
    let r = mission_support::run("sentry", 34.0, 0.45);
    let s = r.score.expect("a pursuit mission is scored");
    assert!(s.acquired, "{s:?}");
    assert_eq!(s.false_acquisitions, 0, "{s:?}");
    let first = s.first_visible_s.expect("the target became visible");
    assert!(
        first >= 20.0,
        "the target only enters at 20 s, seen at {first}"
    );
}
