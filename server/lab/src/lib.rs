//! # pursuit-lab — evaluation, benchmarks and scored missions
//!
//! The research side of Pursuit GCS, kept apart from the station by a crate boundary: this
//! crate depends on the station (`pursuit-server`) and the libraries, never the other way
//! round, so nothing here can reach the control loop. It holds the harnesses behind
//! `pursuit eval` (colour, detect, track; evaluation.md), `pursuit bench` (the station's
//! per-frame loop timed stage by stage) and `pursuit mission` (closed-loop scenarios in the
//! simulator, scored; evaluation.md §4), with their JSON reports, progress bars and plots.
//!
//! Citations such as `evaluation.md §3` refer to the design notes in the repository's
//! `docs/` folder.
#![deny(missing_docs)]

pub mod bench;
pub mod eval;
pub mod mission;
pub mod stats;
