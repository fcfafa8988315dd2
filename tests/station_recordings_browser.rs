//! The recordings page in real headless Chromium (gcs.md §4): after a recording made with
//! `RECV` + `RECB` on a station with the simulator, Playwright (tests/browser) opens
//! `/recordings.html`, plays the recording: the `<video>` reports a duration and decodes a
//! frame at a seek position, and the trajectory marker follows the seek.

use std::path::Path;
use std::process::Stdio;
use std::time::Duration;

use pursuit_gcs::station::{start, TestStation, TOKEN};

async fn text(st: &TestStation, cmd: &str) {
    let r = st
        .send_json(
            "POST",
            "/api/command",
            &format!(r#"{{"text": "ACTD {cmd}"}}"#),
        )
        .await;
    assert_eq!(r.status, 202, "{cmd}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_recording_plays_and_seeks_in_chromium() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/browser");
    assert!(
        dir.join("node_modules/playwright-core").is_dir(),
        "playwright-core missing: run `make deps` (npm install in tests/browser)"
    );
    assert!(
        Path::new("/usr/bin/chromium").exists(),
        "Debian chromium missing: run `make deps`"
    );
    let st = start().await;
    st.wait_state("frames", |s| s["loop"]["frames"].as_u64() > Some(5))
        .await;
    text(&st, "RECV").await;
    text(&st, "RECB").await;
    st.wait_state("recording", |s| s["recording"]["video"] == true)
        .await;
    let f0 = st.get_json("/api/state").await["loop"]["frames"]
        .as_u64()
        .unwrap_or(0);
    st.wait_state("90 frames", |s| {
        s["loop"]["frames"].as_u64() > Some(f0 + 90)
    })
    .await;
    text(&st, "RECV").await;
    text(&st, "RECB").await;
    st.wait_state("stopped", |s| {
        s["recording"]["video"] == false && s["recording"]["trajectory"] == false
    })
    .await;
    // The final manifest is written right after the flags drop.
    let until = tokio::time::Instant::now() + Duration::from_secs(30);
    while st.get_json("/api/recordings").await["running"] != serde_json::Value::Null
        && tokio::time::Instant::now() < until
    {
        tokio::time::sleep(Duration::from_millis(50)).await;
    }

    let child = tokio::process::Command::new("node")
        .arg("recordings_ui.mjs")
        .current_dir(&dir)
        .env("STATION_URL", format!("http://{}/", st.addr))
        .env("STATION_TOKEN", TOKEN)
        .env("PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD", "1")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .kill_on_drop(true)
        .spawn()
        .expect("node runs");
    let out = tokio::time::timeout(Duration::from_secs(240), child.wait_with_output())
        .await
        .expect("browser test finishes")
        .expect("node output");
    st.stop().await;
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "browser test failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let seen: serde_json::Value =
        serde_json::from_str(stdout.lines().last().unwrap_or("")).expect("one JSON line");
    assert_eq!(seen["rows"].as_array().map(Vec::len), Some(1), "{seen}");
    for file in ["video.mp4", "trajectory.csv", "blackbox.bin"] {
        assert!(
            seen["links"]
                .as_array()
                .is_some_and(|l| l.iter().any(|n| n == file)),
            "download link {file}: {seen}"
        );
    }
    assert!(seen["duration"].as_f64().is_some_and(|d| d > 1.0), "{seen}");
    assert_eq!(seen["frame"]["width"], 640, "{seen}");
    assert_eq!(seen["frame"]["height"], 360, "{seen}");
    assert!(
        seen["frame"]["sum"].as_u64().is_some_and(|s| s > 0),
        "a decoded, non-black frame: {seen}"
    );
    let (seek, at) = (
        seen["seekTo"].as_f64(),
        seen["frame"]["currentTime"].as_f64(),
    );
    assert!(
        matches!((seek, at), (Some(s), Some(a)) if (s - a).abs() < 0.5),
        "the video moved to the seek position: {seen}"
    );
    assert_ne!(
        seen["indexAfter"], seen["indexBefore"],
        "the trajectory followed the seek"
    );
}
