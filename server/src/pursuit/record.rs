//! One record per processed frame, for whoever scores or times the loop (missions score
//! every frame against the simulator's truth by PaVE frame number, evaluation.md
//! `pursuit mission`; the latency bench times a frame's arrival to the order it caused).

use std::time::Instant;

use opencv::core::Rect;
use pursuit_drone::autopilot::{Order, Phase};

use super::core::Tracked;

/// What the loop did with one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameRecord {
    /// PaVE frame number of the frame (the simulator's truth is keyed by it).
    pub frame_number: u32,
    /// When the link had decoded the frame.
    pub received: Instant,
    /// When the frame's order was handed to the link.
    pub ordered: Instant,
    /// Loop clock at the tick, ms (the drone's clock when `TaskConfig::time_scale` is set).
    pub t_ms: u64,
    /// The order sent for this frame.
    pub order: Order,
    /// The target in this frame, if one is locked.
    pub tracked: Option<Tracked>,
    /// The box an acquisition on this frame seeded the tracker with.
    pub locked_on: Option<Rect>,
    /// Estimated distance D to the target, m, when seen (drone.md §4.1).
    pub distance_m: Option<f64>,
    /// Autopilot phase after the tick.
    pub phase: Phase,
}
