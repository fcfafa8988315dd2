//! A same-site attacker in real headless Chromium (gcs.md §5 "Same origin"): a page on another
//! port of 127.0.0.1, visited by a logged-in operator, tries a text/plain form POST, no-cors
//! fetches and a WebSocket against the station (tests/browser/attacker.mjs). The drone stays
//! landed and unarmed, and the attacker reads no telemetry.

use std::path::Path;
use std::process::Stdio;
use std::time::Duration;

use pursuit_gcs::station::{start, TOKEN};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_page_on_another_port_cannot_fly_arm_or_watch() {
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
    st.wait_state("landed with navdata", |s| s["state"] == "landed")
        .await;
    let child = tokio::process::Command::new("node")
        .arg("attacker.mjs")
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
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "attacker test failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let seen: serde_json::Value =
        serde_json::from_str(stdout.lines().last().unwrap_or("")).expect("one JSON line");
    println!("{seen}");
    assert_eq!(seen["stateBefore"], "landed");
    assert_eq!(
        seen["stateAfter"], "landed",
        "the form and fetches did not take off"
    );
    assert_eq!(seen["armedAfter"], false, "nothing armed the autopilot");
    assert_eq!(seen["wsOpened"], false, "the WebSocket upgrade was refused");
    assert_eq!(seen["wsMessages"], 0, "no telemetry reached the attacker");
    assert_eq!(seen["own"], 202, "the operator's own page still commands");
    let state = st.get_json("/api/state").await;
    assert_eq!(state["state"], "landed");
    st.stop().await;
}
