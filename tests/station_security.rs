//! Station security end to end (gcs.md §5): real simulator, real link, real HTTP and WebSocket
//! over loopback. Floods at full speed; the operator's land-now and emergency are counted, never
//! timed. Idle sockets beyond the connection limit.

use std::time::Duration;

use futures::{SinkExt, StreamExt};
use pursuit_gcs::http::request;
use pursuit_gcs::station::{start_with, TestStation};
use tokio::io::AsyncWriteExt;
use tokio_tungstenite::tungstenite::Message;

/// A generous guard: a test never hangs, no rate is asserted.
const GUARD: Duration = Duration::from_secs(60);

fn json_bearer() -> [(&'static str, String); 2] {
    let (n, v) = TestStation::bearer();
    [(n, v), ("Content-Type", "application/json".to_owned())]
}

async fn post(st: &TestStation, path: &str, headers: &[(&str, String)]) -> u16 {
    let h: Vec<(&str, &str)> = headers.iter().map(|(n, v)| (*n, v.as_str())).collect();
    match request(st.addr, "POST", path, &h, b"{}").await {
        Ok(r) => r.status,
        Err(_) => 0,
    }
}

/// Tight command limits, so a flood would exhaust any shared bucket at once.
async fn station() -> TestStation {
    start_with(|cfg| {
        let l = &mut cfg.server.rate_limit;
        (l.command_burst, l.command_refill_ms) = (10, 1_000);
    })
    .await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn an_unauthenticated_flood_never_blocks_the_operators_land_now() {
    let st = station().await;
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let mut flooders = Vec::new();
    for _ in 0..8 {
        let (addr, stop) = (st.addr, stop.clone());
        flooders.push(tokio::spawn(async move {
            let mut sent = 0u32;
            // A script can claim any Origin: the flood passes the origin check and meets auth.
            let origin = format!("http://{addr}");
            let json = [
                ("Content-Type", "application/json"),
                ("Origin", origin.as_str()),
            ];
            while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                for path in ["/api/flight/takeoff", "/api/flight/land_now", "/api/key"] {
                    let r = request(addr, "POST", path, &json, b"{}").await;
                    assert!(r.map_or(true, |r| r.status == 401), "never served");
                    sent += 1;
                }
            }
            sent
        }));
    }
    let mut accepted = 0;
    const TRIES: u32 = 40;
    for _ in 0..TRIES {
        if post(&st, "/api/flight/land_now", &json_bearer()).await == 202 {
            accepted += 1;
        }
    }
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    let mut flood = 0;
    for f in flooders {
        flood += f.await.expect("flooder");
    }
    println!(
        "operator land_now accepted {accepted}/{TRIES} under {flood} unauthenticated requests"
    );
    assert_eq!(accepted, TRIES, "every land_now accepted");
    assert!(flood > 3 * TRIES, "the flood really ran ({flood})");
    // Beyond the operator's burst, ordinary commands are limited — per client, not per IP.
    let mut statuses = Vec::new();
    for _ in 0..15 {
        statuses.push(post(&st, "/api/flight/hover", &json_bearer()).await);
    }
    assert!(statuses.contains(&429), "{statuses:?}");
    st.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_websocket_flood_is_closed_and_the_operators_emergency_is_carried_out() {
    let st = start_with(|cfg| cfg.server.ws_messages_per_s = 20).await;
    st.wait_state("landed with navdata", |s| s["state"] == "landed")
        .await;
    assert_eq!(post(&st, "/api/flight/takeoff", &json_bearer()).await, 202);
    st.wait_state("hovering", |s| s["state"] == "hovering")
        .await;

    let mut flood = st.ws().await;
    let flooding = tokio::spawn(async move {
        let msg = r#"{"type": "key", "key": "W", "down": true}"#;
        let mut sent = 0u32;
        let closed_with = loop {
            if flood.send(Message::Text(msg.into())).await.is_err() {
                break None;
            }
            sent += 1;
            // Read what came back without waiting: a close frame ends the flood.
            if let Ok(Some(Ok(Message::Close(frame)))) =
                tokio::time::timeout(Duration::from_millis(0), flood.next()).await
            {
                break frame.map(|f| u16::from(f.code));
            }
            if sent > 100_000 {
                break None;
            }
        };
        (sent, closed_with)
    });
    let mut operator = st.ws().await;
    let mut accepted = 0;
    const TRIES: u32 = 20;
    for _ in 0..TRIES {
        let e = r#"{"type": "flight", "action": "emergency"}"#;
        operator
            .send(Message::Text(e.into()))
            .await
            .expect("operator socket");
        if post(&st, "/api/flight/emergency", &json_bearer()).await == 202 {
            accepted += 1;
        }
    }
    let (sent, closed_with) = tokio::time::timeout(GUARD, flooding)
        .await
        .expect("the flood ends")
        .expect("flood task");
    println!("flood: {sent} messages, closed with {closed_with:?}; emergencies accepted {accepted}/{TRIES}");
    assert_eq!(
        closed_with,
        Some(1008),
        "the flooding socket is closed as a policy violation"
    );
    assert_eq!(accepted, TRIES);
    st.wait_state("motors cut", |s| s["state"] == "emergency")
        .await;
    // The operator's socket is still open and still gets telemetry.
    let more = tokio::time::timeout(GUARD, operator.next())
        .await
        .expect("telemetry");
    assert!(matches!(more, Some(Ok(Message::Text(_)))), "{more:?}");
    st.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn idle_sockets_beyond_the_limit_do_not_lock_out_health() {
    let st = start_with(|cfg| {
        cfg.server.limits.max_connections = 32;
        cfg.server.limits.header_timeout_ms = 30_000;
    })
    .await;
    let mut idle = Vec::new();
    for _ in 0..200 {
        // Connected, then silent (some with half-sent headers): a crowd of idle sockets.
        if let Ok(mut s) = tokio::net::TcpStream::connect(st.addr).await {
            if idle.len() % 2 == 0 {
                drop(
                    s.write_all(b"GET /api/health HTTP/1.1\r\nHost: x\r\n")
                        .await,
                );
            }
            idle.push(s);
        }
    }
    for _ in 0..10 {
        let health = tokio::time::timeout(GUARD, request(st.addr, "GET", "/api/health", &[], b""))
            .await
            .expect("health answers")
            .expect("health");
        assert_eq!(health.status, 200);
    }
    // Most of the crowd was dropped or refused: at most the limit is held open.
    let mut open = 0;
    for s in &mut idle {
        let mut buf = [0u8; 1];
        // Nothing to read yet (the peek times out): still open.
        let alive = tokio::time::timeout(Duration::from_millis(5), s.peek(&mut buf))
            .await
            .is_err();
        open += usize::from(alive);
    }
    println!("idle sockets still open: {open} of {}", idle.len());
    assert!(open <= 32, "{open} idle sockets held");
    st.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn half_sent_headers_are_not_held() {
    let st = start_with(|cfg| cfg.server.limits.header_timeout_ms = 300).await;
    let mut s = tokio::net::TcpStream::connect(st.addr)
        .await
        .expect("connect");
    s.write_all(b"GET /api/health HTTP/1.1\r\nHost: x\r\n")
        .await
        .expect("write");
    let mut buf = Vec::new();
    // The read ends (EOF or reset) only when the station closes the connection.
    let _closed = tokio::time::timeout(
        GUARD,
        tokio::io::AsyncReadExt::read_to_end(&mut s, &mut buf),
    )
    .await
    .expect("the station closes the connection");
    let text = String::from_utf8_lossy(&buf);
    assert!(
        !text.contains("\"status\":\"ok\""),
        "no answer to a request never finished: {text}"
    );
    st.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn tls_serves_https_with_the_generated_certificate_and_secure_cookies() {
    use rustls::pki_types::pem::PemObject;
    use rustls::pki_types::{CertificateDer, ServerName};
    use tokio::io::AsyncReadExt;

    let st = start_with(|cfg| cfg.server.tls.enabled = true).await;
    let cert = st.certificate().expect("a certificate").clone();
    assert!(cert.generated, "generated at the first start");
    let mut roots = rustls::RootCertStore::empty();
    for c in CertificateDer::pem_file_iter(&cert.path).expect("pem") {
        roots.add(c.expect("certificate")).expect("trusted");
    }
    let provider = std::sync::Arc::new(pursuit_server::tls::ring_provider());
    let client = rustls::ClientConfig::builder_with_provider(provider)
        .with_safe_default_protocol_versions()
        .unwrap()
        .with_root_certificates(roots)
        .with_no_client_auth();
    let connector = tokio_rustls::TlsConnector::from(std::sync::Arc::new(client));
    let body = format!(r#"{{"token":"{}"}}"#, pursuit_gcs::station::TOKEN);
    let login = format!(
        "POST /api/login HTTP/1.1\r\nHost: {a}\r\nOrigin: https://{a}\r\n\
         Content-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len(),
        a = st.addr,
    );
    let tcp = tokio::net::TcpStream::connect(st.addr).await.expect("tcp");
    let name = ServerName::IpAddress(st.addr.ip().into());
    let mut tls = connector.connect(name, tcp).await.expect("TLS handshake");
    tls.write_all(login.as_bytes()).await.expect("send");
    let mut answer = String::new();
    drop(tls.read_to_string(&mut answer).await);
    assert!(answer.starts_with("HTTP/1.1 200"), "{answer}");
    let cookie = answer
        .lines()
        .find(|l| l.to_ascii_lowercase().starts_with("set-cookie:"))
        .expect("a cookie");
    assert!(
        cookie.contains("Secure") && cookie.contains("HttpOnly"),
        "{cookie}"
    );
    // Plain HTTP to the TLS port gets no answer.
    let plain = tokio::time::timeout(GUARD, request(st.addr, "GET", "/api/health", &[], b"")).await;
    assert!(
        !matches!(plain, Ok(Ok(ref r)) if r.status == 200),
        "{plain:?}"
    );
    st.stop().await;
}
