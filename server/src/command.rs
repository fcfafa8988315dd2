//! The typed commands the app hands to the station task over one channel
//! (architecture.md: one authoritative control path). The REST routes and the
//! WebSocket both produce these; the pursuit loop (issue 9) will take them over
//! together with the key, text and map commands.

use serde::{Deserialize, Serialize};

/// A direct flight action (`POST /api/flight/{action}`, gcs.md §1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FlightAction {
    /// Take off and hover at ~1 m.
    Takeoff,
    /// Land where it is ("land now" in the UI).
    Land,
    /// Stop moving and hold position.
    Hover,
    /// Cut the motors at once (REF bit 8) — a last resort.
    Emergency,
}

impl FlightAction {
    /// Every action, in the order of the UI buttons.
    pub const ALL: [FlightAction; 4] = [
        FlightAction::Takeoff,
        FlightAction::Land,
        FlightAction::Hover,
        FlightAction::Emergency,
    ];

    /// The route segment and JSON name of the action.
    pub fn name(self) -> &'static str {
        match self {
            FlightAction::Takeoff => "takeoff",
            FlightAction::Land => "land",
            FlightAction::Hover => "hover",
            FlightAction::Emergency => "emergency",
        }
    }

    /// Parses a route segment; `None` for anything else.
    pub fn from_name(name: &str) -> Option<FlightAction> {
        Self::ALL.into_iter().find(|a| a.name() == name)
    }
}

/// One input to the station task.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StationCommand {
    /// A direct flight action.
    Flight(FlightAction),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_match_serde() {
        for a in FlightAction::ALL {
            assert_eq!(FlightAction::from_name(a.name()), Some(a));
            assert_eq!(serde_json::to_value(a).unwrap(), a.name());
        }
        assert_eq!(FlightAction::from_name("Takeoff"), None);
        assert_eq!(FlightAction::from_name("flip"), None);
    }
}
