//! The one typed input of the pursuit loop (architecture.md, "one authoritative control path").
//!
//! Keys, map clicks, text commands, REST calls, WebSocket messages and email all become a
//! [`Command`] on one channel into the loop, so two browsers (or a browser and an email) cannot
//! fight over the drone. The serde form matches the WebSocket client → server schema of gcs.md
//! §1.1 (`{"type": "key", "key": "W", "down": true}`, `{"type": "goto", "x": .., "y": ..}`,
//! `{"type": "flight", "action": "takeoff"}`); text commands (`{"type": "command", ...}`) are
//! parsed by [`crate::text::parse`] into these variants before they enter the channel.
//!
//! [`arbitrate`] applies the arbitration rule to the commands that arrived in one loop tick:
//! land-now and emergency always win, and [`Command::disarms_autopilot`] says which inputs are
//! manual (the last manual input wins and disarms the autopilot, drone.md §4.4).

use serde::{Deserialize, Serialize};

use crate::key::Key;

/// A direct flight action (gcs.md §1 `POST /api/flight/...`, drone.md §4.5).
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FlightAction {
    /// Take off (REF bit 9 = 1).
    Takeoff,
    /// Normal landing (REF bit 9 = 0).
    Land,
    /// Stop moving and hold position (PCMD flag 0).
    Hover,
    /// Land at once and disarm everything (Esc, drone.md §4.5).
    LandNow,
    /// Cut the motors at once (REF bit 8 toggle) — the last resort.
    Emergency,
}

/// The three autopilot modes of drone.md §4.4, in the `G` key's cycle order.
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AutopilotMode {
    /// Take off as soon as a target template exists, hover, acquire, pursue.
    #[default]
    Standby,
    /// Stay landed watching; take off only when the target is acquired.
    Sentry,
    /// Patrol the waypoint route; pursue when acquired; resume after a 4 s loss.
    Search,
}

impl AutopilotMode {
    /// The next mode of the `G` key cycle: standby → sentry → search → standby (§4.5).
    pub fn next(self) -> Self {
        match self {
            Self::Standby => Self::Sentry,
            Self::Sentry => Self::Search,
            Self::Search => Self::Standby,
        }
    }

    /// The mode numbered as in the `AUTO<m>` text command (1 standby, 2 sentry, 3 search, §4.6).
    pub fn from_number(m: u32) -> Option<Self> {
        match m {
            1 => Some(Self::Standby),
            2 => Some(Self::Sentry),
            3 => Some(Self::Search),
            _ => None,
        }
    }
}

/// A waypoint of the search route (gcs.md `PUT /api/waypoints`): map metres and reach radius.
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Waypoint {
    /// North (m) from the take-off point.
    pub x: f64,
    /// East (m) from the take-off point.
    pub y: f64,
    /// Reached when the drone is within this distance (m, drone.md §4.4); positive.
    #[cfg_attr(feature = "openapi", schema(exclusive_minimum = 0))]
    pub r: f64,
}

/// Which recording a [`Command::Record`] refers to (drone.md §4.5 `V`/`B`, §4.6 `RECV`/`RECB`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Recording {
    /// The annotated video.
    Video,
    /// The trajectory (CSV and map).
    Trajectory,
}

/// Which camera the drone streams (`video:video_channel`, drone.md §1.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Camera {
    /// Channel 0, the front camera.
    Front,
    /// Channel 1, the bottom camera.
    Bottom,
}

/// Every input of the pursuit loop.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Command {
    /// A direct flight action.
    Flight {
        /// What to do.
        action: FlightAction,
    },
    /// A keyboard (or on-screen pad / gamepad) key went down or up (drone.md §4.5). Repeated
    /// downs while held refresh the dead-man timer of [`crate::manual::HeldKeys`].
    Key {
        /// The key.
        key: Key,
        /// `true` on press and on every repeat, `false` on release.
        down: bool,
    },
    /// Move by a map offset from the current position (`POST /api/move`, `MOVX..Y..`, §4.3).
    Move {
        /// North offset (m).
        dx: f64,
        /// East offset (m).
        dy: f64,
    },
    /// Fly to a map point (map click, `POST /api/goto`, §4.3).
    Goto {
        /// North (m).
        x: f64,
        /// East (m).
        y: f64,
    },
    /// Replace the search route (`PUT /api/waypoints`).
    Waypoints {
        /// The closed route, in patrol order.
        waypoints: Vec<Waypoint>,
    },
    /// Arm or disarm the autopilot, optionally choosing its mode (`POST /api/autopilot`,
    /// `F`, `AUTO<m>`). `mode: None` keeps the current mode.
    Autopilot {
        /// Armed after this command.
        armed: bool,
        /// New mode, if any.
        #[serde(default)]
        mode: Option<AutopilotMode>,
    },
    /// Select the next autopilot mode without arming (`G`).
    CycleMode,
    /// Switch a recording on, off, or toggle it (`on: None`; `V`, `B`, `RECV`, `RECB`).
    Record {
        /// Which recording.
        what: Recording,
        /// New state; `None` toggles.
        #[serde(default)]
        on: Option<bool>,
    },
    /// Switch the streamed camera; `camera: None` toggles front/bottom (`X`).
    Camera {
        /// The camera to stream, or `None` to toggle.
        #[serde(default)]
        camera: Option<Camera>,
    },
    /// Analog manual flight from the on-screen sticks or a gamepad (gcs.md §2), PCMD conventions
    /// (drone.md §1.1): roll right +, pitch forward −, gaz up +, yaw clockwise +, each in
    /// [−1, 1] (the pilot clamps). Streamed while held; the loop hovers by itself when no stick
    /// message refreshed it within [`crate::manual::ManualConfig::stick_timeout_ms`], so a lost
    /// release cannot leave the drone flying. All zero = released.
    Stick {
        /// Left (−) / right (+).
        roll: f32,
        /// Forward (−) / back (+).
        pitch: f32,
        /// Down (−) / up (+).
        gaz: f32,
        /// Anticlockwise (−) / clockwise (+).
        yaw: f32,
    },
    /// Track a candidate seen in the live video (`POST /api/target/select`).
    SelectCandidate {
        /// The candidate id as published in telemetry.
        candidate: u32,
    },
}

/// How strongly a command claims the drone, strongest first (architecture.md arbitration).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Authority {
    /// Emergency: cuts the motors, beats everything (gcs.md §5 "emergency stop always wins").
    Emergency,
    /// Land now: beats everything but emergency (drone.md §4.5 Esc).
    LandNow,
    /// Manual flight input: wins over the autopilot and disarms it (drone.md §4.4).
    Manual,
    /// Autopilot configuration (arm, mode, route, target choice): never moves the drone itself.
    Autopilot,
    /// Recording and camera toggles: no effect on flight.
    Passive,
}

impl Command {
    /// Shorthand for [`Command::Flight`].
    pub fn flight(action: FlightAction) -> Self {
        Self::Flight { action }
    }

    /// Whether this is a [`Command::Stick`] with every axis at rest (the release).
    pub fn is_stick_release(&self) -> bool {
        matches!(self, Self::Stick { roll, pitch, gaz, yaw }
            if [roll, pitch, gaz, yaw].iter().all(|v| **v == 0.0))
    }

    /// The authority class of this command.
    pub fn authority(&self) -> Authority {
        match self {
            Self::Flight {
                action: FlightAction::Emergency,
            } => Authority::Emergency,
            Self::Flight {
                action: FlightAction::LandNow,
            } => Authority::LandNow,
            Self::Key { key, down: true } => key.authority(),
            // A release only ends an input; it never claims the drone.
            Self::Key { down: false, .. } => Authority::Passive,
            Self::Stick { .. } if self.is_stick_release() => Authority::Passive,
            Self::Stick { .. } => Authority::Manual,
            Self::Flight { .. } | Self::Move { .. } | Self::Goto { .. } => Authority::Manual,
            Self::Waypoints { .. }
            | Self::Autopilot { .. }
            | Self::CycleMode
            | Self::SelectCandidate { .. } => Authority::Autopilot,
            Self::Record { .. } | Self::Camera { .. } => Authority::Passive,
        }
    }

    /// Whether this command disarms the autopilot: every manual input does (manual override,
    /// drone.md §4.4), and so do land-now and emergency ("disarm everything", §4.5). A key
    /// release is not an input and does not disarm.
    pub fn disarms_autopilot(&self) -> bool {
        match self {
            Self::Autopilot { armed, .. } => !armed,
            _ => self.authority() <= Authority::Manual,
        }
    }
}

/// Applies the arbitration rule to the commands received during one loop tick, in arrival order.
///
/// When an emergency or land-now is among them it wins: every other flight or autopilot command
/// of the tick is dropped (emergency beats land-now; passive recording/camera toggles are kept,
/// they cannot move the drone). Otherwise the commands are returned unchanged, in order, so the
/// last manual input wins when the loop applies them one after the other.
pub fn arbitrate(commands: Vec<Command>) -> Vec<Command> {
    let strongest = commands.iter().map(Command::authority).min();
    match strongest {
        Some(top @ (Authority::Emergency | Authority::LandNow)) => {
            let mut winner_kept = false;
            commands
                .into_iter()
                .filter(|c| {
                    let a = c.authority();
                    if a == top && !winner_kept {
                        winner_kept = true;
                        true
                    } else {
                        a == Authority::Passive
                    }
                })
                .collect()
        }
        _ => commands,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key(k: Key, down: bool) -> Command {
        Command::Key { key: k, down }
    }

    #[test]
    fn serde_matches_the_websocket_schema() {
        let c: Command = serde_json::from_str(r#"{"type":"key","key":"W","down":true}"#).unwrap();
        assert_eq!(c, key(Key::W, true));
        let c: Command = serde_json::from_str(r#"{"type":"flight","action":"takeoff"}"#).unwrap();
        assert_eq!(c, Command::flight(FlightAction::Takeoff));
        let c: Command = serde_json::from_str(r#"{"type":"goto","x":1.5,"y":-2}"#).unwrap();
        assert_eq!(c, Command::Goto { x: 1.5, y: -2.0 });
        let c: Command =
            serde_json::from_str(r#"{"type":"autopilot","armed":true,"mode":"search"}"#).unwrap();
        assert_eq!(
            c,
            Command::Autopilot {
                armed: true,
                mode: Some(AutopilotMode::Search)
            }
        );
        assert!(serde_json::from_str::<Command>(r#"{"type":"warp"}"#).is_err());
    }

    #[test]
    fn manual_inputs_disarm_and_configuration_does_not() {
        let disarming = [
            key(Key::W, true),
            key(Key::Space, true),
            key(Key::Esc, true),
            Command::Goto { x: 1.0, y: 1.0 },
            Command::Move { dx: 1.0, dy: 0.0 },
            Command::flight(FlightAction::Hover),
            Command::flight(FlightAction::Emergency),
            Command::Autopilot {
                armed: false,
                mode: None,
            },
        ];
        for c in &disarming {
            assert!(c.disarms_autopilot(), "{c:?}");
        }
        let keeping = [
            key(Key::W, false),
            key(Key::F, true),
            key(Key::G, true),
            key(Key::V, true),
            key(Key::X, true),
            Command::CycleMode,
            Command::Autopilot {
                armed: true,
                mode: None,
            },
            Command::Waypoints { waypoints: vec![] },
            Command::Record {
                what: Recording::Video,
                on: None,
            },
        ];
        for c in &keeping {
            assert!(!c.disarms_autopilot(), "{c:?}");
        }
    }

    #[test]
    fn land_now_and_emergency_always_win() {
        let rec = Command::Record {
            what: Recording::Trajectory,
            on: None,
        };
        let batch = vec![
            key(Key::W, true),
            Command::flight(FlightAction::LandNow),
            Command::Autopilot {
                armed: true,
                mode: None,
            },
            rec.clone(),
            Command::Goto { x: 3.0, y: 0.0 },
        ];
        assert_eq!(
            arbitrate(batch.clone()),
            vec![Command::flight(FlightAction::LandNow), rec.clone()]
        );
        let mut with_emergency = batch;
        with_emergency.push(Command::flight(FlightAction::Emergency));
        assert_eq!(
            arbitrate(with_emergency),
            vec![rec, Command::flight(FlightAction::Emergency)]
        );
        // Esc is land-now too.
        let esc = vec![Command::Goto { x: 1.0, y: 0.0 }, key(Key::Esc, true)];
        assert_eq!(arbitrate(esc), vec![key(Key::Esc, true)]);
    }

    #[test]
    fn without_safety_commands_the_order_is_kept() {
        let batch = vec![
            Command::Autopilot {
                armed: true,
                mode: None,
            },
            key(Key::A, true),
            Command::Goto { x: 1.0, y: 2.0 },
        ];
        assert_eq!(arbitrate(batch.clone()), batch);
        assert!(arbitrate(vec![]).is_empty());
    }

    #[test]
    fn a_moving_stick_is_manual_and_its_release_is_passive() {
        let c: Command =
            serde_json::from_str(r#"{"type":"stick","roll":0,"pitch":-0.5,"gaz":0,"yaw":0}"#)
                .unwrap();
        assert_eq!(c.authority(), Authority::Manual);
        assert!(c.disarms_autopilot());
        let rest = Command::Stick {
            roll: 0.0,
            pitch: 0.0,
            gaz: 0.0,
            yaw: 0.0,
        };
        assert!(rest.is_stick_release());
        assert_eq!(rest.authority(), Authority::Passive);
        assert!(!rest.disarms_autopilot());
    }

    #[test]
    fn mode_cycle_and_numbers() {
        assert_eq!(AutopilotMode::Standby.next(), AutopilotMode::Sentry);
        assert_eq!(AutopilotMode::Sentry.next(), AutopilotMode::Search);
        assert_eq!(AutopilotMode::Search.next(), AutopilotMode::Standby);
        assert_eq!(AutopilotMode::from_number(3), Some(AutopilotMode::Search));
        assert_eq!(AutopilotMode::from_number(0), None);
        assert_eq!(AutopilotMode::from_number(4), None);
    }
}
