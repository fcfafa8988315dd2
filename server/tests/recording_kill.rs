//! SIGKILL during a recording (gcs.md §4 "a crash leaves a playable prefix"): a real
//! `pursuit serve` child records video and blackbox and is killed with SIGKILL; ffprobe still
//! decodes the fragments written before the kill, and `pursuit replay` still reads the
//! blackbox up to its last complete record. Loopback only; counts, no timing.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const TOKEN: &str = "kill-test-token-0001";

/// One HTTP/1.1 request with the bearer token; (status, body).
fn http(addr: SocketAddr, method: &str, path: &str, body: &str) -> Option<(u16, String)> {
    let mut s = TcpStream::connect_timeout(&addr, Duration::from_secs(2)).ok()?;
    s.set_read_timeout(Some(Duration::from_secs(10))).ok()?;
    let req = format!(
        "{method} {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\
         Authorization: Bearer {TOKEN}\r\nContent-Type: application/json\r\n\
         Content-Length: {}\r\n\r\n{body}",
        body.len()
    );
    s.write_all(req.as_bytes()).ok()?;
    let mut out = String::new();
    s.read_to_string(&mut out).ok()?;
    let status = out.split_whitespace().nth(1)?.parse().ok()?;
    let body = out.split_once("\r\n\r\n").map(|(_, b)| b.to_owned())?;
    Some((status, body))
}

fn state(addr: SocketAddr) -> Option<serde_json::Value> {
    let (status, body) = http(addr, "GET", "/api/state", "")?;
    (status == 200)
        .then(|| serde_json::from_str(&body).ok())
        .flatten()
}

/// Polls until `pred` holds on `/api/state` (a guard against hanging, not a timing check).
fn wait(addr: SocketAddr, what: &str, pred: impl Fn(&serde_json::Value) -> bool) {
    let until = Instant::now() + Duration::from_secs(120);
    while Instant::now() < until {
        if state(addr).is_some_and(|s| pred(&s)) {
            return;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    panic!("never saw: {what}");
}

struct Station(Child);

impl Drop for Station {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .unwrap_or_else(|e| panic!("no free port: {e}"))
}

fn ffprobe_frames(file: &Path) -> u64 {
    let out = Command::new("ffprobe")
        .args(["-v", "error", "-count_frames", "-select_streams", "v:0"])
        .args(["-show_entries", "stream=nb_read_frames", "-of", "csv=p=0"])
        .arg(file)
        .output()
        .unwrap_or_else(|e| panic!("ffprobe missing ({e}): run `make deps` (Debian ffmpeg)"));
    assert!(
        out.status.success(),
        "ffprobe {}: {}",
        file.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout)
        .trim()
        .parse()
        .unwrap_or_else(|e| panic!("ffprobe count: {e}"))
}

#[test]
fn a_killed_station_leaves_playable_video_and_a_replayable_blackbox() {
    let data = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let addr: SocketAddr = ([127, 0, 0, 1], free_port()).into();
    let child = Command::new(env!("CARGO_BIN_EXE_pursuit"))
        .args(["serve", "--sim", "--listen", &addr.to_string()])
        .env("PURSUIT_TOKEN", TOKEN)
        .env("PURSUIT_SERVER__DATA_DIR", data.path())
        .env("PURSUIT_RECORDINGS__FRAGMENT_MS", "500")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap_or_else(|e| panic!("spawn pursuit serve: {e}"));
    let mut station = Station(child);
    wait(addr, "frames flowing", |s| {
        s["loop"]["frames"].as_u64() > Some(5)
    });
    for cmd in ["RECV", "RECB"] {
        let r = http(
            addr,
            "POST",
            "/api/command",
            &format!(r#"{{"text": "ACTD {cmd}"}}"#),
        );
        assert_eq!(r.map(|r| r.0), Some(202), "{cmd}");
    }
    wait(addr, "recording", |s| {
        s["recording"]["video"] == true && s["recording"]["trajectory"] == true
    });
    let f0 = state(addr)
        .and_then(|s| s["loop"]["frames"].as_u64())
        .unwrap_or(0);
    wait(addr, "90 frames recorded", |s| {
        s["loop"]["frames"].as_u64() > Some(f0 + 90)
    });
    // SIGKILL: nothing is finalised.
    station.0.kill().unwrap_or_else(|e| panic!("kill: {e}"));
    let _ = station.0.wait();

    let root = data.path().join("recordings");
    let dirs: Vec<_> = std::fs::read_dir(&root)
        .unwrap_or_else(|e| panic!("{}: {e}", root.display()))
        .filter_map(Result::ok)
        .map(|e| e.path())
        .collect();
    assert_eq!(dirs.len(), 1, "{dirs:?}");
    let dir = &dirs[0];
    let annotated = ffprobe_frames(&dir.join("video.mp4"));
    let raw = ffprobe_frames(&dir.join("video_raw.mp4"));
    assert!(annotated > 0 && raw > 0, "annotated {annotated}, raw {raw}");

    let out = Command::new(env!("CARGO_BIN_EXE_pursuit"))
        .arg("replay")
        .arg(dir)
        .output()
        .unwrap_or_else(|e| panic!("replay: {e}"));
    assert!(
        out.status.success(),
        "replay failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value =
        serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("replay JSON: {e}"));
    assert!(report["frames"].as_u64() > Some(30), "{report}");
    assert!(report["orders_equal_share"].as_f64().is_some(), "{report}");
    assert!(report["box_iou_mean"].as_f64().is_some(), "{report}");
}
