//! Criterion benchmark of one TTT update on a 640×360 frame (evaluation.md:
//! TTT speed), for every named variant, OpenCV single-threaded.

use criterion::{criterion_group, criterion_main, Criterion};
use opencv::core::{Mat, Rect};
use opencv::prelude::*;
use pursuit_vision::ttt::variants;

fn texture(cols: i32, rows: i32) -> Mat {
    pursuit_vision::ttt::synthetic::texture(cols, rows, 99, 7, 2.0).unwrap()
}

fn bench(c: &mut Criterion) {
    opencv::core::set_num_threads(1).unwrap();
    let scene = texture(700, 420);
    let frames: Vec<Mat> = (0..8)
        .map(|k| {
            Mat::roi(&scene, Rect::new(20 + k * 3, 20 + k, 640, 360))
                .unwrap()
                .try_clone()
                .unwrap()
        })
        .collect();
    for (name, variant) in variants::all() {
        let mut ttt = variant.build(name).unwrap();
        ttt.init(&frames[0], Rect::new(300, 140, 40, 90)).unwrap();
        let mut k = 0;
        c.bench_function(&format!("ttt_update_640x360/{name}"), |b| {
            b.iter(|| {
                k = (k + 1) % frames.len();
                ttt.update(&frames[k]).unwrap()
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
