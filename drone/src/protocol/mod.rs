//! AR.Drone 2.0 wire protocol codec (drone.md §1): AT commands, navdata, PaVE.
//!
//! Pure and synchronous: no sockets, no clocks of its own, no OpenCV. Both
//! directions of every message are here, because the link (GCS side) encodes
//! what the simulator (drone side) parses and vice versa; the simulator must be
//! byte-compatible with a real drone, so the encoders use the official sizes and
//! layouts and the decoders are checked against real captures
//! (`shared/data/ardrone`). Decoders return typed errors and never panic.

pub mod at;
mod bytes;
pub mod error;
pub mod navdata;
pub mod pave;
pub mod seq;

pub use error::{AtError, NavdataError, PaveError};
