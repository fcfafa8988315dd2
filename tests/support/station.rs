//! Starting a whole station for a test: the real in-process simulator on
//! OS-assigned loopback ports, the real link over the wire, the HTTP server on
//! a free loopback port, a fresh data directory.

use std::net::SocketAddr;

use pursuit_server::config::Config;
use pursuit_server::launch::{launch_recorded, Running};
use pursuit_server::pursuit::record::FrameRecord;
use tokio::sync::mpsc::{unbounded_channel, UnboundedReceiver};
use tokio_tungstenite::tungstenite::client::IntoClientRequest;

/// A client's end of the station's `/ws`.
pub type Ws =
    tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>;

/// The token every test station uses.
pub const TOKEN: &str = "e2e-test-token-16chars";

/// A running station and what a client needs to reach it.
pub struct TestStation {
    /// HTTP address (127.0.0.1, free port).
    pub addr: SocketAddr,
    running: Running,
    _data: tempfile::TempDir,
}

/// Starts a station with the simulator.
pub async fn start() -> TestStation {
    start_with(|_| {}).await
}

/// Starts a station with the simulator and the configuration changed by `tweak`
/// (listen address and data directory are the test's own).
pub async fn start_with(tweak: impl FnOnce(&mut Config)) -> TestStation {
    start_inner(tempfile::tempdir().expect("temp dir"), tweak, None).await
}

/// [`start_with`] on a data directory the test already has (e.g. a restart that must find
/// the previous run's files).
pub async fn start_in(data: tempfile::TempDir, tweak: impl FnOnce(&mut Config)) -> TestStation {
    start_inner(data, tweak, None).await
}

/// [`start_with`], also returning the loop's record of every processed frame (to score the
/// station against the simulator's ground truth, as the missions do).
pub async fn start_recorded(
    tweak: impl FnOnce(&mut Config),
) -> (TestStation, UnboundedReceiver<FrameRecord>) {
    let (tx, rx) = unbounded_channel();
    let data = tempfile::tempdir().expect("temp dir");
    (start_inner(data, tweak, Some(tx)).await, rx)
}

async fn start_inner(
    data: tempfile::TempDir,
    tweak: impl FnOnce(&mut Config),
    records: Option<tokio::sync::mpsc::UnboundedSender<FrameRecord>>,
) -> TestStation {
    let mut cfg = Config::default();
    tweak(&mut cfg);
    cfg.server.listen = "127.0.0.1:0".parse().expect("addr");
    cfg.server.data_dir = data.path().to_path_buf();
    cfg.sim.enabled = true;
    let running = launch_recorded(cfg, Some(TOKEN.to_owned()), records)
        .await
        .expect("station starts");
    TestStation {
        addr: running.local_addr,
        running,
        _data: data,
    }
}

impl TestStation {
    /// The TLS certificate, when the station serves HTTPS.
    pub fn certificate(&self) -> Option<&pursuit_server::launch::Certificate> {
        self.running.certificate.as_ref()
    }

    /// The running station (its in-process simulator: `running().sim_handle()`).
    pub fn running(&self) -> &Running {
        &self.running
    }

    /// `Authorization: Bearer` header for [`TOKEN`].
    pub fn bearer() -> (&'static str, String) {
        ("Authorization", format!("Bearer {TOKEN}"))
    }

    /// GET `path` with the bearer token, as JSON (panics on a non-JSON answer).
    pub async fn get_json(&self, path: &str) -> serde_json::Value {
        let (n, v) = Self::bearer();
        crate::http::request(self.addr, "GET", path, &[(n, &v)], b"")
            .await
            .expect("request")
            .json()
    }

    /// A JSON request with the bearer token.
    pub async fn send_json(&self, method: &str, path: &str, body: &str) -> crate::http::Response {
        let (n, v) = Self::bearer();
        let headers = [(n, v.as_str()), ("Content-Type", "application/json")];
        crate::http::request(self.addr, method, path, &headers, body.as_bytes())
            .await
            .expect("request")
    }

    /// Sends `ACTD <cmd>` as a text command (`POST /api/command`) and asserts that the station
    /// accepted it (202), with its answer in the message when it did not.
    pub async fn command(&self, cmd: &str) {
        let r = self
            .send_json(
                "POST",
                "/api/command",
                &format!(r#"{{"text": "ACTD {cmd}"}}"#),
            )
            .await;
        assert_eq!(r.status, 202, "{cmd}: {}", String::from_utf8_lossy(&r.body));
    }

    /// Opens `/ws` with the bearer token, as the operator's browser does.
    pub async fn ws(&self) -> Ws {
        let (_, v) = Self::bearer();
        let mut req = format!("ws://{}/ws", self.addr)
            .into_client_request()
            .expect("ws request");
        req.headers_mut()
            .insert("Authorization", v.parse().expect("header"));
        tokio_tungstenite::connect_async(req).await.expect("ws").0
    }

    /// Polls `GET /api/state` until `pred` holds (a generous guard against hanging; no rate
    /// is asserted) and returns that state.
    pub async fn wait_state(
        &self,
        what: &str,
        pred: impl Fn(&serde_json::Value) -> bool,
    ) -> serde_json::Value {
        let poll = async {
            loop {
                let s = self.get_json("/api/state").await;
                if pred(&s) {
                    return s;
                }
                tokio::time::sleep(std::time::Duration::from_millis(50)).await;
            }
        };
        tokio::time::timeout(std::time::Duration::from_secs(90), poll)
            .await
            .unwrap_or_else(|_| panic!("never saw: {what}"))
    }

    /// The simulator's true state (the station always runs the in-process simulator).
    pub fn sim(&self) -> pursuit_drone::sim::SimSnapshot {
        self.running
            .sim_snapshot()
            .expect("test stations run the simulator")
    }

    /// The station's data directory (recordings live in `recordings/` inside it).
    pub fn data_dir(&self) -> &std::path::Path {
        self._data.path()
    }

    /// Stops the server, the station, the link and the simulator.
    pub async fn stop(self) {
        self.running.shutdown().await;
    }

    /// Stops the station and hands back its data directory (for a restart with
    /// [`start_in`]).
    pub async fn stop_keep_data(self) -> tempfile::TempDir {
        self.running.shutdown().await;
        self._data
    }
}
