//! `/ws` telemetry and flight commands end to end (gcs.md §1.1): the
//! take-off goes REST → station → link → AT over UDP → simulator, and comes
//! back as navdata → telemetry.

use std::time::Duration;

use futures::{SinkExt, StreamExt};
use pursuit_gcs::http::request;
use pursuit_gcs::station::{start, TestStation, Ws};
use serde_json::Value;
use tokio_tungstenite::tungstenite::Message;

const FIELDS: [&str; 15] = [
    "t",
    "state",
    "mode",
    "armed",
    "battery",
    "navdata",
    "pos",
    "heading_deg",
    "target",
    "candidates",
    "motion",
    "waypoints",
    "link",
    "recording",
    "alerts",
];

/// Reads messages until one satisfies `pred` (gives up after a generous
/// deadline so a broken station fails instead of hanging; no rate is asserted).
/// A timeout names the last message seen: its state and alerts say why.
async fn until(ws: &mut Ws, what: &str, pred: impl Fn(&Value) -> bool) -> Value {
    let mut last = Value::Null;
    let wait = async {
        loop {
            let msg = ws.next().await.expect("socket open").expect("ws ok");
            let Message::Text(text) = msg else { continue };
            let v: Value = serde_json::from_str(&text).expect("JSON");
            if v.get("t").is_some() {
                for key in FIELDS {
                    assert!(v.get(key).is_some(), "field {key} missing in {v}");
                }
            }
            if pred(&v) {
                return v;
            }
            last = v;
        }
    };
    let seen = tokio::time::timeout(Duration::from_secs(60), wait).await;
    seen.unwrap_or_else(|_| panic!("never saw: {what}; the last message: {last}"))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn telemetry_follows_takeoff_and_landing() {
    let st = start().await;
    let (n, v) = TestStation::bearer();
    let mut ws = st.ws().await;

    let landed = until(&mut ws, "landed with navdata", |m| {
        m["state"] == "landed" && m["link"]["navdata_age_ms"].is_u64()
    })
    .await;
    assert!(landed["battery"].is_u64());
    let t0 = landed["t"].as_f64().unwrap();

    let json = [(n, v.as_str()), ("Content-Type", "application/json")];
    let resp = request(st.addr, "POST", "/api/flight/takeoff", &json, b"{}")
        .await
        .unwrap();
    assert_eq!(resp.status, 202);
    let up = until(&mut ws, "hovering above 0.5 m", |m| {
        m["state"] == "hovering" && m["navdata"]["alt_m"].as_f64().unwrap_or(0.0) > 0.5
    })
    .await;
    assert!(up["t"].as_f64().unwrap() > t0, "time advances");
    assert!(up["heading_deg"].is_f64());

    // The same command channel behind the WebSocket: land, and a bad message gets an error.
    ws.send(Message::Text(
        r#"{"type":"flight","action":"barrel_roll"}"#.into(),
    ))
    .await
    .unwrap();
    until(&mut ws, "an error reply", |m| m["error"] == "bad_message").await;
    ws.send(Message::Text(r#"{"type":"flight","action":"land"}"#.into()))
        .await
        .unwrap();
    until(&mut ws, "landing", |m| {
        m["state"] == "landing" || m["state"] == "landed"
    })
    .await;
    let down = until(&mut ws, "landed again", |m| m["state"] == "landed").await;
    assert!(down["navdata"]["alt_m"].as_f64().unwrap() < 0.3);

    let state = request(st.addr, "GET", "/api/state", &[(n, &v)], b"")
        .await
        .unwrap();
    assert_eq!(state.json()["state"], "landed");
    let health = request(st.addr, "GET", "/api/health", &[], b"")
        .await
        .unwrap();
    assert_eq!(health.json()["link"], "up");
    drop(ws);
    st.stop().await;
}
