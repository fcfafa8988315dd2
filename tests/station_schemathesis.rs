//! Schemathesis (every check) over the OpenAPI document the station generates, against a
//! running station with the simulator, on loopback (gcs.md §1, §5).
//!
//! The streams (`/video.mjpeg`, `/ws`) are left out: a generated request would hold them open
//! until the time budget ends. They have their own end-to-end tests (station_video,
//! station_telemetry, station_security). Content-level refusals the schema cannot express are
//! listed, with their reasons, in `tests/schemathesis/schemathesis.toml`.

use std::path::Path;
use std::time::Duration;

use pursuit_gcs::station::{self, TOKEN};

/// Schemathesis's time budget, s (it stops generating when it is spent).
const BUDGET_S: u64 = 120;

fn schemathesis() -> std::path::PathBuf {
    let bin =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/schemathesis/venv/bin/schemathesis");
    assert!(
        bin.is_file(),
        "{} missing: run `make deps` (it installs schemathesis from PyPI into that venv)",
        bin.display()
    );
    bin
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn schemathesis_finds_no_disagreement_with_the_generated_document() {
    let bin = schemathesis();
    let st = station::start().await;
    let base = format!("http://{}", st.addr);
    let config = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/schemathesis/schemathesis.toml");
    let report = tempfile::tempdir().expect("temp dir");
    let run = tokio::process::Command::new(&bin)
        .arg("--config-file")
        .arg(&config)
        .arg("run")
        .arg(format!("{base}/api/openapi.json"))
        .args(["--header", &format!("Authorization: Bearer {TOKEN}")])
        .args(["--checks", "all"])
        .args(["--exclude-path", "/video.mjpeg", "--exclude-path", "/ws"])
        .args(["--max-time", &BUDGET_S.to_string()])
        // One worker: Hypothesis is not thread-safe, and with two workers its strategy cache
        // can raise a KeyError inside the tool (an error of the tool, not of the station).
        .args(["--request-timeout", "10", "--workers", "1", "--seed", "7"])
        .arg("--no-color")
        .current_dir(report.path())
        .kill_on_drop(true)
        .output();
    let out = tokio::time::timeout(Duration::from_secs(BUDGET_S + 240), run)
        .await
        .expect("schemathesis ends within its budget")
        .expect("schemathesis runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let tail: String = stdout
        .lines()
        .rev()
        .take(60)
        .collect::<Vec<_>>()
        .into_iter()
        .rev()
        .collect::<Vec<_>>()
        .join("\n");
    // The summary line: "  11516 generated, 11516 passed, 51 skipped".
    let generated = stdout
        .lines()
        .find_map(|l| l.trim().split_once(" generated,")?.0.parse::<u64>().ok())
        .unwrap_or(0);
    println!("schemathesis: {generated} cases\n{tail}");
    assert!(
        out.status.success(),
        "schemathesis failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        generated > 1000,
        "too few cases generated ({generated}):\n{tail}"
    );
    // The station still answers after the run.
    let health = st.get_json("/api/health").await;
    assert_eq!(health["status"], "ok");
    st.stop().await;
}
