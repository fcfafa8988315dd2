//! H.264 codec against the real AR.Drone 2.0 captures (shared/data/ardrone)
//! and an encode → PaVE → decode round trip.

use opencv::core::{Mat, Scalar, CV_8UC3};
use opencv::prelude::*;
use pursuit_drone::protocol::pave::{Deframer, PaveFrame};
use pursuit_drone::video::{nal_units, H264Decoder, H264Encoder, NalType};

mod data_support;

/// The PaVE frames of a real capture in the shared data (panics saying how to get it).
fn capture(name: &str) -> Vec<PaveFrame> {
    let path = data_support::shared_data(&format!("ardrone/{name}"));
    let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut d = Deframer::default();
    d.push(&bytes);
    d.frames().map(|f| f.expect("clean capture")).collect()
}

#[test]
fn decodes_the_64_byte_capture_from_its_first_idr() {
    let frames = capture("video_pave64.bin");
    assert_eq!(frames.len(), 20);
    let mut dec = H264Decoder::new().unwrap();
    let mut shown = Vec::new();
    for f in &frames {
        if let Ok(Some(bgr)) = dec.decode(&f.payload) {
            assert_eq!((bgr.cols(), bgr.rows()), (640, 360));
            shown.push(f.header.frame_number);
        }
    }
    // The first three P frames come before any IDR and must be dropped.
    assert_eq!(dec.dropped(), 3);
    assert_eq!(shown.first(), Some(&17565));
    assert_eq!(shown.len(), 17);
}

#[test]
fn decodes_the_68_byte_capture() {
    let frames = capture("video_pave68.bin");
    let mut dec = H264Decoder::new().unwrap();
    let n = frames
        .iter()
        .filter(|f| matches!(dec.decode(&f.payload), Ok(Some(_))))
        .count();
    assert_eq!(n, 5);
}

fn test_frame(k: i32) -> Mat {
    let mut m =
        Mat::new_rows_cols_with_default(360, 640, CV_8UC3, Scalar::new(30.0, 90.0, 200.0, 0.0))
            .unwrap();
    let r = opencv::core::Rect::new(40 + 8 * k, 100, 120, 160);
    opencv::imgproc::rectangle(
        &mut m,
        r,
        Scalar::new(250.0, 250.0, 250.0, 0.0),
        -1,
        opencv::imgproc::LINE_8,
        0,
    )
    .unwrap();
    m
}

#[test]
fn encoder_round_trip_idr_every_15_and_on_demand() {
    let mut enc = H264Encoder::new(640, 360, 1_500_000, 15).unwrap();
    let mut dec = H264Decoder::new().unwrap();
    let mut idr_at = Vec::new();
    for k in 0..40 {
        if k == 20 {
            enc.request_idr();
        }
        let e = enc.encode_bgr(&test_frame(k)).unwrap();
        let types: Vec<_> = nal_units(&e.annexb).iter().map(|u| u.0).collect();
        if e.is_idr {
            idr_at.push(k);
            assert_eq!(&types[..2], &[NalType::Sps, NalType::Pps]);
            assert!(e.sps_len > 4 && e.pps_len > 4);
        }
        let bgr = dec.decode(&e.annexb).unwrap().expect("every frame decodes");
        assert_eq!((bgr.cols(), bgr.rows()), (640, 360));
        // The white box is where it was drawn, the background is not white.
        let inside = *bgr.at_2d::<opencv::core::Vec3b>(180, 100 + 8 * k).unwrap();
        let outside = *bgr.at_2d::<opencv::core::Vec3b>(20, 600).unwrap();
        assert!(inside.0.iter().all(|&c| c > 200), "frame {k}: {inside:?}");
        assert!(
            outside.0[0] < 80 && outside.0[2] > 150,
            "frame {k}: {outside:?}"
        );
    }
    assert_eq!(idr_at, vec![0, 15, 20, 35]);
}

#[test]
fn wrong_frame_size_is_an_error() {
    let mut enc = H264Encoder::new(640, 360, 1_000_000, 15).unwrap();
    let small = Mat::new_rows_cols_with_default(10, 10, CV_8UC3, Scalar::all(0.0)).unwrap();
    assert!(enc.encode_bgr(&small).is_err());
    assert!(H264Encoder::new(641, 360, 1_000_000, 15).is_err());
}
