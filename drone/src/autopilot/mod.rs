//! The autopilot mode state machine (drone.md §4.4): standby, sentry, search.
//!
//! A pure function of (state, event, inputs) → (state, actions): [`step`]. The pursuit loop
//! calls it once per tick with [`Event::Tick`] and once per received command with the event
//! [`Event::from_command`] derives (manual override, arm, mode cycle, route change, land now,
//! emergency). The returned [`Actions`] say which flight action to send, if any, and what should
//! steer the drone this tick ([`Guidance`]); the loop turns `Guidance::Pursue` into
//! [`crate::control::pursue`] and `Guidance::FlyTo` into [`crate::control::navigate`].
//!
//! [`Pilot`] assembles the autopilot with manual input, the control law, mapping and the
//! failsafes into the one object the pursuit loop drives.
//!
//! "Armed" is exactly "phase ≠ [`Phase::Disarmed`]": one source of truth.

mod machine;
mod pilot;
mod route;
#[cfg(test)]
mod tests;

pub use machine::step;
pub use pilot::{
    Effect, FlightConfig, Order, Perception, Pilot, PilotError, TargetEstimate, TickOutput,
    TickTimes,
};
pub use route::{nearest_waypoint, validate_route, RouteError, MAX_WAYPOINTS};

use serde::{Deserialize, Serialize};

use crate::command::{AutopilotMode, Command, FlightAction};
use crate::manual::KeyEffect;
use crate::mapping::MapPoint;

/// Autopilot settings (drone.md §4.4).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct AutopilotConfig {
    /// Search mode: the target counts as lost after this long without a detection, and the
    /// drone flies to the nearest waypoint to resume the patrol, ms (§4.4: 4 s).
    pub loss_timeout_ms: u64,
    /// Mode selected at start (before any `G` / `AUTO<m>` / API choice).
    pub initial_mode: AutopilotMode,
}

impl Default for AutopilotConfig {
    fn default() -> Self {
        Self {
            loss_timeout_ms: 4000,
            initial_mode: AutopilotMode::Standby,
        }
    }
}

/// Where the autopilot is within its mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// Not armed: manual flight, the autopilot steers nothing.
    Disarmed,
    /// Standby without a target template: wait (on the ground, or hovering).
    Waiting,
    /// Sentry on the ground: watch the frame for the target.
    Watching,
    /// Airborne, hovering, looking for the target in the frame (standby, sentry).
    Seeking,
    /// Following the target.
    Pursuing,
    /// Search: the target was lost less than `loss_timeout_ms` ago; hover and look.
    Lost,
    /// Search: flying to the waypoint nearest to where the target was lost.
    Returning,
    /// Search: flying the route, looking for the target.
    Patrolling,
}

impl Phase {
    /// Whether the phase needs the drone in the air (the autopilot takes off).
    pub fn airborne(self) -> bool {
        !matches!(self, Self::Disarmed | Self::Waiting | Self::Watching)
    }

    /// Whether target acquisition (vision.md §4) should run on the frames of this phase.
    pub fn acquiring(self) -> bool {
        !matches!(self, Self::Disarmed | Self::Waiting | Self::Pursuing)
    }
}

/// The autopilot's whole state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AutopilotState {
    /// The selected mode (kept while disarmed, so `F` re-arms the same mode).
    pub mode: AutopilotMode,
    /// Where in the mode.
    pub phase: Phase,
    /// Index of the waypoint being flown to (search).
    pub waypoint: usize,
    /// Last time the target was seen, ms.
    pub last_seen_ms: Option<u64>,
}

impl AutopilotState {
    /// Disarmed, in the configured initial mode.
    pub fn new(cfg: &AutopilotConfig) -> Self {
        Self {
            mode: cfg.initial_mode,
            phase: Phase::Disarmed,
            waypoint: 0,
            last_seen_ms: None,
        }
    }

    /// Whether the autopilot is armed.
    pub fn armed(&self) -> bool {
        self.phase != Phase::Disarmed
    }
}

/// What happened, for one call of [`step`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Event {
    /// A loop tick (new frame / navdata): re-evaluate the conditions.
    Tick,
    /// Arm, in the given mode or the current one (`F`, `AUTO<m>`, `POST /api/autopilot`).
    Arm(Option<AutopilotMode>),
    /// Disarm without moving (`POST /api/autopilot {"armed": false}`).
    Disarm,
    /// Select the next mode (`G`); re-enters the new mode if armed.
    CycleMode,
    /// Any manual flight input: disarm (manual override, §4.4).
    ManualOverride,
    /// The search route was replaced.
    RouteChanged,
    /// Land now and disarm everything (Esc).
    LandNow,
    /// Cut the motors and disarm everything.
    Emergency,
}

impl Event {
    /// The autopilot event a command causes, if any (key presses through the §4.5 key map).
    pub fn from_command(cmd: &Command) -> Option<Self> {
        let event = match cmd {
            Command::Key { down: false, .. } => return None,
            Command::Stick { .. } if cmd.is_stick_release() => return None,
            Command::Stick { .. } => Self::ManualOverride,
            Command::Key { key, .. } => match key.effect(false) {
                KeyEffect::Motion(..) => Self::ManualOverride,
                KeyEffect::Once(once) => return Self::from_command(&once),
            },
            Command::Flight {
                action: FlightAction::LandNow,
            } => Self::LandNow,
            Command::Flight {
                action: FlightAction::Emergency,
            } => Self::Emergency,
            Command::Flight { .. } | Command::Move { .. } | Command::Goto { .. } => {
                Self::ManualOverride
            }
            Command::Autopilot { armed: true, mode } => Self::Arm(*mode),
            Command::Autopilot { armed: false, .. } => Self::Disarm,
            Command::CycleMode => Self::CycleMode,
            Command::Waypoints { .. } => Self::RouteChanged,
            Command::Record { .. } | Command::Camera { .. } | Command::SelectCandidate { .. } => {
                return None
            }
        };
        Some(event)
    }
}

/// What the world looks like to the autopilot at this tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AutopilotInputs<'a> {
    /// Loop clock, ms.
    pub now_ms: u64,
    /// Whether the drone is airborne.
    pub flying: bool,
    /// Whether a target template exists (photo uploaded, emailed or tapped).
    pub has_template: bool,
    /// Whether the target is acquired or tracked in this frame (both GHD and the template
    /// matched at acquisition, §4.4; the tracker's verdict afterwards).
    pub target_visible: bool,
    /// The drone's map position (dead reckoning).
    pub position: MapPoint,
    /// The search route.
    pub waypoints: &'a [crate::command::Waypoint],
}

/// What should steer the drone this tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Guidance {
    /// Nothing from the autopilot: disarmed, manual flight rules.
    Manual,
    /// Stay on the ground (no motion commands).
    Ground,
    /// Hover in place.
    Hold,
    /// Run the pursuit law on the tracked target.
    Pursue,
    /// Navigate to this map point (reached within `radius_m`).
    FlyTo {
        /// Destination.
        to: MapPoint,
        /// Arrival radius, m.
        radius_m: f64,
    },
}

/// The autopilot's output for one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Actions {
    /// A flight action to send now (take off, land now, emergency), if any.
    pub flight: Option<FlightAction>,
    /// What steers the drone.
    pub guidance: Guidance,
}
