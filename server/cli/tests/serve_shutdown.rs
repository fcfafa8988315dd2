//! `pursuit serve` stopped by SIGTERM (gcs.md §5): with an MJPEG viewer and a WebSocket client
//! connected, while the drone flies. The simulator runs as its own process (`pursuit sim` on a
//! loopback address of its own), so what it saw is read from its navdata after the station is
//! gone: the drone landed, which it only does when told (on a silent link it hovers).
//! Loopback only; the elapsed time is printed, a generous guard only catches a hang.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{SocketAddr, TcpStream, UdpSocket};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use pursuit_drone::protocol::navdata;

const TOKEN: &str = "shutdown-test-token-0001";

/// Kills the child when the test ends, pass or fail.
struct Proc(Child);

impl Drop for Proc {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn pursuit() -> Command {
    Command::new(env!("CARGO_BIN_EXE_pursuit"))
}

/// One HTTP/1.1 request (Connection: close), the whole answer as text.
fn http(addr: SocketAddr, method: &str, path: &str, body: &str) -> String {
    let mut s = TcpStream::connect(addr).expect("connect");
    s.set_read_timeout(Some(Duration::from_secs(30))).unwrap();
    let req = format!(
        "{method} {path} HTTP/1.1\r\nHost: {addr}\r\nAuthorization: Bearer {TOKEN}\r\n\
         Content-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    );
    s.write_all(req.as_bytes()).expect("send");
    let mut out = String::new();
    drop(s.read_to_string(&mut out));
    out
}

/// Opens a long-lived request and reads until `marker` arrived (the stream is live).
fn open_stream(addr: SocketAddr, head: &str, marker: &str) -> TcpStream {
    let mut s = TcpStream::connect(addr).expect("connect");
    s.set_read_timeout(Some(Duration::from_secs(30))).unwrap();
    s.write_all(head.as_bytes()).expect("send");
    let mut seen = Vec::new();
    let mut buf = [0u8; 4096];
    while !String::from_utf8_lossy(&seen).contains(marker) {
        let n = s.read(&mut buf).expect("stream data");
        assert!(
            n > 0,
            "stream closed early: {}",
            String::from_utf8_lossy(&seen)
        );
        seen.extend_from_slice(&buf[..n]);
    }
    s
}

/// The drone's flying bit as the simulator reports it to a fresh navdata client.
fn sim_flying(sim_ip: &str) -> bool {
    let sock = UdpSocket::bind("127.0.0.1:0").expect("udp");
    sock.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    sock.send_to(&[1, 0, 0, 0], (sim_ip, 5554))
        .expect("navdata hello");
    let mut buf = [0u8; 4096];
    loop {
        let (n, _) = sock
            .recv_from(&mut buf)
            .expect("navdata from the simulator");
        if let Ok(p) = navdata::parse(&buf[..n]) {
            return p.state.flying();
        }
    }
}

/// A loopback address whose drone ports are free (another simulator on the same address
/// would answer in this one's place).
fn free_sim_ip() -> String {
    (0..50)
        .map(|i| format!("127.0.0.{}", 150 + (std::process::id() + i) % 50))
        .find(|ip| {
            UdpSocket::bind((ip.as_str(), 5556)).is_ok()
                && std::net::TcpListener::bind((ip.as_str(), 5555)).is_ok()
        })
        .expect("a free loopback address for the simulator")
}

fn until(what: &str, mut pred: impl FnMut() -> bool) {
    let t0 = Instant::now();
    while !pred() {
        assert!(t0.elapsed() < Duration::from_secs(90), "never saw: {what}");
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[test]
fn sigterm_with_viewers_lands_the_drone_and_exits() {
    let sim_ip = free_sim_ip();
    let mut sim = Proc(
        pursuit()
            .args(["sim", "--bind", &sim_ip])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("start pursuit sim"),
    );
    until("the simulator's video port", || {
        TcpStream::connect((sim_ip.as_str(), 5555)).is_ok()
    });
    assert!(
        sim.0.try_wait().expect("sim status").is_none(),
        "the simulator exited"
    );
    let data = tempfile::tempdir().unwrap();
    let mut station = Proc(
        pursuit()
            .args(["serve", "--drone", &sim_ip, "--listen", "127.0.0.1:0"])
            .env("PURSUIT_TOKEN", TOKEN)
            .env("PURSUIT_SERVER__DATA_DIR", data.path())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("start pursuit serve"),
    );
    // Read stdout to its end on a thread of its own: a closed pipe would kill the station.
    let stdout = BufReader::new(station.0.stdout.take().unwrap());
    let (lines_tx, lines) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in stdout.lines().map_while(Result::ok) {
            drop(lines_tx.send(line));
        }
    });
    let mut printed = Vec::new();
    let url = loop {
        let line = lines
            .recv_timeout(Duration::from_secs(90))
            .expect("the URL is printed");
        printed.push(line.clone());
        if let Some(url) = line.strip_prefix("Open: http://") {
            break url.to_owned();
        }
    };
    let addr: SocketAddr = url.trim_end_matches('/').parse().expect("address");

    until("landed with navdata", || {
        http(addr, "GET", "/api/state", "").contains("\"state\":\"landed\"")
    });
    // A take-off the failsafe refuses (navdata a moment stale on a loaded machine) raises an
    // alert and is not retried by the station: like an operator, press again while landed.
    let mut last = String::new();
    let mut pressed = Instant::now() - Duration::from_secs(10);
    let t0 = Instant::now();
    while !last.contains("\"state\":\"hovering\"") {
        assert!(
            t0.elapsed() < Duration::from_secs(90),
            "never hovering; last state: {last}"
        );
        if pressed.elapsed() > Duration::from_secs(3) && last.contains("\"state\":\"landed\"")
            || last.is_empty()
        {
            let r = http(addr, "POST", "/api/flight/takeoff", "{}");
            assert!(r.starts_with("HTTP/1.1 202"), "{r}");
            pressed = Instant::now();
        }
        std::thread::sleep(Duration::from_millis(50));
        last = http(addr, "GET", "/api/state", "");
    }

    let auth = format!("Host: {addr}\r\nAuthorization: Bearer {TOKEN}\r\n");
    let _viewer = open_stream(
        addr,
        &format!("GET /video.mjpeg HTTP/1.1\r\n{auth}\r\n"),
        "image/jpeg",
    );
    let _socket = open_stream(
        addr,
        &format!(
            "GET /ws HTTP/1.1\r\n{auth}Upgrade: websocket\r\nConnection: Upgrade\r\n\
             Sec-WebSocket-Version: 13\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n\r\n"
        ),
        "101 Switching Protocols",
    );

    let t0 = Instant::now();
    let kill = Command::new("kill")
        .args(["-TERM", &station.0.id().to_string()])
        .status()
        .expect("kill");
    assert!(kill.success());
    let status = loop {
        if let Some(s) = station.0.try_wait().expect("wait") {
            break s;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(30),
            "the station still runs 30 s after SIGTERM"
        );
        std::thread::sleep(Duration::from_millis(10));
    };
    println!("station exited {status} {:?} after SIGTERM", t0.elapsed());
    printed.extend(lines.try_iter());
    assert!(
        printed.iter().any(|l| l.starts_with("Access token:")),
        "{printed:?}"
    );
    assert!(
        !printed.iter().any(|l| l.contains(TOKEN)),
        "a given token is never printed: {printed:?}"
    );
    assert!(status.success(), "{status}");
    until("the simulator's drone on the ground", || {
        !sim_flying(&sim_ip)
    });
}
