//! Render and encode timing, printed only (never asserted): `cargo test --release -p
//! pursuit-drone --test world_perf -- --ignored --nocapture`. One OpenCV thread, as on the
//! drone loop; the encoder is the simulator's own (openh264, drone bitrate).

use opencv::core::Mat;
use pursuit_drone::sim::world::scenario::{PersonSpec, Role, Waypoint};
use pursuit_drone::sim::world::{Scenario, World};
use pursuit_drone::video::{EncoderConfig, H264Encoder};
use std::time::Instant;

mod world_support;
use world_support::persons_dir;

/// Per-frame ms of: render, render + truth, render + truth + H.264 encode.
fn ms_per_frame(people: usize) -> (f64, f64, f64) {
    let mut s = Scenario::default_scene();
    s.people.truncate(1);
    for i in 1..people {
        let y = -3.0 + i as f64 * 1.5;
        let mut p = PersonSpec::walking(
            &format!("p{i}"),
            Role::Distractor,
            vec![Waypoint::at(8.0 + i as f64, y), Waypoint::at(8.0, -y)],
        );
        p.photo = Some(format!("{:04}", 10 + i));
        p.loop_path = true;
        s.people.push(p);
    }
    let dir = persons_dir();
    let mut w = World::new(&s, Some(dir.as_path())).unwrap();
    let pose = s.hover_pose();
    let mut out = Mat::default();
    let n = 300;
    let t0 = Instant::now();
    for i in 0..n {
        w.render_front(f64::from(i) / 30.0, &pose, &mut out)
            .unwrap();
    }
    let render = t0.elapsed().as_secs_f64() * 1000.0 / f64::from(n);
    let t0 = Instant::now();
    for i in 0..n {
        let t = f64::from(i) / 30.0;
        w.render_front(t, &pose, &mut out).unwrap();
        std::hint::black_box(w.truth(t, &pose));
    }
    let with_truth = t0.elapsed().as_secs_f64() * 1000.0 / f64::from(n);
    let mut enc = H264Encoder::drone(&EncoderConfig::default()).unwrap();
    let t0 = Instant::now();
    for i in 0..n {
        let t = f64::from(i) / 30.0;
        w.render_front(t, &pose, &mut out).unwrap();
        std::hint::black_box(w.truth(t, &pose));
        std::hint::black_box(enc.encode_bgr(&out).unwrap());
    }
    let with_encode = t0.elapsed().as_secs_f64() * 1000.0 / f64::from(n);
    (render, with_truth, with_encode)
}

#[test]
#[ignore = "timing report, run on demand in release"]
fn render_timing() {
    opencv::core::set_num_threads(1).unwrap();
    for people in [1, 5] {
        let (r, t, e) = ms_per_frame(people);
        println!(
            "{{\"people\": {people}, \"render_ms\": {r:.2}, \"render_plus_truth_ms\": {t:.2}, \"render_truth_encode_ms\": {e:.2}, \"fps\": {:.1}}}",
            1000.0 / e
        );
    }
}
