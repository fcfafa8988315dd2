//! # pursuit-server — the Pursuit ground station
//!
//! Wires the libraries together: the axum app (HTTP API, MJPEG, WebSocket, the
//! embedded web UI), the pursuit loop, the recorder, the email trigger and the simulator
//! placement. The station depends on no evaluation, benchmark or mission-scoring code: that is the lab
//! (`server/lab`, crate `pursuit-lab`), which depends on this crate. The `pursuit` binary
//! (`server/cli`) is a thin clap front end over both, so the end-to-end tests drive the
//! same code the user runs.
//!
//! Station data flow (architecture.md): `drone::link` → [`pursuit`] loop (vision,
//! flight logic, HUD, JPEG, status) → [`channels`] (telemetry, commands) → [`app`]
//! (HTTP, MJPEG, WebSocket).
//!
//! Citations such as `gcs.md §5` in this crate's comments refer to the design notes in the
//! repository's `docs/` folder (`docs/gcs.md`, section 5).
#![deny(missing_docs)]

pub mod app;
pub mod auth;
pub mod channels;
mod clock;
pub mod command;
pub mod config;
pub mod encode;
pub mod http;
pub mod hud;
pub mod launch;
pub mod mail;
pub mod pursuit;
pub mod recorder;
pub mod sim_place;
pub mod telemetry;
pub mod tls;
