//! The UI in real headless Chromium (gcs.md §2): Playwright (`playwright-core`,
//! pinned in tests/browser/package.json, installed by `make deps`) drives
//! Debian's /usr/bin/chromium against a station with the real simulator. It
//! never downloads a browser.

use pursuit_gcs::browser::{browser_dir, run_script};
use pursuit_gcs::http::{multipart, upload};
use pursuit_gcs::station::{start, TestStation};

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
    browser_dir();
    let st = start().await;
    let photo = accepted_photo(&st).await;
    let env = [("STATION_PHOTO", photo.display().to_string())];
    let seen = run_script(&st, "station_ui.mjs", &env).await;
    st.stop().await;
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
