//! TTT — tiered-template tracking (vision.md §3), as two trackers behind
//! [`crate::tracker::Tracker`]:
//!
//! - [`Tiered`] ([`tiered`]): the thesis method exactly as specified — templates in three
//!   tiers (1 stable, 2 unstable, 3 temporary); each frame [`detect`] every tier, apply the
//!   [`policy`] tables to decide which tier gets a new template ([`update`]) and which
//!   tier's region is the output. `ttt` and `ttt111` are its two capacities.
//! - [`Adaptive`] ([`adaptive`], vision.md §3.5): the improved tracker the station flies
//!   with — a stable plus a blended template, a fg/bg colour model, a motion prior and a
//!   scale search.
//!
//! [`variants`] is the catalogue of named trackers (`pursuit eval track`).

pub mod adaptive;
pub mod config;
pub mod detect;
pub mod policy;
pub mod synthetic;
pub mod template;
pub mod tiered;
pub mod update;
pub mod variants;

pub use adaptive::config::AdaptiveConfig;
pub use adaptive::Adaptive;
pub use config::TttConfig;
pub use detect::{match_template, MatchResult};
pub use tiered::Tiered;
