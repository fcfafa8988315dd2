//! `pursuit sim` through the binary (issue 4 items 5 and 6, evaluation.md):
//! `--record` writes a valid tracking sequence that `pursuit eval track` reads, and
//! `--truth-port` serves JSON lines whose frame numbers increase. Loopback only.

use serde_json::Value;
use std::io::{BufRead, BufReader};
use std::net::TcpStream;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::Duration;

fn pursuit() -> Command {
    Command::new(env!("CARGO_BIN_EXE_pursuit"))
}

fn lines(path: &Path) -> usize {
    std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .lines()
        .count()
}

fn run_json(cmd: &mut Command) -> Value {
    let out = cmd.output().expect("run pursuit");
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is JSON")
}

#[test]
fn record_writes_a_sequence_that_eval_track_reads() {
    let tmp = tempfile::tempdir().unwrap();
    let seq = tmp.path().join("sim_default");
    let meta = run_json(
        pursuit()
            .args(["sim", "--record"])
            .arg(&seq)
            .args(["--frames", "12"]),
    );
    assert_eq!(meta["frames"], 12);
    let on_disk: Value =
        serde_json::from_str(&std::fs::read_to_string(seq.join("meta.json")).unwrap()).unwrap();
    assert_eq!(on_disk, meta);
    for key in [
        "name",
        "width",
        "height",
        "first_frame_file",
        "drone_view",
        "gt_convention",
        "scenario",
        "seed",
    ] {
        assert!(!meta[key].is_null(), "meta.json lacks {key}");
    }
    let images = std::fs::read_dir(seq.join("img")).unwrap().count();
    assert_eq!(images, 12);
    assert_eq!(lines(&seq.join("groundtruth_rect.txt")), 12);
    assert_eq!(lines(&seq.join("truth.jsonl")), 12);
    let report = run_json(
        pursuit()
            .args(["eval", "track", "--data"])
            .arg(tmp.path())
            .args(["--trackers", "kcf,ttt-adaptive-bgr", "--starts", "2"]),
    );
    assert!(report.to_string().contains("sim_default"), "{report}");
    let results = report["results"].as_array().unwrap();
    let starts: Vec<(&str, u64)> = results
        .iter()
        .map(|r| (r["tracker"].as_str().unwrap(), r["start"].as_u64().unwrap()))
        .collect();
    assert_eq!(
        starts,
        [
            ("kcf", 0),
            ("kcf", 1),
            ("ttt-adaptive-bgr", 0),
            ("ttt-adaptive-bgr", 1)
        ],
        "two starts of each tracker on the one sequence"
    );
    assert_eq!(report["starts"], 2);
    for row in report["summary"].as_array().unwrap() {
        assert_eq!(row["sequences"], 1, "{row}");
        // One sequence, two starts: each start's mean is that start's AUC, and the sample
        // standard deviation of two values is their distance over √2.
        let aucs: Vec<f64> = results
            .iter()
            .filter(|r| r["tracker"] == row["tracker"])
            .map(|r| r["auc"].as_f64().unwrap())
            .collect();
        let want = (aucs[0] - aucs[1]).abs() / 2f64.sqrt();
        let spread = row["auc_spread"].as_f64().unwrap();
        assert!((spread - want).abs() < 1e-9, "{row}: {spread} vs {want}");
    }
}

/// Kills the simulator when the test ends, pass or fail.
struct Sim(Child);

impl Drop for Sim {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

#[test]
fn truth_port_serves_json_lines_with_increasing_frame_numbers() {
    // A loopback address of its own, so the standard drone ports are free.
    let ip = format!("127.0.0.{}", 100 + std::process::id() % 100);
    let mut sim = Sim(pursuit()
        .args(["sim", "--bind", &ip, "--truth-port", "0"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start pursuit sim"));
    let stderr = BufReader::new(sim.0.stderr.take().unwrap());
    let addr = stderr
        .lines()
        .map_while(Result::ok)
        .find_map(|l| l.split("JSON lines on tcp ").nth(1).map(str::to_string))
        .expect("the truth address is printed");
    let _video = TcpStream::connect((ip.as_str(), 5555)).expect("video port"); // frames flow
    let truth = TcpStream::connect(addr.trim()).expect("truth port");
    truth
        .set_read_timeout(Some(Duration::from_secs(60)))
        .unwrap();
    let mut last = 0;
    for line in BufReader::new(truth).lines().take(5) {
        let v: Value = serde_json::from_str(&line.expect("a truth line")).unwrap();
        let n = v["frame_number"].as_u64().expect("frame_number");
        assert!(n > last, "{n} after {last}");
        assert!(v["truth"]["people"].is_array() && v["time_s"].is_number());
        last = n;
    }
    assert!(last >= 5);
}
