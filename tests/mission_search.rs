//! Search mission, reduced duration (issue 9 "Must show"): the patrolling drone acquires
//! the target, loses it behind the wall for about 3 s and re-acquires it within 3 s of its
//! reappearance.

mod mission_support;

#[test]
fn search_reacquires_after_the_occlusion() {
    let r = mission_support::run("search", 40.0, 0.5);
    let s = r.score.expect("a pursuit mission is scored");
    assert!(s.acquired, "{s:?}");
    assert!(
        s.occlusions >= 1,
        "the target was never hidden after acquisition: {s:?}"
    );
    assert!(s.reacquired, "{s:?}");
}
