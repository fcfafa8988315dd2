//! The pursuit loop (architecture.md data flow): photo → acquisition → tracking →
//! flight logic → one link order per frame.
//!
//! [`core::PursuitCore`] is the whole mission, synchronous and headless, so it is tested on
//! constructed frames and reused by missions and benchmarks; the async task that feeds it from
//! the link runs it on its own blocking thread (vision never runs on the executor), and the
//! core hands its GHD jobs (refresh, acquisition) to a thread of their own ([`ghd_worker`]),
//! so a detection (≈ 50 ms on a live frame, `ghd-frames` in docs/results.md) never holds
//! back a PCMD.

pub mod acquirer;
pub mod annotate;
pub mod config;
pub mod core;
pub mod ghd_worker;
pub mod inputs;
pub mod priority;
pub mod record;
pub mod request;
pub mod status;
pub mod task;

pub use self::config::PursuitConfig;
pub use self::core::{
    Acquirer, CoreError, JournalEntry, PursuitCore, StationGhd, Step, StepTimes, Tracked,
};
