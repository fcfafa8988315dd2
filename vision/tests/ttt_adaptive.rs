//! The adaptive TTT variant on constructed frames: a shifted and scaled
//! target is followed with the right scale, so is a five-fold change of size
//! either way, the motion prior prefers the nearer of two identical targets,
//! a vanished target is reported lost.

use opencv::core::{Mat, Rect, Scalar, Size, CV_8UC3};
use opencv::imgproc;
use opencv::prelude::*;
use pursuit_vision::tracker::Tracker;
use pursuit_vision::ttt::variants;

/// A textured 40×40 object (its own seed, so it differs from any background).
fn object() -> Mat {
    pursuit_vision::ttt::synthetic::texture(40, 40, 77, 5, 1.5).unwrap()
}

/// A 320×240 frame: a flat grey background with `obj` resized to `side`
/// pasted with its top-left at each of `at`.
fn frame(obj: &Mat, side: i32, at: &[(i32, i32)]) -> Mat {
    let mut m = Mat::new_rows_cols_with_default(240, 320, CV_8UC3, Scalar::all(110.0)).unwrap();
    let mut scaled = Mat::default();
    imgproc::resize(
        obj,
        &mut scaled,
        Size::new(side, side),
        0.0,
        0.0,
        imgproc::INTER_AREA,
    )
    .unwrap();
    for &(x, y) in at {
        let mut roi = Mat::roi_mut(&mut m, Rect::new(x, y, side, side)).unwrap();
        scaled.copy_to(&mut roi).unwrap();
    }
    m
}

/// The loop's tracker, `ttt-adaptive-bgr`.
fn adaptive() -> Box<dyn Tracker> {
    variants::tracker("ttt-adaptive-bgr").unwrap().unwrap()
}

#[test]
fn a_shifted_and_growing_target_is_followed_with_its_scale() {
    let mut t = adaptive();
    let obj = object();
    t.init(&frame(&obj, 40, &[(100, 80)]), Rect::new(100, 80, 40, 40))
        .unwrap();
    let mut side = 40.0f64;
    let (mut x, mut y) = (100.0f64, 80.0f64);
    for _ in 0..6 {
        // Grow 5 % a frame about the centre while moving (6, 3) px.
        let grown = side * 1.05;
        x += 6.0 - (grown - side) / 2.0;
        y += 3.0 - (grown - side) / 2.0;
        side = grown;
        let s = side.round() as i32;
        let out = t
            .update(&frame(&obj, s, &[(x.round() as i32, y.round() as i32)]))
            .unwrap();
        assert!(out.found, "{out:?}");
        let b = out.bbox;
        let centre_err = (f64::from(b.x) + f64::from(b.width) / 2.0 - (x + side / 2.0))
            .hypot(f64::from(b.y) + f64::from(b.height) / 2.0 - (y + side / 2.0));
        assert!(
            centre_err <= 2.0,
            "centre off by {centre_err}: {b:?} vs side {side} at ({x}, {y})"
        );
    }
    let b = t
        .update(&frame(
            &obj,
            side.round() as i32,
            &[(x.round() as i32, y.round() as i32)],
        ))
        .unwrap()
        .bbox;
    let ratio = f64::from(b.width) / side;
    assert!(
        (0.93..=1.07).contains(&ratio),
        "box {b:?} vs true side {side:.1} (started at 40)"
    );
}

/// The box side / true side after the target's side goes from `from` to past `to`, `rate`
/// a frame, about the frame's centre (a person walking away from the camera, or one the
/// drone closes in on); every frame must be found.
fn side_ratio_after_a_change(from: f64, to: f64, rate: f64) -> f64 {
    let mut t = adaptive();
    let obj = object();
    let place = |side: f64| {
        let s = side.round() as i32;
        let (x, y) = (
            (160.0 - side / 2.0).round() as i32,
            (120.0 - side / 2.0).round() as i32,
        );
        (frame(&obj, s, &[(x, y)]), Rect::new(x, y, s, s))
    };
    let (first, init) = place(from);
    t.init(&first, init).unwrap();
    let mut side = from;
    let mut last = init;
    while (rate < 1.0 && side > to) || (rate > 1.0 && side < to) {
        side *= rate;
        let out = t.update(&place(side).0).unwrap();
        assert!(out.found, "lost at side {side:.1}: {out:?}");
        last = out.bbox;
    }
    f64::from(last.width) / side
}

#[test]
fn the_closed_loop_variant_follows_a_slowly_receding_target() {
    let ratio = side_ratio_after_a_change(80.0, 44.0, 0.99);
    assert!(
        (0.85..=1.15).contains(&ratio),
        "box / true side = {ratio:.2} after shrinking from 80 to 44 px"
    );
}

/// The scale search follows a five-fold change either way at 3 % a frame (within its ±5 %
/// step): the template's veto on a scale change (vision.md §3.5) must not hold back a real
/// one, such as a wakeboarder shrinking several-fold as the drone pulls away.
#[test]
fn a_target_shrinking_or_growing_five_fold_is_followed_to_its_size() {
    for (from, to, rate) in [(120.0, 24.0, 0.97), (24.0, 120.0, 1.03)] {
        let ratio = side_ratio_after_a_change(from, to, rate);
        assert!(
            (0.9..=1.1).contains(&ratio),
            "box / true side = {ratio:.2} after {from} → {to} px at {rate} a frame"
        );
    }
}

#[test]
fn the_motion_prior_prefers_the_nearer_of_two_identical_targets() {
    let obj = object();
    let mut t = adaptive();
    t.init(&frame(&obj, 30, &[(140, 100)]), Rect::new(140, 100, 30, 30))
        .unwrap();
    // The target moves 4 px right; an identical copy appears 28 px to the left
    // of where it was (inside the search window, and scanned first).
    let out = t
        .update(&frame(&obj, 30, &[(112, 100), (144, 100)]))
        .unwrap();
    assert!(out.found, "{out:?}");
    assert_eq!((out.bbox.x, out.bbox.y), (144, 100), "{out:?}");
}

#[test]
fn a_vanished_target_is_reported_lost_and_its_box_kept() {
    let obj = object();
    let mut t = adaptive();
    let init = Rect::new(120, 90, 40, 40);
    t.init(&frame(&obj, 40, &[(120, 90)]), init).unwrap();
    // The scene without the object: only the surround the colour model learned. (A frame of
    // colours the model never saw is not this case: they score a neutral ½, vision.md §3.5.)
    let out = t.update(&frame(&obj, 40, &[])).unwrap();
    assert!(!out.found, "{out:?}");
    assert_eq!(out.bbox, init);
    assert_eq!(out.tier, None);
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let mut t = adaptive();
    let f = frame(&object(), 40, &[(10, 10)]);
    assert!(t.update(&f).is_err(), "update before init");
    assert!(t.init(&Mat::default(), Rect::new(0, 0, 10, 10)).is_err());
    assert!(t.init(&f, Rect::new(400, 300, 10, 10)).is_err());
    t.init(&f, Rect::new(10, 10, 40, 40)).unwrap();
    let grey =
        Mat::new_rows_cols_with_default(240, 320, opencv::core::CV_8UC1, Scalar::all(0.0)).unwrap();
    assert!(t.update(&grey).is_err(), "a grey frame is rejected");
}
