//! The harness reproduces published OTB numbers: the mean IoU of the stored
//! STRUCK boxes against the ground truth is within 0.002 of the stored
//! `overlapScores` for Crossing, Couple and Girl; and the best TTT variant's box follows
//! real footage that grows threefold (data read at run time).

use std::path::PathBuf;

use pursuit_lab::eval::playback::load_frames;
use pursuit_lab::eval::track::{make_tracker, run_ope, score, BoxF, Sequence};

fn shared() -> PathBuf {
    std::env::var_os("PURSUIT_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared")))
}

fn json(path: &std::path::Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap()
}

fn struck_mean_iou(seq: &str) -> (f64, f64) {
    let tracking = shared().join("data/tracking");
    let baselines = tracking.join("baselines");
    let scores = json(&baselines.join("STRUCK/scores_tb100_ALL.json"));
    let k = scores["seqs"]
        .as_array()
        .unwrap()
        .iter()
        .position(|s| s == seq)
        .unwrap();
    let stored = scores["overlapScores"][k].as_f64().unwrap();
    let res = json(&baselines.join(format!("STRUCK/{seq}.json")));
    let pred: Vec<BoxF> = res[0]["res"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| {
            let v: Vec<f64> = b
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect();
            BoxF::from_one_based([v[0], v[1], v[2], v[3]])
        })
        .collect();
    let loaded = Sequence::load(&tracking.join(format!("OTB_{seq}"))).unwrap();
    let start = loaded.start().unwrap();
    assert_eq!(pred.len(), loaded.truth.len() - start);
    (score(&loaded.truth, start, &pred).mean_iou, stored)
}

#[test]
fn struck_mean_iou_matches_the_published_scores() {
    for seq in ["Crossing", "Couple", "Girl"] {
        let (mine, stored) = struck_mean_iou(seq);
        assert!(
            (mine - stored).abs() <= 0.002,
            "{seq}: harness {mine:.4} vs stored {stored:.4}"
        );
    }
}

/// OTB Couple at 640 px, the scene grown threefold over the sequence (`--zoom 3`): the two
/// walkers go from 8 × 21 px to about 31 × 85. Without the flow's scale the box stayed at
/// its first size (size_log_ratio −0.71 from the truth's start, where a box that never
/// changes scores about −0.55; AUC 0.30); with it −0.08 and 0.71 (vision.md §3.5).
#[test]
fn the_best_ttt_variant_follows_a_scene_that_grows_threefold() {
    let dir = shared().join("data/tracking/OTB_Couple");
    let seq = Sequence::load(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    let start = seq.start().unwrap();
    let played = load_frames(&seq, start, Some(640), Some(3.0)).unwrap();
    let init = played.truth[0].unwrap();
    let mut tracker = make_tracker("ttt-adaptive-bgr").unwrap();
    let (pred, _) = run_ope(tracker.as_mut(), &played.frames, init, || ()).unwrap();
    let scored = score(&played.truth, 0, &pred);
    assert!(
        scored.size_log_ratio.abs() < 0.25,
        "the box's side over the truth's, ln: {:.3} (AUC {:.3})",
        scored.size_log_ratio,
        scored.auc
    );
}
