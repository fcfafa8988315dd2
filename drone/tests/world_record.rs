//! `record_sequence` writes the tracking-data layout (issue 4 item 6, evaluation.md).

mod world_support;

use pursuit_drone::sim::world::{record_sequence, RecordOptions, Scenario, World, GT_CONVENTION};
use world_support::temp_path;

#[test]
fn recorder_writes_a_valid_sequence() {
    let s = Scenario::default_scene();
    let mut world = World::new(&s, None).unwrap();
    let dir = temp_path("rec");
    let opts = RecordOptions {
        frames: 12,
        ..RecordOptions::default()
    };
    let mut calls = 0;
    let meta = record_sequence(&mut world, &dir, &opts, |_| calls += 1).unwrap();
    assert_eq!(calls, 12);
    let mut imgs: Vec<String> = std::fs::read_dir(dir.join("img"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    imgs.sort();
    assert_eq!(imgs.len(), 12);
    assert_eq!(imgs[0], "0001.jpg");
    assert_eq!(imgs[11], "0012.jpg");
    let gt = std::fs::read_to_string(dir.join("groundtruth_rect.txt")).unwrap();
    let lines: Vec<&str> = gt.lines().collect();
    assert_eq!(lines.len(), 12);
    for l in &lines {
        let v: Vec<f64> = l.split(',').map(|x| x.parse::<f64>().unwrap()).collect();
        assert_eq!(v.len(), 4);
        // The default target walks in view: every box is real and inside the frame (1-based).
        assert!(
            v[0] >= 1.0 && v[1] >= 1.0 && v[0] + v[2] - 1.0 <= 640.0 && v[1] + v[3] - 1.0 <= 360.0,
            "{l}"
        );
    }
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("meta.json")).unwrap()).unwrap();
    assert_eq!(m["frames"], 12);
    assert_eq!(m["width"], 640);
    assert_eq!(m["height"], 360);
    assert_eq!(m["first_frame_file"], "0001.jpg");
    assert_eq!(m["drone_view"], true);
    assert_eq!(m["gt_convention"], GT_CONVENTION);
    assert_eq!(m["scenario"], "default");
    assert_eq!(m["seed"], s.seed);
    assert_eq!(m["name"], meta.name.as_str());
    let truth = std::fs::read_to_string(dir.join("truth.jsonl")).unwrap();
    assert_eq!(truth.lines().count(), 12);
    let img = opencv::imgcodecs::imread(dir.join("img/0005.jpg"), opencv::imgcodecs::IMREAD_COLOR)
        .unwrap();
    assert_eq!(opencv::prelude::MatTraitConst::cols(&img), 640);
    // Never overwrites an existing recording.
    let again = record_sequence(&mut world, &dir, &opts, |_| {});
    assert!(again.is_err());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn invisible_target_gives_nan_rows() {
    let mut s = Scenario::default_scene();
    // Look south, away from everyone.
    s.drone.yaw_deg = 180.0;
    let mut world = World::new(&s, None).unwrap();
    let dir = temp_path("nan");
    let meta = record_sequence(
        &mut world,
        &dir,
        &RecordOptions {
            frames: 3,
            ..RecordOptions::default()
        },
        |_| {},
    )
    .unwrap();
    assert_eq!(meta.nan_rows, 3);
    let gt = std::fs::read_to_string(dir.join("groundtruth_rect.txt")).unwrap();
    assert!(gt.lines().all(|l| l == "NaN,NaN,NaN,NaN"));
    std::fs::remove_dir_all(&dir).unwrap();
}
