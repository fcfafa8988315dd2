//! Commands end to end through the one command path (architecture.md; issue 9 "Arbitration",
//! "API"): REST and `/ws` produce the same typed commands; a key press while the autopilot is
//! armed disarms it; land now beats everything; bad JSON, unknown commands and bad text
//! commands get 400 and change nothing; waypoints, goto and the map route. Observed through
//! `/api/state` and the simulator's navdata; counts and order only, timeouts are guards.

use std::time::Duration;

use futures::{SinkExt, StreamExt};
use pursuit_gcs::http::request;
use pursuit_gcs::station::{start, TestStation, Ws};
use serde_json::Value;
use tokio_tungstenite::tungstenite::Message;

/// Reads messages until one satisfies `pred` (guarded by a generous timeout).
async fn until(ws: &mut Ws, what: &str, pred: impl Fn(&Value) -> bool) -> Value {
    let wait = async {
        loop {
            let msg = ws.next().await.expect("socket open").expect("ws ok");
            let Message::Text(text) = msg else { continue };
            let v: Value = serde_json::from_str(&text).expect("JSON");
            if pred(&v) {
                return v;
            }
        }
    };
    tokio::time::timeout(Duration::from_secs(90), wait)
        .await
        .unwrap_or_else(|_| panic!("never saw: {what}"))
}

async fn send(ws: &mut Ws, json: &str) {
    ws.send(Message::Text(json.into())).await.expect("ws send");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_key_disarms_the_autopilot_and_land_now_beats_everything() {
    let st = start().await;
    st.wait_state("landed with navdata", |s| s["state"] == "landed")
        .await;

    // Arm over REST, a key over REST disarms.
    let arm = st
        .send_json(
            "POST",
            "/api/autopilot",
            r#"{"armed": true, "mode": "sentry"}"#,
        )
        .await;
    assert_eq!(arm.status, 202, "{:?}", String::from_utf8_lossy(&arm.body));
    let armed = st
        .wait_state("armed in sentry", |s| s["armed"] == true)
        .await;
    assert_eq!(armed["mode"], "sentry");
    let key = st
        .send_json("POST", "/api/key", r#"{"key": "W", "down": true}"#)
        .await;
    assert_eq!(key.status, 202);
    let manual = st
        .wait_state("disarmed by the key", |s| s["armed"] == false)
        .await;
    assert_eq!(manual["mode"], "manual");
    assert_eq!(
        manual["autopilot_mode"], "sentry",
        "the mode choice is kept"
    );

    // Take off over /ws: the simulator's navdata says hovering.
    let mut sock = st.ws().await;
    send(&mut sock, r#"{"type":"flight","action":"takeoff"}"#).await;
    until(&mut sock, "hovering", |m| m["state"] == "hovering").await;

    // Land now, then a burst of manual and autopilot inputs: the drone still lands and the
    // autopilot is not armed at the end of it.
    send(&mut sock, r#"{"type":"flight","action":"land_now"}"#).await;
    send(&mut sock, r#"{"type":"key","key":"Z","down":true}"#).await;
    send(&mut sock, r#"{"type":"goto","x":3.0,"y":0.0}"#).await;
    until(&mut sock, "landing after land now", |m| {
        m["state"] == "landing" || m["state"] == "landed"
    })
    .await;
    let down = until(&mut sock, "landed", |m| m["state"] == "landed").await;
    assert_eq!(down["armed"], false);
    drop(sock);
    st.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_commands_get_400_and_change_nothing() {
    let st = start().await;
    let before = st
        .wait_state("landed with navdata", |s| s["state"] == "landed")
        .await;
    let bad: [(&str, &str, &str); 9] = [
        ("POST", "/api/key", r#"{"key": "W", "down": tru"#),
        ("POST", "/api/key", r#"{"key": "P", "down": true}"#),
        ("POST", "/api/command", r#"{"text": "ACTD AUTO7"}"#),
        ("POST", "/api/command", r#"{"text": "AUTO1"}"#),
        ("POST", "/api/command", r#"{"txt": "ACTD"}"#),
        ("POST", "/api/autopilot", r#"{"armed": "yes"}"#),
        ("PUT", "/api/waypoints", r#"[{"x": 1, "y": 2, "r": -1}]"#),
        ("POST", "/api/goto", r#"{"x": 1}"#),
        ("POST", "/api/target/select", r#"{"candidate": "first"}"#),
    ];
    for (method, path, body) in bad {
        let resp = st.send_json(method, path, body).await;
        assert_eq!(resp.status, 400, "{method} {path} {body}");
        let json = resp.json();
        assert!(
            json["error"].is_string() && json["detail"].is_string(),
            "{json}"
        );
    }
    let text = st
        .send_json("POST", "/api/command", r#"{"text": "ACTD AUTO7"}"#)
        .await;
    assert!(
        text.json()["detail"]
            .as_str()
            .unwrap_or("")
            .contains("AUTO7"),
        "the parser's message names the bad token"
    );

    let mut sock = st.ws().await;
    for msg in [
        "not json",
        r#"{"type":"warp"}"#,
        r#"{"type":"command","text":"ACTD MOVXP3YQ2"}"#,
        r#"{"type":"goto","x":"north","y":0}"#,
    ] {
        send(&mut sock, msg).await;
        let err = until(&mut sock, "an error reply", |m| m.get("error").is_some()).await;
        assert_eq!(err["error"], "bad_message", "{msg}");
    }
    // Nothing changed: still landed, disarmed, no route; the loop runs on.
    let frames = before["loop"]["frames"].as_u64().unwrap_or(0);
    let after = st
        .wait_state("frames advance", |s| {
            s["loop"]["frames"].as_u64() > Some(frames)
        })
        .await;
    assert_eq!(after["state"], "landed");
    assert_eq!(after["armed"], false);
    assert_eq!(after["waypoints"], serde_json::json!([]));

    // And the good forms are accepted, over both paths.
    let route = r#"[{"x": 2, "y": 0, "r": 0.5}, {"x": 2, "y": 2, "r": 0.5}]"#;
    assert_eq!(
        st.send_json("PUT", "/api/waypoints", route).await.status,
        202
    );
    st.wait_state("the route is set", |s| {
        s["waypoints"].as_array().map(Vec::len) == Some(2)
    })
    .await;
    send(&mut sock, r#"{"type":"command","text":"ACTD AUTO3"}"#).await;
    let armed = until(&mut sock, "armed in search", |m| m["armed"] == true).await;
    assert_eq!(armed["mode"], "search");
    drop(sock);
    st.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn goto_flies_and_the_map_shows_the_path() {
    let st = start().await;
    st.wait_state("landed with navdata", |s| s["state"] == "landed")
        .await;
    let mut sock = st.ws().await;
    send(&mut sock, r#"{"type":"flight","action":"takeoff"}"#).await;
    until(&mut sock, "hovering", |m| m["state"] == "hovering").await;
    let goto = st
        .send_json("POST", "/api/goto", r#"{"x": 2.0, "y": 0.0}"#)
        .await;
    assert_eq!(goto.status, 202);
    let moved = until(&mut sock, "moved north", |m| {
        m["pos"]["x"].as_f64().is_some_and(|x| x > 0.3)
    })
    .await;
    assert!(moved["pos"]["x"].as_f64().is_some());
    let path = until(&mut sock, "a trajectory delta", |m| {
        m.get("trajectory").is_some()
    })
    .await;
    assert!(path["trajectory"].as_array().is_some_and(|p| !p.is_empty()));

    let (n, v) = TestStation::bearer();
    for (query, side) in [("", 250), ("?size=120", 120)] {
        let png = request(
            st.addr,
            "GET",
            &format!("/api/map.png{query}"),
            &[(n, &v)],
            b"",
        )
        .await
        .expect("request");
        assert_eq!(png.status, 200);
        let img = image::load_from_memory(&png.body).expect("map.png decodes");
        assert_eq!((img.width(), img.height()), (side, side));
    }
    let too_big = request(st.addr, "GET", "/api/map.png?size=99999", &[(n, &v)], b"")
        .await
        .expect("request");
    assert_eq!(too_big.status, 400);
    let not_a_number = request(st.addr, "GET", "/api/map.png?size=big", &[(n, &v)], b"")
        .await
        .expect("request");
    assert_eq!(not_a_number.status, 400);
    drop(sock);
    st.stop().await;
}
