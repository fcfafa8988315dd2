//! # pursuit-server — the Pursuit ground station
//!
//! Wires the libraries together: the axum app (HTTP API, MJPEG, WebSocket, the
//! embedded web UI), the pursuit loop, the email trigger and the evaluation
//! harnesses behind `pursuit eval`. The `pursuit` binary (src/main.rs) is a thin
//! clap front end over this library, so the end-to-end tests drive the same code.
#![deny(missing_docs)]

pub mod eval;
