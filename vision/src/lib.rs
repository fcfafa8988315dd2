//! # pursuit-vision — what the station sees
//!
//! The vision methods of Pursuit GCS, restated from the source thesis in
//! `docs/vision.md`: colour models (`colour`: CCE, AMT, HPB), training-free
//! human detection (`ghd`), target acquisition (`acquire`), tiered-template tracking (`ttt`, behind the
//! `tracker::Tracker` trait together with OpenCV's trackers) and depth from a
//! calibrated focal length (`depth`).
//!
//! Key design decision: every function is pure, synchronous and deterministic
//! over OpenCV `Mat`s (BGR 8-bit in, RGB maths in [0, 1]); no I/O, no async, no
//! global state, so the pursuit loop can run it on a blocking thread and the
//! evaluation tools can run it on files.
//!
//! Citations such as `vision.md §2.2` in this crate's comments refer to the design notes in
//! the repository's `docs/` folder (`docs/vision.md`, section 2.2).
#![deny(missing_docs)]

pub mod acquire;
pub mod colour;
pub mod depth;
pub mod ghd;
pub mod tracker;
pub mod ttt;
