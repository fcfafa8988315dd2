//! AMT checks (vision.md §1.2): space selection on constructed shadowed / illuminated images and
//! limits against hand-computed values.

use super::*;
use opencv::core::{Vec3b, CV_8UC3};

/// A one-row BGR image of the given RGB pixels.
fn image_of(rgb: &[[u8; 3]]) -> Mat {
    let mut img = Mat::new_rows_cols_with_default(1, rgb.len() as i32, CV_8UC3, Scalar::all(0.0))
        .expect("mat");
    for (px, c) in img.at_row_mut::<Vec3b>(0).expect("row").iter_mut().zip(rgb) {
        *px = Vec3b::from([c[2], c[1], c[0]]);
    }
    img
}

fn mask_row(m: &Mat) -> Vec<u8> {
    m.at_row::<u8>(0).expect("row").to_vec()
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9
}

#[test]
fn limits_and_selection_match_hand_computed_values() {
    // Red 0.6 (I = 0.2, the only foreground pixel), blue (I = 1/3), greys 0.2 and 0.8.
    let img = image_of(&[[153, 0, 0], [0, 0, 255], [51, 51, 51], [204, 204, 204]]);
    let cfg = ColourConfig::default();
    let a = analyse(&img, 0.0, &cfg).expect("analyse");
    assert_eq!(
        (a.foreground.count, a.background.count, a.whole.count),
        (1, 3, 4)
    );
    assert!(close(a.foreground.mean, 0.2) && close(a.foreground.std, 0.0));
    // Background I = {1/3, 0.2, 0.8}: mean 4/9, σ = √(0.791111/3 − (4/9)²).
    assert!(close(a.background.mean, 4.0 / 9.0));
    assert!((a.background.std - 0.257_240_820_062).abs() < 1e-9);
    // Whole I = {0.2, 1/3, 0.2, 0.8}: mean 0.383333, σ 0.246644.
    assert!((a.whole.mean - 0.383_333_333_333).abs() < 1e-9);
    assert!((a.whole.std - 0.246_644_143_116).abs() < 1e-9);
    // Two chromatic pixels in two hue bins: 1 bit.
    assert!(close(a.hue_entropy, 1.0));

    let lim = limits(&a, 0.0, &cfg);
    // (1 − (1 / log₂ 360) · √(1/4)) · 30° = 28.2336°.
    assert!((lim.hue_half_width - 28.233_601_096).abs() < 1e-6);
    // mid = (0.2 + 4/9)/2 = 0.322222: B₁ = max(0.01, min(0.322222 − 0.246644, 0.246644)).
    assert!((lim.brightness[0] - 0.075_578_079_106).abs() < 1e-9);
    // B₂ = min(0.99, max(0.322222 + 0.246644, 1 − 0.246644)) = 0.753356.
    assert!((lim.brightness[1] - 0.753_355_856_884).abs() < 1e-9);
    assert_eq!(lim.purity, [lim.brightness[0], 1.0]);

    // σ⁺ = 0 < σ⁻ → V; min(huge, 1.7277) < min(huge, 2.1597) → C: HCV.
    assert_eq!(select_space(&a), ClassicSpace::Hcv);
    let r = amt(&img, 0.0, Selection::Adaptive, &cfg).expect("amt");
    assert_eq!(r.space, Space::Classic(ClassicSpace::Hcv));
    assert_eq!(mask_row(&r.mask), vec![255, 0, 0, 0]);
}

/// `n` copies of each listed colour.
fn repeat(colours: &[[u8; 3]], n: usize) -> Vec<[u8; 3]> {
    colours
        .iter()
        .flat_map(|c| std::iter::repeat_n(*c, n))
        .collect()
}

#[test]
fn selection_picks_lightness_or_value_and_saturation_or_chroma_as_specified() {
    let cfg = ColourConfig::default();
    // (foreground, background, expected): varied vs uniform intensity decides L/V; a dark
    // image (shadow) gives C, a bright one (illumination) gives S.
    let cases = [
        // Shadow: dark reds of two intensities on a uniform dark grey.
        (
            vec![[50, 0, 0], [100, 0, 0]],
            vec![[25, 25, 25]],
            ClassicSpace::Hcl,
        ),
        // Illumination: a uniform light red on two light greys.
        (
            vec![[255, 150, 150]],
            vec![[180, 180, 180], [230, 230, 230]],
            ClassicSpace::Hsv,
        ),
        // Bright and varied foreground on a uniform light grey.
        (
            vec![[255, 120, 120], [255, 200, 200]],
            vec![[220, 220, 220]],
            ClassicSpace::Hsl,
        ),
        // Dark uniform foreground on varied dark greys.
        (
            vec![[80, 5, 5]],
            vec![[10, 10, 10], [60, 60, 60]],
            ClassicSpace::Hcv,
        ),
    ];
    for (fg, bg, expected) in cases {
        let mut px = repeat(&fg, 20);
        px.extend(repeat(&bg, 60));
        let a = analyse(&image_of(&px), 0.0, &cfg).expect("analyse");
        assert_eq!(a.foreground.count, 20 * fg.len());
        assert_eq!(select_space(&a), expected, "{fg:?} on {bg:?}: {a:?}");
    }
}

#[test]
fn illuminated_red_is_found_and_greys_are_not() {
    let cfg = ColourConfig::default();
    let mut px = repeat(&[[220, 130, 130]], 20);
    px.extend(repeat(
        &[[180, 180, 180], [230, 230, 230], [120, 120, 255]],
        20,
    ));
    let r = amt(&image_of(&px), 0.0, Selection::Adaptive, &cfg).expect("amt");
    let m = mask_row(&r.mask);
    assert!(m[..20].iter().all(|&v| v == 255), "{r:?}");
    assert!(m[20..].iter().all(|&v| v == 0), "{r:?}");
}

#[test]
fn empty_foreground_gives_an_empty_mask_and_degenerate_images_do_not_fail() {
    let cfg = ColourConfig::default();
    let greys = image_of(&[[10, 10, 10], [200, 200, 200], [0, 0, 255]]);
    let r = amt(&greys, 0.0, Selection::Adaptive, &cfg).expect("amt");
    assert_eq!(r.analysis.foreground.count, 0);
    assert_eq!(mask_row(&r.mask), vec![0, 0, 0]);
    // All pixels foreground and identical: σ = 0 everywhere, no NaN.
    let reds = image_of(&[[150, 20, 20]; 5]);
    let r = amt(&reds, 0.0, Selection::Adaptive, &cfg).expect("amt");
    assert!(r.limits.brightness.iter().all(|b| b.is_finite()));
    assert!(r.limits.hue_half_width.is_finite());
}

#[test]
fn roi_hue_is_the_circular_mean_and_bad_rois_are_errors() {
    let cfg = ColourConfig::default();
    // Hues 350° and 10° average to 0°, not 180°; the grey has no hue and is ignored.
    let img = image_of(&[[255, 0, 42], [255, 42, 0], [128, 128, 128], [0, 255, 0]]);
    let h = roi_hue(&img, Rect::new(0, 0, 3, 1), &cfg).expect("hue");
    assert!(hue_distance(h, 0.0) < 1e-6, "{h}");
    assert!(matches!(
        roi_hue(&img, Rect::new(2, 0, 3, 1), &cfg),
        Err(ColourError::BadRoi { .. })
    ));
    assert!(matches!(
        roi_hue(&img, Rect::new(2, 0, 1, 1), &cfg),
        Err(ColourError::NoHue(_))
    ));
    assert!(matches!(
        roi_hue(&img, Rect::new(0, 0, 0, 1), &cfg),
        Err(ColourError::BadRoi { .. })
    ));
    // x + width past i32::MAX is outside the image, not an overflow.
    assert!(matches!(
        roi_hue(&img, Rect::new(1, 0, i32::MAX, 1), &cfg),
        Err(ColourError::BadRoi { .. })
    ));
}

#[test]
fn plain_hue_filter_counts_greys_as_red() {
    let cfg = ColourConfig::default();
    let img = image_of(&[[200, 30, 30], [128, 128, 128], [30, 200, 30]]);
    assert_eq!(
        mask_row(&hue_filter(&img, 0.0, &cfg).expect("hue")),
        vec![255, 255, 0]
    );
}
