//! Router tests with frames and telemetry fed straight into the channels
//! (the end-to-end tests in `tests/station_*.rs` use the real simulator).

use axum::body::Body;
use axum::http::{header, Request, StatusCode};
use axum::response::Response;
use http_body_util::BodyExt;
use tower::ServiceExt;

use super::*;
use crate::channels::{detached, Producers};
use crate::config::{ServerConfig, UploadConfig};
use pursuit_drone::command::{Command, FlightAction};
use pursuit_vision::depth::DepthConfig;

const TOKEN: &str = "test-token-123";

fn settings() -> AppSettings {
    AppSettings {
        stale_ms: 250,
        trajectory_ms: 1000,
        upload: UploadConfig::default(),
        depth: DepthConfig::default(),
        tls: false,
        ws_messages_per_s: 50,
        map_max_px: 1024,
    }
}

fn app_with(queue: usize, cfg: &ServerConfig) -> (Router, Producers) {
    let (station, task) = detached(queue);
    let auth = Arc::new(Auth::new(TOKEN.into()));
    let (_, shutdown) = tokio::sync::watch::channel(false);
    let state = AppState::new(auth, station, settings(), cfg, shutdown);
    (router(state, WebUi::Embedded, cfg), task)
}

fn app() -> (Router, Producers) {
    app_with(
        64,
        &ServerConfig {
            body_limit_bytes: 4096,
            ..ServerConfig::default()
        },
    )
}

/// The station's own host and origin: every request of these tests comes from its page,
/// unless a test says otherwise.
const HOST: &str = "station.test:8080";
const ORIGIN: &str = "http://station.test:8080";

fn req(method: &str, uri: &str, auth: Option<(&str, &str)>, body: &str) -> Request<Body> {
    let mut b = Request::builder()
        .method(method)
        .uri(uri)
        .header(header::HOST, HOST)
        .header(header::ORIGIN, ORIGIN)
        .header(header::CONTENT_TYPE, "application/json");
    if let Some((name, value)) = auth {
        b = b.header(name, value);
    }
    b.body(Body::from(body.to_owned())).unwrap()
}

async fn json(resp: Response) -> serde_json::Value {
    let bytes = resp.into_body().collect().await.unwrap().to_bytes();
    serde_json::from_slice(&bytes).unwrap()
}

/// Every protected route of the table, path parameters filled in.
fn protected() -> Vec<(String, String)> {
    routes()
        .into_iter()
        .filter(|r| !matches!(r.access, Access::Public | Access::Login))
        .map(|r| (r.method.to_string(), r.path.replace("{action}", "takeoff")))
        .collect()
}

#[test]
fn every_route_is_in_the_openapi_document() {
    let doc: serde_json::Value = serde_json::from_str(&openapi::document(1024)).unwrap();
    assert_eq!(doc["openapi"], "3.1.0");
    let table = routes();
    assert!(table.len() >= 24, "{} routes", table.len());
    for r in &table {
        let op = &doc["paths"][r.path][r.method.as_str().to_lowercase()];
        assert!(
            op.is_object(),
            "{} {} missing from openapi.json",
            r.method,
            r.path
        );
        let documents = |code: &str| op["responses"][code].is_object();
        let changes_state = r.changes_state();
        if changes_state {
            assert!(
                documents("403"),
                "{} {}: 403 cross_origin",
                r.method,
                r.path
            );
        }
        if r.body == BodyKind::Json {
            assert!(
                documents("415"),
                "{} {}: 415 json_required",
                r.method,
                r.path
            );
        }
        if matches!(r.access, Access::Command | Access::Control) {
            assert!(
                documents("429"),
                "{} {}: 429 rate_limited",
                r.method,
                r.path
            );
        }
        let public = matches!(r.access, Access::Public | Access::Login);
        assert_eq!(
            !op["security"].is_array(),
            public,
            "{} {}: security matches the access class",
            r.method,
            r.path
        );
    }
    let documented = doc["paths"].as_object().unwrap().len();
    let routed: std::collections::BTreeSet<_> = table.iter().map(|r| r.path).collect();
    assert_eq!(
        documented,
        routed.len(),
        "no documented path without a route"
    );
}

#[tokio::test]
async fn protected_routes_need_a_valid_token() {
    let (app, mut task) = app();
    for (method, uri) in protected() {
        let (method, uri) = (method.as_str(), uri.as_str());
        for auth in [
            None,
            Some((header::AUTHORIZATION.as_str(), "Bearer wrong-token")),
            Some(("cookie", "pursuit_session=forged")),
        ] {
            let resp = app
                .clone()
                .oneshot(req(method, uri, auth, ""))
                .await
                .unwrap();
            assert_eq!(
                resp.status(),
                StatusCode::UNAUTHORIZED,
                "{method} {uri} {auth:?}"
            );
            assert_eq!(json(resp).await["error"], "unauthorized");
        }
    }
    assert!(task.commands.try_recv().is_err(), "no command got through");
}

#[tokio::test]
async fn public_routes_answer_without_a_token() {
    let (app, _task) = app();
    let health = app
        .clone()
        .oneshot(req("GET", "/api/health", None, ""))
        .await
        .unwrap();
    assert_eq!(
        json(health).await,
        serde_json::json!({ "status": "ok", "link": "down" })
    );
    let index = app
        .clone()
        .oneshot(req("GET", "/", None, ""))
        .await
        .unwrap();
    assert_eq!(index.status(), StatusCode::OK);
    assert!(index.headers()[header::CONTENT_TYPE]
        .to_str()
        .unwrap()
        .starts_with("text/html"));
    for uri in [
        "/api/nothing",
        "/missing.js",
        "/../Cargo.toml",
        "/js/%2e%2e/%2e%2e/Cargo.toml",
    ] {
        let resp = app
            .clone()
            .oneshot(req("GET", uri, None, ""))
            .await
            .unwrap();
        assert_eq!(resp.status(), StatusCode::NOT_FOUND, "{uri}");
        assert_eq!(json(resp).await["error"], "not_found");
    }
}

#[tokio::test]
async fn login_sets_a_strict_http_only_cookie_only_for_the_right_token() {
    let (app, _task) = app();
    let bad = app
        .clone()
        .oneshot(req(
            "POST",
            "/api/login",
            None,
            r#"{"token":"nope-nope-nope"}"#,
        ))
        .await
        .unwrap();
    assert_eq!(bad.status(), StatusCode::UNAUTHORIZED);
    assert!(bad.headers().get(header::SET_COOKIE).is_none());
    let garbage = app
        .clone()
        .oneshot(req("POST", "/api/login", None, "{not json"))
        .await
        .unwrap();
    assert_eq!(garbage.status(), StatusCode::BAD_REQUEST);
    assert!(json(garbage).await["detail"].as_str().is_some());
    let huge = format!(r#"{{"token":"{}"}}"#, "x".repeat(5000));
    let too_big = app
        .clone()
        .oneshot(req("POST", "/api/login", None, &huge))
        .await
        .unwrap();
    assert_eq!(too_big.status(), StatusCode::PAYLOAD_TOO_LARGE);

    let good = app
        .clone()
        .oneshot(req(
            "POST",
            "/api/login",
            None,
            &format!(r#"{{"token":"{TOKEN}"}}"#),
        ))
        .await
        .unwrap();
    assert_eq!(good.status(), StatusCode::OK);
    let cookie = good.headers()[header::SET_COOKIE]
        .to_str()
        .unwrap()
        .to_owned();
    assert!(
        cookie.contains("HttpOnly") && cookie.contains("SameSite=Strict"),
        "{cookie}"
    );
    let pair = cookie.split(';').next().unwrap().to_owned();
    let state = app
        .clone()
        .oneshot(req("GET", "/api/state", Some(("cookie", &pair)), ""))
        .await
        .unwrap();
    assert_eq!(state.status(), StatusCode::OK);
    assert!(json(state).await.get("navdata").is_some());

    app.clone()
        .oneshot(req("POST", "/api/logout", Some(("cookie", &pair)), ""))
        .await
        .unwrap();
    let after = app
        .oneshot(req("GET", "/api/state", Some(("cookie", &pair)), ""))
        .await
        .unwrap();
    assert_eq!(
        after.status(),
        StatusCode::UNAUTHORIZED,
        "logout ends the session"
    );
}

#[tokio::test]
async fn flight_routes_queue_typed_commands() {
    let (app, mut task) = app();
    let bearer = Some((header::AUTHORIZATION.as_str(), "Bearer test-token-123"));
    let actions = [
        ("takeoff", FlightAction::Takeoff),
        ("land", FlightAction::Land),
        ("hover", FlightAction::Hover),
        ("land_now", FlightAction::LandNow),
        ("emergency", FlightAction::Emergency),
    ];
    for (name, action) in actions {
        let resp = app
            .clone()
            .oneshot(req("POST", &format!("/api/flight/{name}"), bearer, ""))
            .await
            .unwrap();
        assert_eq!(resp.status(), StatusCode::ACCEPTED);
        let queued = if crate::pursuit::priority::is_priority(&Command::flight(action)) {
            task.priority.take().map(|r| r.command)
        } else {
            task.commands.try_recv().ok()
        };
        assert_eq!(queued, Some(Command::flight(action)), "{name}");
    }
    let flip = app
        .oneshot(req("POST", "/api/flight/flip", bearer, ""))
        .await
        .unwrap();
    assert_eq!(flip.status(), StatusCode::NOT_FOUND);
    assert!(task.commands.try_recv().is_err());
}

async fn chunk(body: &mut Body) -> bytes::Bytes {
    body.frame().await.unwrap().unwrap().into_data().unwrap()
}

#[tokio::test]
async fn video_routes_serve_the_latest_frame() {
    let (app, task) = app();
    let bearer = Some((header::AUTHORIZATION.as_str(), "Bearer test-token-123"));
    let none = app
        .clone()
        .oneshot(req("GET", "/api/snapshot.jpg", bearer, ""))
        .await
        .unwrap();
    assert_eq!(none.status(), StatusCode::SERVICE_UNAVAILABLE);

    task.video
        .send_replace(Some(bytes::Bytes::from_static(b"frame-1")));
    let resp = app
        .clone()
        .oneshot(req("GET", "/video.mjpeg", bearer, ""))
        .await
        .unwrap();
    let ctype = resp.headers()[header::CONTENT_TYPE]
        .to_str()
        .unwrap()
        .to_owned();
    assert_eq!(ctype, "multipart/x-mixed-replace; boundary=pursuitframe");
    let mut body = resp.into_body();
    let mut seen = Vec::new();
    for _ in 0..3 {
        seen.extend_from_slice(&chunk(&mut body).await); // head, JPEG, CRLF of part 1
    }
    task.video
        .send_replace(Some(bytes::Bytes::from_static(b"frame-2")));
    for _ in 0..3 {
        seen.extend_from_slice(&chunk(&mut body).await);
    }
    let text = String::from_utf8(seen).unwrap();
    let expected = "--pursuitframe\r\nContent-Type: image/jpeg\r\nContent-Length: 7\r\n\r\nframe-1\r\n\
                    --pursuitframe\r\nContent-Type: image/jpeg\r\nContent-Length: 7\r\n\r\nframe-2\r\n";
    assert_eq!(text, expected);

    let snap = app
        .oneshot(req("GET", "/api/snapshot.jpg", bearer, ""))
        .await
        .unwrap();
    assert_eq!(
        snap.into_body().collect().await.unwrap().to_bytes(),
        "frame-2"
    );
}

#[tokio::test]
async fn command_routes_queue_the_one_command_type() {
    let (app, mut task) = app();
    let bearer = Some((header::AUTHORIZATION.as_str(), "Bearer test-token-123"));
    let post = |uri: &'static str, body: &'static str| req("POST", uri, bearer, body);
    let resp = app
        .clone()
        .oneshot(post("/api/command", r#"{"text": "actd movxp3yn2 AUTO2"}"#))
        .await
        .unwrap();
    assert_eq!(resp.status(), StatusCode::ACCEPTED);
    assert_eq!(
        task.commands.try_recv().unwrap(),
        Command::Move { dx: 3.0, dy: -2.0 }
    );
    assert_eq!(
        task.commands.try_recv().unwrap(),
        Command::Autopilot {
            armed: true,
            mode: Some(pursuit_drone::command::AutopilotMode::Sentry)
        }
    );
    let key = app
        .clone()
        .oneshot(post("/api/key", r#"{"key": "Space", "down": true}"#))
        .await
        .unwrap();
    assert_eq!(key.status(), StatusCode::ACCEPTED);
    assert!(matches!(
        task.commands.try_recv().unwrap(),
        Command::Key { down: true, .. }
    ));
    let inf = app
        .clone()
        .oneshot(post("/api/move", r#"{"dx": 1e999, "dy": 0}"#))
        .await
        .unwrap();
    assert_eq!(inf.status(), StatusCode::BAD_REQUEST, "non-finite move");
    assert!(task.commands.try_recv().is_err(), "nothing queued");
}

#[tokio::test]
async fn a_full_queue_is_503_and_nothing_is_half_queued() {
    let (app, mut task) = app_with(1, &ServerConfig::default());
    let bearer = Some((header::AUTHORIZATION.as_str(), "Bearer test-token-123"));
    let two = req(
        "POST",
        "/api/command",
        bearer,
        r#"{"text": "ACTD RECV RECB"}"#,
    );
    let resp = app.clone().oneshot(two).await.unwrap();
    assert_eq!(resp.status(), StatusCode::SERVICE_UNAVAILABLE);
    assert_eq!(json(resp).await["error"], "unavailable");
    assert!(task.commands.try_recv().is_err());
}

#[tokio::test]
async fn calibration_needs_a_session_and_a_template() {
    let (app, task) = app();
    let bearer = Some((header::AUTHORIZATION.as_str(), "Bearer test-token-123"));
    let post = |uri: &'static str, body: &'static str| req("POST", uri, bearer, body);
    let early = app
        .clone()
        .oneshot(post("/api/calibration/sample", r#"{"delta_mm": 50}"#))
        .await
        .unwrap();
    assert_eq!(early.status(), StatusCode::CONFLICT);
    let start = app
        .clone()
        .oneshot(post("/api/calibration/start", ""))
        .await
        .unwrap();
    assert_eq!(start.status(), StatusCode::OK);
    let no_frame = app
        .clone()
        .oneshot(post("/api/calibration/sample", r#"{"delta_mm": 50}"#))
        .await
        .unwrap();
    assert_eq!(no_frame.status(), StatusCode::SERVICE_UNAVAILABLE);
    // A grey frame has no red/green/blue squares: refused, not recorded.
    let grey = opencv::core::Mat::new_rows_cols_with_default(
        360,
        640,
        opencv::core::CV_8UC3,
        opencv::core::Scalar::all(128.0),
    )
    .unwrap();
    task.frames
        .send_replace(Some(Arc::new(pursuit_drone::link::Frame {
            number: 1,
            timestamp_ms: 0,
            bgr: grey,
            received: std::time::Instant::now(),
        })));
    let no_template = app
        .clone()
        .oneshot(post("/api/calibration/sample", r#"{"delta_mm": 50}"#))
        .await
        .unwrap();
    assert_eq!(no_template.status(), StatusCode::UNPROCESSABLE_ENTITY);
    let finish = app
        .oneshot(post("/api/calibration/finish", ""))
        .await
        .unwrap();
    assert_eq!(
        finish.status(),
        StatusCode::UNPROCESSABLE_ENTITY,
        "no usable step"
    );
    assert_eq!(json(finish).await["error"], "calibration_failed");
}

fn bearer() -> Option<(&'static str, &'static str)> {
    Some((header::AUTHORIZATION.as_str(), "Bearer test-token-123"))
}

async fn login_cookie(app: &Router) -> String {
    let body = format!(r#"{{"token":"{TOKEN}"}}"#);
    let good = app
        .clone()
        .oneshot(req("POST", "/api/login", None, &body))
        .await
        .unwrap();
    let cookie = good.headers()[header::SET_COOKIE].to_str().unwrap();
    cookie.split(';').next().unwrap().to_owned()
}

#[tokio::test]
async fn a_page_of_another_origin_changes_nothing_even_with_the_cookie() {
    let (app, mut task) = app();
    let cookie = login_cookie(&app).await;
    let attempts = [
        Some("http://station.test:9999"),
        Some("http://evil.example"),
        Some("null"),
        None,
    ];
    for origin in attempts {
        for (method, uri, ctype) in [
            ("POST", "/api/flight/takeoff", "text/plain"),
            ("POST", "/api/flight/takeoff", "application/json"),
            ("POST", "/api/autopilot", "application/json"),
            ("DELETE", "/api/target", "application/json"),
        ] {
            let mut b = Request::builder()
                .method(method)
                .uri(uri)
                .header(header::HOST, HOST)
                .header(header::COOKIE, &cookie)
                .header(header::CONTENT_TYPE, ctype);
            if let Some(o) = origin {
                b = b.header(header::ORIGIN, o);
            }
            let body = Body::from(r#"{"armed": true, "mode": "search"}"#);
            let resp = app.clone().oneshot(b.body(body).unwrap()).await.unwrap();
            assert_eq!(resp.status(), StatusCode::FORBIDDEN, "{origin:?} {uri}");
            assert_eq!(json(resp).await["error"], "cross_origin");
        }
        let ws = Request::builder()
            .uri("/ws")
            .header(header::HOST, HOST)
            .header(header::COOKIE, &cookie)
            .header(header::UPGRADE, "websocket")
            .header(header::CONNECTION, "upgrade")
            .header("sec-websocket-version", "13")
            .header("sec-websocket-key", "dGhlIHNhbXBsZSBub25jZQ==");
        let ws = match origin {
            Some(o) => ws.header(header::ORIGIN, o),
            None => ws,
        };
        let resp = app
            .clone()
            .oneshot(ws.body(Body::empty()).unwrap())
            .await
            .unwrap();
        assert_eq!(resp.status(), StatusCode::FORBIDDEN, "ws from {origin:?}");
    }
    assert!(task.commands.try_recv().is_err(), "nothing queued");
    assert!(task.priority.take().is_none());
    // The same cookie from the station's own page works.
    let own = app
        .oneshot(req(
            "POST",
            "/api/flight/takeoff",
            Some(("cookie", &cookie)),
            "{}",
        ))
        .await
        .unwrap();
    assert_eq!(own.status(), StatusCode::ACCEPTED);
}

#[tokio::test]
async fn command_bodies_must_be_declared_json() {
    let (app, mut task) = app();
    for ctype in [
        None,
        Some("text/plain"),
        Some("application/x-www-form-urlencoded"),
        Some("multipart/form-data; boundary=x"),
    ] {
        let mut b = Request::builder()
            .method("POST")
            .uri("/api/flight/takeoff")
            .header(header::AUTHORIZATION, "Bearer test-token-123");
        if let Some(c) = ctype {
            b = b.header(header::CONTENT_TYPE, c);
        }
        let resp = app
            .clone()
            .oneshot(b.body(Body::from("{}")).unwrap())
            .await
            .unwrap();
        assert_eq!(
            resp.status(),
            StatusCode::UNSUPPORTED_MEDIA_TYPE,
            "{ctype:?}"
        );
        assert_eq!(json(resp).await["error"], "json_required");
    }
    assert!(task.commands.try_recv().is_err());
}

#[tokio::test]
async fn unauthenticated_floods_spend_no_bucket_and_land_now_is_never_limited() {
    let mut cfg = ServerConfig::default();
    cfg.rate_limit.command_burst = 3;
    cfg.rate_limit.command_refill_ms = 60_000;
    let (app, mut task) = app_with(64, &cfg);
    for _ in 0..50 {
        let resp = app
            .clone()
            .oneshot(req("POST", "/api/flight/takeoff", None, "{}"))
            .await
            .unwrap();
        assert_eq!(resp.status(), StatusCode::UNAUTHORIZED);
    }
    for i in 0..3 {
        let resp = app
            .clone()
            .oneshot(req("POST", "/api/flight/hover", bearer(), "{}"))
            .await
            .unwrap();
        assert_eq!(
            resp.status(),
            StatusCode::ACCEPTED,
            "request {i} of the burst"
        );
    }
    let over = app
        .clone()
        .oneshot(req("POST", "/api/flight/hover", bearer(), "{}"))
        .await
        .unwrap();
    assert_eq!(over.status(), StatusCode::TOO_MANY_REQUESTS);
    assert!(over.headers().contains_key(header::RETRY_AFTER));
    for uri in ["/api/flight/land_now", "/api/flight/emergency"] {
        for _ in 0..20 {
            let resp = app
                .clone()
                .oneshot(req("POST", uri, bearer(), "{}"))
                .await
                .unwrap();
            assert_eq!(
                resp.status(),
                StatusCode::ACCEPTED,
                "{uri} is never limited"
            );
        }
    }
    let esc = app
        .clone()
        .oneshot(req(
            "POST",
            "/api/key",
            bearer(),
            r#"{"key": "Escape", "down": true}"#,
        ))
        .await
        .unwrap();
    assert_eq!(esc.status(), StatusCode::ACCEPTED, "Esc is land-now");
    assert_eq!(
        task.priority.take().map(|r| r.command),
        Some(Command::flight(FlightAction::Emergency)),
        "the strongest pending priority command"
    );
    let queued = std::iter::from_fn(|| task.commands.try_recv().ok()).count();
    assert_eq!(queued, 3, "only the burst's hovers were queued");
}

#[tokio::test]
async fn the_map_size_is_capped_and_answers_carry_security_headers() {
    let (app, _task) = app();
    let resp = app
        .clone()
        .oneshot(req("GET", "/api/map.png?size=4096", bearer(), ""))
        .await
        .unwrap();
    assert_eq!(resp.status(), StatusCode::BAD_REQUEST);
    for uri in ["/", "/api/health", "/api/state"] {
        let resp = app
            .clone()
            .oneshot(req("GET", uri, bearer(), ""))
            .await
            .unwrap();
        let h = resp.headers();
        assert_eq!(h[header::CONTENT_SECURITY_POLICY], CSP, "{uri}");
        assert_eq!(h[header::X_CONTENT_TYPE_OPTIONS], "nosniff");
        assert_eq!(h[header::X_FRAME_OPTIONS], "DENY");
        assert_eq!(h[header::REFERRER_POLICY], "no-referrer");
    }
}
