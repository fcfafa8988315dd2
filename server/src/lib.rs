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
#![deny(missing_docs)]

pub mod app;
pub mod auth;
pub mod bench;
pub mod channels;
pub mod command;
pub mod config;
pub mod eval;
pub mod hud;
pub mod launch;
pub mod mail;
pub mod mission;
pub mod pursuit;
pub mod telemetry;
