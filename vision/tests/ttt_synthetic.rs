//! A template cut from a synthetic frame and shifted by known offsets is
//! recovered exactly by the faithful TTT variants (vision.md §3).

use opencv::core::{Mat, Rect};
use opencv::prelude::*;
use pursuit_vision::tracker::Tracker;
use pursuit_vision::ttt::{Tiered, TttConfig};

/// A deterministic smooth random BGR texture.
fn texture(cols: i32, rows: i32, seed: u64) -> Mat {
    pursuit_vision::ttt::synthetic::texture(cols, rows, seed, 7, 2.0).unwrap()
}

/// The scene seen with the camera shifted so that scene content moves by (dx, dy).
fn view(scene: &Mat, dx: i32, dy: i32) -> Mat {
    Mat::roi(scene, Rect::new(60 - dx, 60 - dy, 320, 240))
        .unwrap()
        .try_clone()
        .unwrap()
}

const OFFSETS: [(i32, i32); 8] = [
    (0, 0),
    (3, 2),
    (7, -4),
    (12, 5),
    (4, 11),
    (-6, 9),
    (-15, -3),
    (-20, -12),
];

fn recovers_offsets(cfg: TttConfig) {
    let scene = texture(440, 360, 42);
    let init = Rect::new(140, 100, 30, 40);
    let mut ttt = Tiered::new("t", cfg).unwrap();
    ttt.init(&view(&scene, 0, 0), init).unwrap();
    for (dx, dy) in OFFSETS.into_iter().skip(1) {
        let out = ttt.update(&view(&scene, dx, dy)).unwrap();
        assert!(out.found, "offset ({dx}, {dy}): {out:?}");
        assert_eq!(
            out.bbox,
            Rect::new(init.x + dx, init.y + dy, init.width, init.height),
            "offset ({dx}, {dy})"
        );
        assert!(out.confidence > 0.99, "{out:?}");
        assert!(out.tier.is_some());
    }
}

#[test]
fn faithful_ttt_recovers_known_shifts_exactly() {
    recovers_offsets(TttConfig::faithful());
}

#[test]
fn ttt111_recovers_known_shifts_exactly() {
    recovers_offsets(TttConfig::faithful_111());
}

#[test]
fn tiers_fill_by_the_policy() {
    let scene = texture(440, 360, 5);
    let mut ttt = Tiered::new("t", TttConfig::faithful()).unwrap();
    ttt.init(&view(&scene, 0, 0), Rect::new(140, 100, 30, 40))
        .unwrap();
    assert_eq!(ttt.tier_sizes(), [1, 0, 0]);
    let out = ttt.update(&view(&scene, 2, 1)).unwrap();
    // Found only in tier 1 (tier 2 empty): track tier 1, tier 2 gets region 1, tier 3 stays empty.
    assert_eq!(out.tier, Some(1));
    assert_eq!(ttt.tier_sizes(), [1, 1, 0]);
}

#[test]
fn a_vanished_target_is_reported_lost_and_the_last_box_kept() {
    let scene = texture(440, 360, 9);
    let mut ttt = Tiered::new("t", TttConfig::faithful()).unwrap();
    let init = Rect::new(140, 100, 30, 40);
    ttt.init(&view(&scene, 0, 0), init).unwrap();
    let other = texture(320, 240, 1234);
    let out = ttt.update(&other).unwrap();
    assert!(!out.found, "{out:?}");
    assert_eq!(out.bbox, init);
    assert_eq!(out.tier, None);
    assert_eq!(ttt.tier_sizes()[0], 1, "templates are kept while lost");
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let mut ttt = Tiered::new("t", TttConfig::faithful()).unwrap();
    let frame = texture(100, 80, 1);
    assert!(ttt.update(&frame).is_err(), "update before init");
    assert!(ttt.init(&Mat::default(), Rect::new(0, 0, 10, 10)).is_err());
    assert!(ttt.init(&frame, Rect::new(200, 200, 10, 10)).is_err());
    let bad = TttConfig {
        capacities: [1, 0, 1],
        ..TttConfig::faithful()
    };
    assert!(Tiered::new("t", bad).is_err());
}
