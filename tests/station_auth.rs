//! Station authentication end to end (gcs.md §5): real simulator,
//! real link, real HTTP over loopback.

use pursuit_gcs::http::{request, stream};
use pursuit_gcs::station::{start, start_with, TestStation, TOKEN};
use pursuit_server::app::{routes, Access};
use tokio_tungstenite::tungstenite::client::IntoClientRequest;

/// Every protected route of the router's own table (so a new route is covered the moment it
/// is added), with path parameters filled in.
fn protected() -> Vec<(String, String)> {
    let table = routes();
    assert!(table.len() >= 20, "the route table lists every route");
    table
        .into_iter()
        .filter(|r| !matches!(r.access, Access::Public | Access::Login))
        .map(|r| (r.method.to_string(), r.path.replace("{action}", "takeoff")))
        .collect()
}

async fn login(st: &TestStation, token: &str) -> pursuit_gcs::http::Response {
    let body = serde_json::json!({ "token": token }).to_string();
    // As the station's own login page sends it: same origin, JSON.
    let origin = format!("http://{}", st.addr);
    request(
        st.addr,
        "POST",
        "/api/login",
        &[("Content-Type", "application/json"), ("Origin", &origin)],
        body.as_bytes(),
    )
    .await
    .unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn only_the_token_opens_the_station() {
    let st = start().await;

    // Public: health, the UI, login.
    let health = request(st.addr, "GET", "/api/health", &[], b"")
        .await
        .unwrap();
    assert_eq!(health.status, 200);
    assert_eq!(health.json()["status"], "ok");
    let index = request(st.addr, "GET", "/", &[], b"").await.unwrap();
    assert_eq!(index.status, 200);
    assert!(String::from_utf8_lossy(&index.body).contains("id=\"login\""));

    // No token, a wrong bearer, a forged cookie → 401 JSON on every protected route (sent as
    // the station's own page would: same origin, JSON).
    let origin = format!("http://{}", st.addr);
    let wrong = ("Authorization", "Bearer wrong-token-value".to_owned());
    let forged = ("Cookie", "pursuit_session=00ff00ff".to_owned());
    for (method, path) in protected() {
        for creds in [None, Some(&wrong), Some(&forged)] {
            let mut headers: Vec<(&str, &str)> =
                creds.iter().map(|(n, v)| (*n, v.as_str())).collect();
            headers.extend([
                ("Origin", origin.as_str()),
                ("Content-Type", "application/json"),
            ]);
            let resp = request(st.addr, &method, &path, &headers, b"")
                .await
                .unwrap();
            assert_eq!(resp.status, 401, "{method} {path} with {creds:?}");
            assert_eq!(resp.json()["error"], "unauthorized");
            assert!(resp.json()["detail"].is_string());
        }
    }

    // A bad token on login → 401 and no cookie.
    let bad = login(&st, "not-the-token").await;
    assert_eq!(bad.status, 401);
    assert!(bad.header("set-cookie").is_none());

    // The good token → an HttpOnly, SameSite=Strict cookie that opens the video and the WebSocket.
    let good = login(&st, TOKEN).await;
    assert_eq!(good.status, 200);
    let set_cookie = good.header("set-cookie").expect("cookie set").to_owned();
    assert!(
        set_cookie.contains("HttpOnly") && set_cookie.contains("SameSite=Strict"),
        "{set_cookie}"
    );
    let cookie = set_cookie.split(';').next().unwrap().to_owned();

    let mut video = stream(st.addr, "/video.mjpeg", &[("Cookie", &cookie)])
        .await
        .unwrap();
    assert_eq!(video.head.status, 200);
    let (_, jpeg) = video.next_part("pursuitframe").await.unwrap();
    assert_eq!(&jpeg[..2], &[0xFF, 0xD8], "a JPEG arrives with the cookie");

    let mut ws_req = format!("ws://{}/ws", st.addr)
        .into_client_request()
        .unwrap();
    ws_req
        .headers_mut()
        .insert("Cookie", cookie.parse().unwrap());
    ws_req
        .headers_mut()
        .insert("Origin", origin.parse().unwrap());
    let (mut ws, resp) = tokio_tungstenite::connect_async(ws_req)
        .await
        .expect("ws with cookie");
    assert_eq!(resp.status(), 101);
    use futures::StreamExt;
    let first = ws.next().await.expect("a message").expect("ws ok");
    let msg: serde_json::Value = serde_json::from_str(first.to_text().unwrap()).unwrap();
    assert!(
        msg.get("navdata").is_some(),
        "telemetry over the cookie-authenticated socket"
    );

    // A WebSocket handshake without credentials is refused before the upgrade.
    let mut anon = format!("ws://{}/ws", st.addr)
        .into_client_request()
        .unwrap();
    anon.headers_mut().insert("Origin", origin.parse().unwrap());
    let anon = tokio_tungstenite::connect_async(anon).await;
    match anon {
        Err(tokio_tungstenite::tungstenite::Error::Http(resp)) => assert_eq!(resp.status(), 401),
        other => panic!("expected 401, got {other:?}"),
    }

    // Bearer works for scripts; logout ends the cookie session and closes its streams.
    let (n, v) = TestStation::bearer();
    let state = request(st.addr, "GET", "/api/state", &[(n, &v)], b"")
        .await
        .unwrap();
    assert_eq!(state.status, 200);
    let own_page = [
        ("Cookie", cookie.as_str()),
        ("Origin", origin.as_str()),
        ("Content-Type", "application/json"),
    ];
    let out = request(st.addr, "POST", "/api/logout", &own_page, b"{}")
        .await
        .unwrap();
    assert_eq!(out.status, 200);
    let after = request(st.addr, "GET", "/api/state", &[("Cookie", &cookie)], b"")
        .await
        .unwrap();
    assert_eq!(after.status, 401);
    let guard = std::time::Duration::from_secs(20);
    let ws_end = tokio::time::timeout(guard, async {
        while let Some(Ok(msg)) = ws.next().await {
            if msg.is_close() {
                return;
            }
        }
    });
    ws_end.await.expect("logout closes the session's WebSocket");
    let video_end = tokio::time::timeout(guard, async {
        while video.next_part("pursuitframe").await.is_ok() {}
    });
    video_end
        .await
        .expect("logout ends the session's MJPEG stream");
    st.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn login_and_command_routes_are_rate_limited() {
    let st = start_with(|cfg| {
        let limits = &mut cfg.server.rate_limit;
        (limits.login_burst, limits.login_refill_ms) = (3, 3_600_000);
        (limits.command_burst, limits.command_refill_ms) = (5, 3_600_000);
    })
    .await;
    for _ in 0..3 {
        assert_eq!(login(&st, "not-the-token").await.status, 401);
    }
    let limited = login(&st, TOKEN).await;
    assert_eq!(
        limited.status, 429,
        "even the right token once over the limit"
    );
    assert_eq!(limited.json()["error"], "rate_limited");
    assert!(limited.header("retry-after").is_some());
    assert!(limited.header("set-cookie").is_none());

    let (n, v) = TestStation::bearer();
    let json_bearer = [(n, v.as_str()), ("Content-Type", "application/json")];
    for _ in 0..5 {
        let ok = request(st.addr, "POST", "/api/flight/hover", &json_bearer, b"{}")
            .await
            .unwrap();
        assert_eq!(ok.status, 202);
    }
    let over = request(st.addr, "POST", "/api/flight/hover", &json_bearer, b"{}")
        .await
        .unwrap();
    assert_eq!(over.status, 429);
    assert_eq!(over.json()["error"], "rate_limited");
    // Reading is not limited.
    let state = request(st.addr, "GET", "/api/state", &[(n, &v)], b"")
        .await
        .unwrap();
    assert_eq!(state.status, 200);
    st.stop().await;
}
