//! GHD never panics and returns typed errors on bad input (COMMON standards;
//! issue: tiny 1x1, huge 8000x8000, grey, all-black, no person).

use opencv::core::{Mat, Scalar, CV_32FC1, CV_8UC1, CV_8UC3, CV_8UC4};
use opencv::prelude::*;
use pursuit_vision::ghd::{Ghd, GhdConfig, GhdError};

fn ghd() -> Ghd {
    match Ghd::new(GhdConfig::default()) {
        Ok(g) => g,
        Err(e) => panic!("the face cascade from opencv-data must be installed: {e}"),
    }
}

fn mat(rows: i32, cols: i32, typ: i32, v: f64) -> Mat {
    match Mat::new_rows_cols_with_default(rows, cols, typ, Scalar::all(v)) {
        Ok(m) => m,
        Err(e) => panic!("cannot allocate test image: {e}"),
    }
}

/// A deterministic noise image: texture but no person.
fn noise(rows: i32, cols: i32) -> Mat {
    let mut m = mat(rows, cols, CV_8UC3, 0.0);
    let mut s: u32 = 12345;
    if let Ok(bytes) = m.data_bytes_mut() {
        for b in bytes.iter_mut() {
            s = s.wrapping_mul(1_103_515_245).wrapping_add(12345);
            *b = (s >> 24) as u8;
        }
    }
    m
}

#[test]
fn odd_images_give_results_not_panics() {
    odd_images_with(&ghd());
}

#[test]
fn odd_images_give_results_not_panics_with_cnn_faces() {
    match Ghd::new(GhdConfig::cut_cnn_pure()) {
        Ok(g) => odd_images_with(&g),
        Err(e) => panic!("the MTCNN models from `make deps` must be installed: {e}"),
    }
}

fn odd_images_with(g: &Ghd) {
    let cases = [
        ("1x1", mat(1, 1, CV_8UC3, 128.0)),
        ("2x2 grey", mat(2, 2, CV_8UC1, 10.0)),
        ("thin 3x2000", mat(3, 2000, CV_8UC3, 200.0)),
        ("tall 2000x5", mat(2000, 5, CV_8UC3, 200.0)),
        ("all black 640x360", mat(360, 640, CV_8UC3, 0.0)),
        ("grey 480x640", mat(640, 480, CV_8UC1, 77.0)),
        ("bgra 100x100", mat(100, 100, CV_8UC4, 255.0)),
        ("noise 360x640", noise(360, 640)),
        ("huge 8000x8000", mat(8000, 8000, CV_8UC3, 30.0)),
    ];
    for (name, img) in cases {
        let d = match g.detect(&img) {
            Ok(d) => d,
            Err(e) => panic!("{name}: {e}"),
        };
        assert!(
            d.working_size.0.max(d.working_size.1) <= 640,
            "{name}: working size {:?}",
            d.working_size
        );
        assert!(d.scale >= 1.0, "{name}");
        for c in &d.candidates {
            assert!(
                c.probability >= 0.3 && c.probability <= 1.0,
                "{name}: p = {}",
                c.probability
            );
        }
        if name.starts_with("all black") || name.starts_with("grey") || name == "1x1" {
            assert!(d.best.is_none(), "{name}: a flat image has no person");
        }
    }
}

#[test]
fn huge_images_are_mapped_back_to_input_pixels() {
    let g = ghd();
    let d = match g.detect(&noise(1280, 2560)) {
        Ok(d) => d,
        Err(e) => panic!("{e}"),
    };
    assert_eq!(d.working_size, (640, 320));
    assert!((d.scale - 4.0).abs() < 1e-9);
}

#[test]
fn unsupported_images_are_typed_errors() {
    let g = ghd();
    assert!(matches!(
        g.detect(&Mat::default()),
        Err(GhdError::InvalidImage(_))
    ));
    assert!(matches!(
        g.detect(&mat(10, 10, CV_32FC1, 0.5)),
        Err(GhdError::InvalidImage(_))
    ));
}

#[test]
fn a_candidates_only_detection_leaves_out_an_unlikely_best() {
    let g = ghd();
    let img = noise(360, 640);
    let (all, only) = match (g.detect(&img), g.detect_candidates(&img)) {
        (Ok(a), Ok(o)) => (a, o),
        (a, o) => panic!("{:?} / {:?}", a.err(), o.err()),
    };
    // Noise has blobs, so hypotheses, but none likely enough to report.
    assert!(
        all.candidates.is_empty(),
        "{} candidates",
        all.candidates.len()
    );
    assert!(
        all.best.is_some(),
        "detect reports the best whatever its probability"
    );
    assert!(only.best.is_none(), "no candidate, so no best");
    assert!(only.candidates.is_empty());
}
