//! HPB checks required by vision.md §1.3: identity, ranges, geometry, known values.

use super::*;
use opencv::prelude::*;

/// The dense 33³ grid plus the cube's corners, its 12 edges and the grey axis, finely sampled.
fn cube_points() -> Vec<Rgb> {
    let n = 33;
    let mut pts = Vec::new();
    for i in 0..n * n * n {
        let c = |k: usize| k as f64 / (n - 1) as f64;
        pts.push([c(i % n), c(i / n % n), c(i / n / n)]);
    }
    let fine = 1000;
    for s in 0..=fine {
        let t = s as f64 / fine as f64;
        pts.push([t, t, t]);
        for a in [0.0, 1.0] {
            for b in [0.0, 1.0] {
                pts.extend([[t, a, b], [a, t, b], [a, b, t]]);
            }
        }
    }
    pts
}

/// Points on the cube's surface (every face, finely), without black and white.
fn surface_points() -> Vec<Rgb> {
    let n = 41;
    let mut pts = Vec::new();
    for i in 0..n * n {
        let (s, t) = (
            (i % n) as f64 / (n - 1) as f64,
            (i / n) as f64 / (n - 1) as f64,
        );
        for f in [0.0, 1.0] {
            pts.extend([[f, s, t], [s, f, t], [s, t, f]]);
        }
    }
    pts.retain(|p| p != &[0.0; 3] && p != &[1.0; 3]);
    pts
}

#[test]
fn round_trip_is_the_identity_within_1e6_and_channels_stay_in_range() {
    let pts = cube_points();
    for v in HpbVariant::ALL {
        let mut worst = 0.0_f64;
        for &rgb in &pts {
            let ch = v.forward(rgb);
            assert!((0.0..360.0).contains(&ch.hue), "{v:?} {rgb:?} {ch:?}");
            assert!((0.0..=1.0).contains(&ch.purity), "{v:?} {rgb:?} {ch:?}");
            assert!((0.0..=1.0).contains(&ch.brightness), "{v:?} {rgb:?} {ch:?}");
            let back = v.inverse(ch);
            for k in 0..3 {
                worst = worst.max((back[k] - rgb[k]).abs());
            }
        }
        assert!(worst <= 1e-6, "{v:?} worst round-trip error {worst}");
    }
}

#[test]
fn every_shape_has_its_geometric_property_on_the_cube_surface() {
    for v in HpbVariant::ALL {
        for &rgb in &surface_points() {
            let ch = v.forward(rgb);
            let z = ch.brightness * SQRT3;
            let err = match v.shape() {
                // Sphere: distance √3/2 from the cube centre (0, 0, √3/2).
                Shape::Sphere => {
                    let rho = ch.purity * SQRT3 / 2.0;
                    (rho * rho + (z - SQRT3 / 2.0).powi(2)).sqrt() - SQRT3 / 2.0
                }
                // Hemisphere: distance √3 from black.
                Shape::Hemisphere => {
                    let rho = ch.purity * SQRT3;
                    (rho * rho + z * z).sqrt() - SQRT3
                }
                // Cylinder: maximal purity 1 at every brightness.
                Shape::Cylinder => ch.purity - 1.0,
            };
            assert!(err.abs() < 1e-9, "{v:?} {rgb:?} {ch:?} off by {err}");
        }
    }
}

#[test]
fn type_two_preserves_brightness_as_intensity() {
    for v in [
        HpbVariant::Sphere2,
        HpbVariant::Hemisphere2,
        HpbVariant::Cylinder2,
    ] {
        for &rgb in cube_points().iter().step_by(7) {
            let i = (rgb[0] + rgb[1] + rgb[2]) / 3.0;
            assert!(
                (v.forward(rgb).brightness - i).abs() < 1e-12,
                "{v:?} {rgb:?}"
            );
        }
    }
}

#[test]
fn known_values_of_pure_colours_grey_black_and_white() {
    // Primaries are cube corners at B = 1/3: P = 2√(B(1−B)) = 2√2/3 on the sphere,
    // √(1 − B²) = 2√2/3 on the hemisphere, 1 on the cylinder; hues 0, 120, 240.
    let p_round = 2.0 * 2f64.sqrt() / 3.0;
    for v in HpbVariant::ALL {
        let p = if matches!(v.shape(), Shape::Cylinder) {
            1.0
        } else {
            p_round
        };
        for (rgb, hue) in [
            ([1.0, 0.0, 0.0], 0.0),
            ([0.0, 1.0, 0.0], 120.0),
            ([0.0, 0.0, 1.0], 240.0),
        ] {
            let ch = v.forward(rgb);
            assert!((ch.hue - hue).abs() < 1e-9, "{v:?} {rgb:?} {ch:?}");
            assert!((ch.purity - p).abs() < 1e-9, "{v:?} {rgb:?} {ch:?}");
            assert!(
                (ch.brightness - 1.0 / 3.0).abs() < 1e-9,
                "{v:?} {rgb:?} {ch:?}"
            );
        }
        for (rgb, b) in [([0.5; 3], 0.5), ([0.0; 3], 0.0), ([1.0; 3], 1.0)] {
            let ch = v.forward(rgb);
            assert_eq!((ch.hue, ch.purity), (0.0, 0.0), "{v:?} {rgb:?}");
            assert!((ch.brightness - b).abs() < 1e-12, "{v:?} {rgb:?}");
        }
    }
}

#[test]
fn whole_image_round_trip_recovers_every_8bit_pixel() {
    use opencv::core::{Scalar, Vec3b};
    let mut img = Mat::new_rows_cols_with_default(32, 64, CV_8UC3, Scalar::all(0.0)).expect("mat");
    for r in 0..32 {
        for (k, px) in img
            .at_row_mut::<Vec3b>(r)
            .expect("row")
            .iter_mut()
            .enumerate()
        {
            *px = Vec3b::from([
                (k * 4) as u8,
                (r * 8) as u8,
                ((k * 7 + r as usize * 13) % 256) as u8,
            ]);
        }
    }
    for v in HpbVariant::ALL {
        let hpb = to_hpb_image(&img, v).expect("forward");
        let back = from_hpb_image(&hpb, v).expect("inverse");
        for r in 0..32 {
            let a = img.at_row::<Vec3b>(r).expect("row");
            let b = back.at_row::<Vec3b>(r).expect("row");
            assert_eq!(a, b, "{v:?} row {r}");
        }
    }
}

#[test]
fn wrong_input_types_are_typed_errors() {
    let grey = Mat::new_rows_cols_with_default(
        4,
        4,
        opencv::core::CV_8UC1,
        opencv::core::Scalar::all(0.0),
    )
    .expect("mat");
    assert!(matches!(
        to_hpb_image(&grey, HpbVariant::Sphere1),
        Err(ColourError::WrongType { .. })
    ));
    assert!(matches!(
        from_hpb_image(&Mat::default(), HpbVariant::Sphere1),
        Err(ColourError::EmptyImage)
    ));
}
