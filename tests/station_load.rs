//! The security battery with figures (gcs.md §5), for the closing report — measured, never
//! asserted: `cargo test --release --test station_load -- --ignored --nocapture`. The loop's
//! frame rate is read from `/api/state` (`loop.frames`) idle and under each load; the
//! station runs in this process, so its CPU and peak RSS are this process's.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use pursuit_gcs::http::{multipart, request, stream, upload};
use pursuit_gcs::station::{start_with, TestStation};

const WINDOW: Duration = Duration::from_secs(6);

async fn frames(st: &TestStation) -> u64 {
    st.get_json("/api/state").await["loop"]["frames"]
        .as_u64()
        .unwrap_or(0)
}

/// Loop frames per second over [`WINDOW`].
async fn fps(st: &TestStation) -> f64 {
    let (f0, t0) = (frames(st).await, Instant::now());
    tokio::time::sleep(WINDOW).await;
    (frames(st).await - f0) as f64 / t0.elapsed().as_secs_f64()
}

/// (user + system CPU seconds, peak RSS MB) of this process.
fn usage() -> (f64, f64) {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let fields: Vec<&str> = stat
        .rsplit(')')
        .next()
        .unwrap_or("")
        .split_whitespace()
        .collect();
    let ticks: f64 = fields.get(11..13).map_or(0.0, |f| {
        f.iter().filter_map(|v| v.parse::<f64>().ok()).sum()
    });
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let hwm_kb: f64 = status
        .lines()
        .find(|l| l.starts_with("VmHWM:"))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(0.0);
    (ticks / 100.0, hwm_kb / 1024.0)
}

/// Runs `load` in `n` tasks until the window is measured; the loop's fps meanwhile.
async fn under<F, Fut>(st: &TestStation, n: usize, load: F) -> f64
where
    F: Fn(std::net::SocketAddr) -> Fut + Clone + Send + 'static,
    Fut: std::future::Future<Output = ()> + Send,
{
    let stop = Arc::new(AtomicBool::new(false));
    let tasks: Vec<_> = (0..n)
        .map(|_| {
            let (stop, load, addr) = (stop.clone(), load.clone(), st.addr);
            tokio::spawn(async move {
                while !stop.load(Ordering::Relaxed) {
                    load(addr).await;
                }
            })
        })
        .collect();
    tokio::time::sleep(Duration::from_secs(1)).await;
    let loaded = fps(st).await;
    stop.store(true, Ordering::Relaxed);
    for t in tasks {
        t.abort();
    }
    loaded
}

/// A 40 Mpx PNG (one colour: a few kilobytes on the wire, 40 Mpx to decode).
fn big_png() -> Vec<u8> {
    let img = image::RgbImage::from_pixel(8000, 5000, image::Rgb([90, 120, 200]));
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png)
        .expect("png");
    out.into_inner()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
#[ignore = "a measurement for the report; run with --release -- --ignored --nocapture"]
async fn security_battery_figures() {
    let st = start_with(|cfg| {
        let l = &mut cfg.server.rate_limit;
        (l.command_burst, l.command_refill_ms) = (1_000_000, 1);
    })
    .await;
    st.wait_state("video flows", |s| s["loop"]["frames"].as_u64() > Some(30))
        .await;
    let (n, v) = TestStation::bearer();
    let auth = v.clone();
    let idle = fps(&st).await;
    println!("idle loop: {idle:.1} frames/s");

    let a = auth.clone();
    let map = under(&st, 4, move |addr| {
        let a = a.clone();
        async move {
            drop(
                request(
                    addr,
                    "GET",
                    "/api/map.png?size=1024",
                    &[("Authorization", &a)],
                    b"",
                )
                .await,
            );
        }
    })
    .await;
    println!(
        "map.png size=1024 x4 loops: {map:.1} frames/s, ratio {:.2}",
        map / idle
    );

    let png = Arc::new(big_png());
    let (c0, _) = usage();
    let a = auth.clone();
    let uploads = under(&st, 10, move |addr| {
        let (a, png) = (a.clone(), png.clone());
        async move {
            let (ctype, body) = multipart("photo", "big.png", "image/png", &png);
            let h = [
                ("Authorization", a.as_str()),
                ("Content-Type", ctype.as_str()),
            ];
            drop(upload(addr, "POST", "/api/target", &h, &body).await);
        }
    })
    .await;
    let (c1, rss) = usage();
    println!(
        "10 concurrent 40 Mpx uploads: {uploads:.1} frames/s, ratio {:.2}, CPU {:.0} %, peak RSS {rss:.0} MB",
        uploads / idle,
        100.0 * (c1 - c0) / (WINDOW.as_secs_f64() + 1.0)
    );

    let viewer_auth = [(n, v.as_str())];
    let viewers: Vec<_> =
        futures::future::join_all((0..50).map(|_| stream(st.addr, "/video.mjpeg", &viewer_auth)))
            .await;
    let mut sockets = Vec::new();
    for _ in 0..50 {
        let mut req =
            tokio_tungstenite::tungstenite::client::IntoClientRequest::into_client_request(
                format!("ws://{}/ws", st.addr),
            )
            .expect("ws request");
        req.headers_mut()
            .insert("Authorization", v.parse().expect("header"));
        if let Ok((ws, _)) = tokio_tungstenite::connect_async(req).await {
            sockets.push(ws);
        }
    }
    let readers: Vec<_> = viewers
        .into_iter()
        .flatten()
        .map(|mut s| {
            tokio::spawn(async move { while s.next_part("pursuitframe").await.is_ok() {} })
        })
        .collect();
    let ws_readers: Vec<_> = sockets
        .into_iter()
        .map(|mut ws| {
            tokio::spawn(async move {
                use futures::StreamExt;
                while let Some(Ok(_)) = ws.next().await {}
            })
        })
        .collect();
    let (c0, _) = usage();
    let t0 = Instant::now();
    let crowd = fps(&st).await;
    let (c1, rss) = usage();
    println!(
        "{} MJPEG + {} WS clients: {crowd:.1} frames/s, ratio {:.2}, CPU {:.0} %, peak RSS {rss:.0} MB",
        readers.len(),
        ws_readers.len(),
        crowd / idle,
        100.0 * (c1 - c0) / t0.elapsed().as_secs_f64()
    );
    for t in readers.into_iter().chain(ws_readers) {
        t.abort();
    }
    st.stop().await;
}
