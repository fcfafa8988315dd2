//! # pursuit-drone — the AR.Drone 2.0 side of Pursuit GCS
//!
//! Everything between the pursuit loop and the quadrotor: the wire protocol
//! (`protocol`: AT commands, navdata, PaVE video framing), the async link that
//! speaks it (`link`), a simulator that is a separate peer on the same wire
//! (`sim`), and the pure flight logic that turns what the camera sees into
//! motion (`control`, `mapping`, `autopilot`, `manual`, `text`, `failsafe`).
//!
//! Key design decision: the flight logic and the codec are pure, synchronous
//! and free of OpenCV, so they are unit-tested and fuzzed in isolation; only
//! the `runtime` feature (link, simulator, H.264) brings in tokio, openh264
//! and OpenCV. Design notes: `docs/drone.md`.
//!
//! Citations such as `drone.md §4.6` in this crate's comments refer to the design notes in
//! the repository's `docs/` folder (`docs/drone.md`, section 4.6).
#![deny(missing_docs)]

pub mod autopilot;
pub mod command;
pub mod control;
pub mod failsafe;
pub mod manual;
pub mod mapping;
pub mod protocol;
pub mod text;

#[cfg(feature = "runtime")]
pub mod link;
#[cfg(feature = "runtime")]
pub mod sim;
#[cfg(feature = "runtime")]
pub mod video;
