//! Starting a whole station for a test: the real in-process simulator on
//! OS-assigned loopback ports, the real link over the wire, the HTTP server on
//! a free loopback port, a fresh data directory.

use std::net::SocketAddr;

use pursuit_server::config::Config;
use pursuit_server::launch::{launch, Running};

/// The token every test station uses.
pub const TOKEN: &str = "e2e-test-token";

/// A running station and what a client needs to reach it.
pub struct TestStation {
    /// HTTP address (127.0.0.1, free port).
    pub addr: SocketAddr,
    running: Running,
    _data: tempfile::TempDir,
}

/// Starts a station with the simulator.
pub async fn start() -> TestStation {
    let data = tempfile::tempdir().expect("temp dir");
    let mut cfg = Config::default();
    cfg.server.listen = "127.0.0.1:0".parse().expect("addr");
    cfg.server.data_dir = data.path().to_path_buf();
    cfg.sim.enabled = true;
    let running = launch(cfg, Some(TOKEN.to_owned()))
        .await
        .expect("station starts");
    TestStation {
        addr: running.local_addr,
        running,
        _data: data,
    }
}

impl TestStation {
    /// `Authorization: Bearer` header for [`TOKEN`].
    pub fn bearer() -> (&'static str, String) {
        ("Authorization", format!("Bearer {TOKEN}"))
    }

    /// Stops the server, the station, the link and the simulator.
    pub async fn stop(self) {
        self.running.shutdown().await;
    }
}
