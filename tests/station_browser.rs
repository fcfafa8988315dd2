//! The UI in real headless Chromium (gcs.md §2): Playwright (`playwright-core`,
//! pinned in tests/browser/package.json, installed by `make deps`) drives
//! Debian's /usr/bin/chromium against a station with the real simulator. It
//! never downloads a browser.

use std::path::Path;
use std::process::Stdio;
use std::time::Duration;

use pursuit_gcs::http::{multipart, upload};
use pursuit_gcs::station::{start, TestStation, TOKEN};

/// A CCP photo (read at run time from `$PURSUIT_SHARED`) that this station accepts as a target,
/// found through the API and cleared again; panics (saying how to get the data) without it.
async fn accepted_photo(st: &TestStation) -> std::path::PathBuf {
    let photos = pursuit_gcs::shared::shared_data("persons/ccp/photos");
    let (n, v) = TestStation::bearer();
    for i in 1..=5 {
        let path = photos.join(format!("{i:04}.jpg"));
        let data = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let (ctype, body) = multipart("photo", "p.jpg", "image/jpeg", &data);
        let headers = [(n, v.as_str()), ("Content-Type", ctype.as_str())];
        let resp = upload(st.addr, "POST", "/api/target", &headers, &body)
            .await
            .expect("upload");
        if resp.status == 200 {
            assert_eq!(st.send_json("DELETE", "/api/target", "").await.status, 200);
            return path;
        }
    }
    panic!(
        "no accepted CCP photo among the first five under {}",
        photos.display()
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn login_video_and_takeoff_in_chromium() {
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
    let photo = accepted_photo(&st).await;
    let mut node = tokio::process::Command::new("node");
    node.env("STATION_PHOTO", &photo);
    let child = node
        .arg("station_ui.mjs")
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
    st.stop().await;
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "browser test failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let seen: serde_json::Value =
        serde_json::from_str(stdout.lines().last().unwrap_or("")).expect("one JSON line");
    assert_eq!(seen["size"], serde_json::json!([640, 360]));
    assert_ne!(
        seen["altBefore"], seen["altAfter"],
        "altitude changed after take-off"
    );
    assert_eq!(
        seen["stateAfterCancel"], "hovering",
        "a cancelled emergency sends nothing"
    );
    assert_eq!(
        seen["modeAfterKey"], "manual",
        "a key press disarms the autopilot"
    );
    assert!(
        seen["templateWidth"].as_u64().is_some_and(|w| w >= 16),
        "template shown"
    );
    assert_ne!(
        seen["posBefore"], seen["posAfter"],
        "a map click moves the drone"
    );
    assert_eq!(
        seen["stacked"], true,
        "portrait layout stacks video over controls"
    );
}
