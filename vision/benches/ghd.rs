//! Criterion bench of GHD per stage on a 640×360 frame (vision.md §2,
//! evaluation.md target ≤ 25 ms for the whole pipeline, single thread).
//!
//! The frame is a real pedestrian scene from `video/vtest_every10th`
//! (read at run time from the shared data folder, scaled to 640×360);
//! without the data a synthetic frame is used. Besides criterion's numbers
//! the bench prints the median of `Detection::times` per stage, which also
//! covers the face cascade and the body stage that have no public entry point.
//! `full/NAME` is `Ghd::detect` (a photo's search), `live/NAME` is
//! `Ghd::detect_candidates` (a live frame's, e.g. MTCNN around the heads only).

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use opencv::core::{Mat, Scalar, Size, CV_8UC3};
use opencv::prelude::*;
use opencv::{imgcodecs, imgproc};
use pursuit_vision::ghd::{blobs, gradients, Ghd, GhdConfig, Plane};

fn shared() -> std::path::PathBuf {
    std::env::var_os("PURSUIT_SHARED")
        .map(Into::into)
        .unwrap_or_else(|| concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared").into())
}

fn frame() -> Mat {
    let path = shared().join("data/video/vtest_every10th/0400.jpg");
    let img = imgcodecs::imread(path.to_str().unwrap_or_default(), imgcodecs::IMREAD_COLOR)
        .unwrap_or_default();
    let src = if img.empty() {
        let mut m = Mat::new_rows_cols_with_default(360, 640, CV_8UC3, Scalar::all(90.0))
            .unwrap_or_default();
        imgproc::circle(
            &mut m,
            (320, 120).into(),
            30,
            Scalar::all(220.0),
            -1,
            imgproc::LINE_8,
            0,
        )
        .ok();
        m
    } else {
        img
    };
    let mut out = Mat::default();
    imgproc::resize(
        &src,
        &mut out,
        Size::new(640, 360),
        0.0,
        0.0,
        imgproc::INTER_AREA,
    )
    .ok();
    out
}

fn grey_plane(m: &Mat) -> Plane {
    let mut g = Mat::default();
    imgproc::cvt_color_def(m, &mut g, imgproc::COLOR_BGR2GRAY).ok();
    let data = g
        .data_bytes()
        .map(|b| b.iter().map(|&v| v as f32).collect())
        .unwrap_or_default();
    Plane {
        w: g.cols() as usize,
        h: g.rows() as usize,
        data,
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(0.0)
}

fn bench(c: &mut Criterion) {
    opencv::core::set_num_threads(1).ok();
    let img = frame();
    let grey = grey_plane(&img);
    let g = gradients::gradients(&grey);
    let maps = gradients::scaled_maps(&g);
    let mut group = c.benchmark_group("ghd_640x360");
    group.sample_size(20);
    group.bench_function("gradients+maps", |b| {
        b.iter(|| gradients::scaled_maps(&gradients::gradients(black_box(&grey))))
    });
    group.bench_function("blobs", |b| {
        b.iter(|| blobs::find_blobs(black_box(&maps), &Default::default()))
    });
    for cfg in GhdConfig::variants() {
        let Ok(ghd) = Ghd::new(cfg.clone()) else {
            eprintln!("no face cascade; skipping the full pipeline");
            continue;
        };
        group.bench_function(format!("full/{}", cfg.name), |b| {
            b.iter(|| ghd.detect(black_box(&img)).ok())
        });
        // As the station runs it on live video: candidates only, the frames' face search.
        group.bench_function(format!("live/{}", cfg.name), |b| {
            b.iter(|| ghd.detect_candidates(black_box(&img)).ok())
        });
        let runs: Vec<_> = (0..30)
            .filter_map(|_| ghd.detect(&img).ok())
            .map(|d| d.times)
            .collect();
        let stage =
            |f: fn(&pursuit_vision::ghd::StageTimes) -> f64| median(runs.iter().map(f).collect());
        println!(
            "{} per-stage median ms: prepare {:.2} gradients {:.2} blobs {:.2} faces {:.2} cases {:.2} body {:.2}",
            cfg.name,
            stage(|t| t.prepare_ms),
            stage(|t| t.gradients_ms),
            stage(|t| t.blobs_ms),
            stage(|t| t.faces_ms),
            stage(|t| t.cases_ms),
            stage(|t| t.body_ms)
        );
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
