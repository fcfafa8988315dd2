//! `[server.limits]`, `[server.sessions]`, `[server.shutdown]`: what keeps one client, an idle
//! crowd or a stop from hurting the flight (gcs.md §5).

use std::time::Duration;

use serde::{Deserialize, Serialize};

use crate::auth::SessionPolicy;

/// `[server.limits]`: connections and timeouts.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ConnectionLimits {
    /// Connections served at once; beyond it new connections are closed at once, so idle
    /// sockets cannot exhaust the file limit and lock everyone out.
    pub max_connections: usize,
    /// A connection must send its request headers within this many ms (also between two
    /// requests on a kept-alive connection): half-sent headers are not held.
    pub header_timeout_ms: u64,
    /// A request (not a stream) must be answered within this many ms, else 408.
    pub request_timeout_ms: u64,
}

impl Default for ConnectionLimits {
    /// 512 connections (50 viewers with video and WebSocket each leave ample room), headers in
    /// 5 s, answers in 30 s (a photo analysis takes well under that).
    fn default() -> Self {
        Self {
            max_connections: 512,
            header_timeout_ms: 5_000,
            request_timeout_ms: 30_000,
        }
    }
}

/// `[server.sessions]`: how long a browser session lives.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SessionConfig {
    /// Ends after this many seconds without a request or an open stream.
    pub idle_s: u64,
    /// Ends this many seconds after login.
    pub absolute_s: u64,
}

impl Default for SessionConfig {
    fn default() -> Self {
        let p = SessionPolicy::default();
        Self {
            idle_s: p.idle.as_secs(),
            absolute_s: p.absolute.as_secs(),
        }
    }
}

impl SessionConfig {
    /// The policy the verifier applies (at least one second each).
    pub fn policy(&self) -> SessionPolicy {
        SessionPolicy {
            idle: Duration::from_secs(self.idle_s.max(1)),
            absolute: Duration::from_secs(self.absolute_s.max(1)),
        }
    }
}

/// What the station commands a flying drone when it is stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WhenFlying {
    /// Land now (the default: nobody is left to fly it).
    Land,
    /// Hover (the drone's own failsafe lands it when the link goes quiet).
    Hover,
}

/// `[server.shutdown]`: SIGTERM / SIGINT.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ShutdownConfig {
    /// The order for a drone that is flying.
    pub when_flying: WhenFlying,
    /// How long to wait for the link to confirm that order, ms.
    pub confirm_ms: u64,
    /// How long open requests and streams get to finish, ms.
    pub drain_ms: u64,
}

impl Default for ShutdownConfig {
    /// Land, wait up to 2 s for the drone to report it, give clients 0.5 s: the whole stop
    /// stays within 3 s.
    fn default() -> Self {
        Self {
            when_flying: WhenFlying::Land,
            confirm_ms: 2_000,
            drain_ms: 500,
        }
    }
}
