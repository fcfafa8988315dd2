//! The recordings page in real headless Chromium (gcs.md §4): after a recording made with
//! `RECV` + `RECB` on a station with the simulator, Playwright (tests/browser) opens
//! `/recordings.html`, plays the recording: the `<video>` reports a duration and decodes a
//! frame at a seek position, and the trajectory marker follows the seek.

use std::time::Duration;

use pursuit_gcs::browser::{browser_dir, run_script};
use pursuit_gcs::station::start;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_recording_plays_and_seeks_in_chromium() {
    browser_dir();
    let st = start().await;
    st.wait_state("frames", |s| s["loop"]["frames"].as_u64() > Some(5))
        .await;
    st.command("RECV").await;
    st.command("RECB").await;
    st.wait_state("recording", |s| s["recording"]["video"] == true)
        .await;
    let f0 = st.get_json("/api/state").await["loop"]["frames"]
        .as_u64()
        .unwrap_or(0);
    st.wait_state("90 frames", |s| {
        s["loop"]["frames"].as_u64() > Some(f0 + 90)
    })
    .await;
    st.command("RECV").await;
    st.command("RECB").await;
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

    let seen = run_script(&st, "recordings_ui.mjs", &[]).await;
    st.stop().await;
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
