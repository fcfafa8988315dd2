//! Colour-method speed: CCE, AMT and every HPB conversion on a 640×360 frame,
//! OpenCV single-threaded. The frame is a deterministic colourful pattern (no data needed).

use criterion::{criterion_group, criterion_main, Criterion};
use opencv::core::{Mat, Scalar, Vec3b, CV_8UC3};
use opencv::prelude::*;
use pursuit_vision::colour::hpb::{from_hpb_image, to_hpb_image};
use pursuit_vision::colour::{amt, cce, ColourConfig, HpbVariant, Selection};

fn frame() -> Mat {
    let mut img =
        Mat::new_rows_cols_with_default(360, 640, CV_8UC3, Scalar::all(0.0)).expect("mat");
    for y in 0..360 {
        for (x, px) in img
            .at_row_mut::<Vec3b>(y)
            .expect("row")
            .iter_mut()
            .enumerate()
        {
            let (x, y) = (x as u32, y as u32);
            *px = Vec3b::from([
                ((x * 3 + y) % 256) as u8,
                ((x * y / 7 + 40) % 256) as u8,
                ((y * 5 + x / 3) % 256) as u8,
            ]);
        }
    }
    img
}

fn bench(c: &mut Criterion) {
    opencv::core::set_num_threads(1).expect("threads");
    let img = frame();
    let cfg = ColourConfig::default();
    c.bench_function("cce 640x360", |b| {
        b.iter(|| cce::enhance(&img, &cfg).expect("cce"))
    });
    c.bench_function("amt 640x360", |b| {
        b.iter(|| amt(&img, 0.0, Selection::Adaptive, &cfg).expect("amt"))
    });
    for v in HpbVariant::ALL {
        c.bench_function(&format!("{} forward 640x360", v.name()), |b| {
            b.iter(|| to_hpb_image(&img, v).expect("hpb"))
        });
        let hpb = to_hpb_image(&img, v).expect("hpb");
        c.bench_function(&format!("{} inverse 640x360", v.name()), |b| {
            b.iter(|| from_hpb_image(&hpb, v).expect("inverse"))
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
