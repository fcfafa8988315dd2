//! Criterion benchmark of one TTT update on a 640×360 frame (evaluation.md:
//! TTT speed), for the faithful variants and the default, OpenCV single-threaded.

use criterion::{criterion_group, criterion_main, Criterion};
use opencv::core::{Mat, Rect, Size};
use opencv::imgproc;
use opencv::prelude::*;
use pursuit_vision::tracker::Tracker;
use pursuit_vision::ttt::{variants, Ttt, TttConfig};

fn texture(cols: i32, rows: i32) -> Mat {
    let mut s = 99u64;
    let mut data = Vec::with_capacity((cols * rows * 3) as usize);
    for _ in 0..cols * rows * 3 {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        data.push((s >> 56) as u8);
    }
    let flat = Mat::new_rows_cols_with_data(rows, cols * 3, &data)
        .unwrap()
        .try_clone()
        .unwrap();
    let m = flat.reshape(3, rows).unwrap().try_clone().unwrap();
    let mut out = Mat::default();
    imgproc::gaussian_blur_def(&m, &mut out, Size::new(7, 7), 2.0).unwrap();
    out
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
    let mut configs = variants::all();
    configs.push(("default", TttConfig::default()));
    for (name, cfg) in configs {
        let mut ttt = Ttt::new(name, cfg).unwrap();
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
