//! # pursuit-server — the Pursuit ground station
//!
//! Wires the libraries together: the axum app (HTTP API, MJPEG, WebSocket, the
//! embedded web UI), the pursuit loop, the email trigger and the evaluation
//! harnesses behind `pursuit eval`. The `pursuit` binary (src/main.rs) is a thin
//! clap front end over this library, so the end-to-end tests drive the same code.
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
pub mod bench;
pub mod channels;
pub mod command;
pub mod config;
pub mod eval;
pub mod http;
pub mod hud;
pub mod launch;
pub mod mail;
pub mod mission;
pub mod pursuit;
pub mod recorder;
pub mod sim_place;
pub mod telemetry;
pub mod tls;
