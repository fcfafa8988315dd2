//! TTT — tiered-template tracking (vision.md §3).
//!
//! Templates live in three tiers (1 stable, 2 unstable, 3 temporary). Each
//! frame: [`detect`] every tier, apply the [`policy`] tables to decide which
//! tier gets a new template ([`update`]) and which tier's region is the
//! output. [`Ttt`] implements [`crate::tracker::Tracker`]; [`variants`] names
//! the faithful references and the improved versions, of which
//! [`adaptive`] (the station default) replaces the tier policy by a stable
//! plus a blended template, a fg/bg colour model, a motion prior and a scale search.

pub mod adaptive;
pub mod config;
pub mod detect;
pub mod policy;
pub mod synthetic;
pub mod template;
pub mod tracker;
pub mod update;
pub mod variants;

pub use config::TttConfig;
pub use detect::{match_template, MatchResult};
pub use tracker::Ttt;
