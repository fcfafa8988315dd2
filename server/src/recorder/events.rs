//! What the loop and the link taps hand the recorder thread.

use std::time::Instant;

use opencv::core::Mat;
use pursuit_drone::command::Command;
use pursuit_drone::control::FlightInputs;
use pursuit_drone::link::{LinkCommand, Tapped, TappedFrame};
use serde::{Deserialize, Serialize};

/// The tracked box of a tick.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BoxRecord {
    /// `[x, y, w, h]`, frame pixels.
    #[serde(rename = "box")]
    pub bbox: [i32; 4],
    /// TTT tier, `None` when lost.
    pub tier: Option<u8>,
    /// Combined probability P.
    pub p: f64,
    /// Whether the target was found.
    pub found: bool,
}

/// One loop tick: the trajectory row and the station's decision (gcs.md §4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TickRecord {
    /// Loop ticks since the station started (frames + idle ticks).
    pub tick: u64,
    /// PaVE number of the frame of a frame tick, `None` for an idle tick.
    pub frame: Option<u32>,
    /// What the flight logic saw (the navdata of the moment in plain units).
    pub inputs: FlightInputs,
    /// Vertical speed from navdata, m/s.
    pub vz_mps: f64,
    /// Dead-reckoned position, m, and heading, degrees.
    pub pose: [f64; 4],
    /// Autopilot mode (telemetry name).
    pub mode: String,
    /// The order of the tick as the link command it maps to (drone.md §1.1: one order, one
    /// link command), so the record and the link cannot disagree on how an order is written.
    pub order: LinkCommand,
    /// The tracked target.
    pub tracked: Option<BoxRecord>,
    /// Estimated distance to the target, m.
    pub distance_m: Option<f64>,
    /// Estimated target position on the map, m.
    pub target_xy: Option<[f64; 2]>,
    /// Finished GHD results this frame took (replay lands them on the same frame).
    pub landed: u32,
}

/// An input that changed the mission between ticks (see [`crate::pursuit::JournalEntry`]).
#[derive(Debug)]
pub enum JournalRecord {
    /// A new target photo (BGR).
    Target(Mat),
    /// The target was dropped.
    ClearTarget,
    /// Commands of one tick and the loop clock, ms.
    Commands(Vec<Command>, u64),
    /// A new focal length, px.
    FocalPx(f64),
}

/// Data for an open recording; dropped (and counted) when the queue is full.
#[derive(Debug)]
pub enum Data {
    /// One loop tick.
    Tick(Box<TickRecord>, Instant),
    /// An input between ticks.
    Journal(JournalRecord, Instant),
    /// The annotated frame (what the browser sees), BGR.
    Annotated(Mat, Instant),
    /// The template the target was cut to (BGR).
    Template(Mat, Instant),
    /// A navdata datagram received.
    Navdata(Tapped),
    /// An AT datagram sent.
    At(Tapped),
    /// A PaVE frame received.
    Video(TappedFrame),
}

/// What to record: the loop's toggles and auto recording (never dropped).
#[derive(Debug)]
pub enum Control {
    /// Video (raw and annotated) and blackbox (trajectory, map, blackbox) on or off. A map
    /// PNG comes with the stop of the blackbox.
    Set {
        /// Video on.
        video: bool,
        /// Trajectory and blackbox on.
        blackbox: bool,
        /// The final map when the blackbox stops.
        map_png: Option<Vec<u8>>,
    },
    /// Finish every open file and end the thread.
    Shutdown,
}
