//! The harness reproduces published OTB numbers: the mean IoU of the stored
//! STRUCK boxes against the ground truth is within 0.002 of the stored
//! `overlapScores` for Crossing, Couple and Girl (data read at run time).

use std::path::PathBuf;

use pursuit_lab::eval::track::{score, BoxF, Sequence};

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
