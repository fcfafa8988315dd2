//! `pursuit track --boxes` writes one CSV row a frame, the tracked box beside the truth's,
//! on a drawn sequence: a textured square gliding over a grey frame, hidden on one frame;
//! with `--zoom` the truth shrinks with the scene.

use std::path::{Path, PathBuf};
use std::process::Command;

use opencv::core::{Mat, Rect, Scalar, CV_8UC3};
use opencv::{imgcodecs, imgproc};

/// Frames of the drawn sequence, and the one whose truth marks the target hidden.
const FRAMES: i32 = 8;
const HIDDEN: i32 = 5;

/// The target's box on frame `k`: 40 px square, moving 4 px right a frame.
fn target(k: i32) -> Rect {
    Rect::new(60 + 4 * k, 50, 40, 40)
}

fn frame(k: i32) -> Mat {
    let mut m = Mat::new_rows_cols_with_default(160, 240, CV_8UC3, Scalar::all(120.0)).unwrap();
    let t = target(k);
    imgproc::rectangle(
        &mut m,
        t,
        Scalar::new(30.0, 60.0, 220.0, 0.0),
        -1,
        imgproc::LINE_8,
        0,
    )
    .unwrap();
    let inner = Rect::new(t.x + 10, t.y + 8, 20, 12);
    imgproc::rectangle(
        &mut m,
        inner,
        Scalar::new(240.0, 220.0, 40.0, 0.0),
        -1,
        imgproc::LINE_8,
        0,
    )
    .unwrap();
    m
}

/// Write the sequence: `img/NNNN.png` and `groundtruth_rect.txt` (1-based `x,y,w,h`).
fn write_sequence(dir: &Path) {
    std::fs::create_dir_all(dir.join("img")).unwrap();
    let mut gt = String::new();
    for k in 0..FRAMES {
        let path = dir.join(format!("img/{k:04}.png"));
        assert!(imgcodecs::imwrite_def(path.to_str().unwrap(), &frame(k)).unwrap());
        let t = target(k);
        if k == HIDDEN {
            gt.push_str("NaN,NaN,NaN,NaN\n");
        } else {
            gt.push_str(&format!(
                "{},{},{},{}\n",
                t.x + 1,
                t.y + 1,
                t.width,
                t.height
            ));
        }
    }
    std::fs::write(dir.join("groundtruth_rect.txt"), gt).unwrap();
}

fn track(seq: &Path, video: &Path, csv: &Path) -> std::process::Output {
    track_with(seq, video, csv, &[])
}

fn track_with(seq: &Path, video: &Path, csv: &Path, extra: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_pursuit"))
        .args(["track", "--tracker", "ttt-adaptive-bgr", "--out"])
        .arg(video)
        .arg("--boxes")
        .arg(csv)
        .args(extra)
        .arg(seq)
        .output()
        .expect("run pursuit track")
}

/// A temporary folder holding the drawn sequence, and the sequence's folder.
fn drawn_sequence() -> (tempfile::TempDir, PathBuf) {
    let tmp = tempfile::tempdir().unwrap();
    let seq = tmp.path().join("drawn");
    write_sequence(&seq);
    (tmp, seq)
}

fn assert_succeeded(out: &std::process::Output) {
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn a_zoomed_run_shrinks_the_truth_with_the_scene_and_a_bad_zoom_is_refused() {
    let (tmp, seq) = drawn_sequence();
    let (video, csv) = (tmp.path().join("out.avi"), tmp.path().join("boxes.csv"));
    let out = track_with(&seq, &video, &csv, &["--zoom", "0.5"]);
    assert_succeeded(&out);
    let text = std::fs::read_to_string(&csv).unwrap();
    let side = |k: usize| -> f64 {
        let row: Vec<&str> = text.lines().nth(1 + k).unwrap().split(',').collect();
        row[10].parse().unwrap()
    };
    // Geometric steps from the full 40 px square to half of it on the last frame.
    let last = FRAMES as usize - 1;
    assert_eq!(side(0), 40.0);
    assert!((side(last) - 20.0).abs() < 0.5, "{text}");
    assert!(side(3) < side(2) && side(2) < side(1), "{text}");

    let refused = tmp.path().join("refused.avi");
    let out = track_with(&seq, &refused, &csv, &["--zoom", "20"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("zoom must be in [0.1, 10], got 20"), "{err}");
    assert!(!refused.exists());
}

#[test]
fn a_boxes_file_that_cannot_be_created_is_an_error_and_writes_no_video() {
    let (tmp, seq) = drawn_sequence();
    let video = tmp.path().join("out.avi");
    let out = track(&seq, &video, &tmp.path().join("missing/boxes.csv"));
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("cannot create") && err.contains("boxes.csv"),
        "{err}"
    );
    assert!(!video.exists());
}

#[test]
fn boxes_csv_has_a_row_a_frame_with_the_truth_and_its_iou() {
    let (tmp, seq) = drawn_sequence();
    let (video, csv) = (tmp.path().join("out.avi"), tmp.path().join("boxes.csv"));
    let out = track(&seq, &video, &csv);
    assert_succeeded(&out);
    assert!(std::fs::metadata(&video).unwrap().len() > 0);
    let text = std::fs::read_to_string(&csv).unwrap();
    let rows: Vec<Vec<&str>> = text.lines().map(|l| l.split(',').collect()).collect();
    assert_eq!(
        rows[0].join(","),
        "frame,x,y,w,h,found,confidence,tier,gt_x,gt_y,gt_w,gt_h,iou"
    );
    assert_eq!(rows.len(), 1 + FRAMES as usize, "{text}");
    for (k, row) in rows[1..].iter().enumerate() {
        assert_eq!(row.len(), 13, "row {k}: {row:?}");
        assert_eq!(row[0], k.to_string());
        if k as i32 == HIDDEN {
            assert!(row[8..].iter().all(|c| c.is_empty()), "row {k}: {row:?}");
            continue;
        }
        let t = target(k as i32);
        let gt: Vec<f64> = row[8..12].iter().map(|c| c.parse().unwrap()).collect();
        assert_eq!(gt, [t.x, t.y, t.width, t.height].map(f64::from), "row {k}");
        let iou: f64 = row[12].parse().unwrap();
        assert!(
            iou > 0.7,
            "row {k}: the square is easy to follow, IoU {iou}"
        );
    }
    // The start row is the truth itself, reported found by tier 1.
    assert_eq!(
        rows[1][1..8],
        ["60", "50", "40", "40", "true", "1.0000", "1"]
    );
}
