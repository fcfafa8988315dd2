//! Template detection and depth on drawn pinhole frames (drone.md §4.2).

use super::*;
use crate::depth::render::{draw_template, FOCAL_PX};
use crate::depth::{depth_mm, recover_focal_length, CalibrationSample};

/// A fractional, varying image offset for step `i`, so edges land anywhere inside pixels.
fn offset(i: usize) -> (f64, f64) {
    (
        (i as f64 * 0.37) % 1.0 - 20.0,
        (i as f64 * 0.61) % 1.0 + 3.0,
    )
}

fn worst_depth_error(cfg: &DepthConfig) -> f64 {
    let colour = ColourConfig::default();
    let mut worst = 0.0_f64;
    for (i, d) in (500..=2000).step_by(100).enumerate() {
        let img = draw_template(f64::from(d), offset(i), 1.0);
        let red = measure_square(&img, cfg.red_hue, "red", cfg, &colour).expect("red");
        let est = depth_mm(FOCAL_PX, red.side_px, cfg).expect("depth");
        worst = worst.max((est - f64::from(d)).abs() / f64::from(d));
    }
    worst
}

#[test]
fn depth_within_1_7_percent_from_half_a_metre_to_two_metres() {
    let cfg = DepthConfig::default();
    for (i, d) in (500..=2000).step_by(100).enumerate() {
        let img = draw_template(f64::from(d), offset(i), 1.0);
        detect_template(&img, &cfg, &ColourConfig::default()).expect("parallel template accepted");
    }
    let refined = worst_depth_error(&cfg);
    let plain = worst_depth_error(&DepthConfig {
        subpixel_edges: false,
        ..DepthConfig::default()
    });
    eprintln!(
        "worst depth error 0.5-2 m: refined {:.3} %, plain sqrt(mask area) {:.3} %",
        refined * 100.0,
        plain * 100.0
    );
    assert!(refined <= 0.017, "worst depth error {refined}");
}

#[test]
fn calibration_on_drawn_frames_recovers_the_focal_length() {
    let cfg = DepthConfig::default();
    let colour = ColourConfig::default();
    let samples: Vec<CalibrationSample> = (0..=20)
        .map(|i| {
            let d = 500.0 + 50.0 * i as f64;
            let t = detect_template(&draw_template(d, offset(i), 1.0), &cfg, &colour)
                .expect("template");
            CalibrationSample {
                size_px: t.red.side_px,
                moved_mm: 50.0,
            }
        })
        .collect();
    let f = recover_focal_length(&samples, &cfg).expect("f");
    eprintln!("recovered f = {f:.2} px (true {FOCAL_PX})");
    assert!((f - FOCAL_PX).abs() / FOCAL_PX < 0.02, "f = {f}");
}

#[test]
fn a_tilted_template_is_rejected_as_not_parallel() {
    let img = draw_template(800.0, (0.3, 0.2), 1.06);
    let err = detect_template(&img, &DepthConfig::default(), &ColourConfig::default()).unwrap_err();
    assert!(matches!(err, DepthError::NotParallel { .. }), "{err}");
}

#[test]
fn a_frame_without_the_template_is_a_typed_error() {
    let img = Mat::new_rows_cols_with_default(
        90,
        160,
        opencv::core::CV_8UC3,
        opencv::core::Scalar::all(128.0),
    )
    .expect("mat");
    let err = detect_template(&img, &DepthConfig::default(), &ColourConfig::default()).unwrap_err();
    assert!(matches!(err, DepthError::SquareNotFound("red")), "{err}");
}
