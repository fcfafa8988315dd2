//! A same-site attacker in real headless Chromium (gcs.md §5 "Same origin"): a page on another
//! port of 127.0.0.1, visited by a logged-in operator, tries a text/plain form POST, no-cors
//! fetches and a WebSocket against the station (tests/browser/attacker.mjs). The drone stays
//! landed and unarmed, and the attacker reads no telemetry.

use pursuit_gcs::browser::{browser_dir, run_script};
use pursuit_gcs::station::start;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_page_on_another_port_cannot_fly_arm_or_watch() {
    browser_dir();
    let st = start().await;
    st.wait_state("landed with navdata", |s| s["state"] == "landed")
        .await;
    let seen = run_script(&st, "attacker.mjs", &[]).await;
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
