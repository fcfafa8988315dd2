//! How the app's inputs become the loop's one command type,
//! [`pursuit_drone::command::Command`] (architecture.md: one authoritative control path).
//! The REST routes and the WebSocket both go through these functions, so a given input means
//! the same whichever way it arrives; anything they refuse changes nothing.

use pursuit_drone::autopilot::{validate_route, RouteError};
use pursuit_drone::command::{Command, FlightAction};
use pursuit_drone::text::{self, TextError};

/// Why an input was refused before it reached the loop.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InputError {
    /// Not one of the flight actions.
    #[error("no flight action {0:?}: takeoff, land, hover, land_now, emergency")]
    UnknownAction(String),
    /// The text command parser rejected the message (drone.md §4.6).
    #[error(transparent)]
    Text(#[from] TextError),
    /// A move / goto coordinate is NaN or infinite.
    #[error("move/goto coordinates must be finite numbers")]
    NotFinite,
    /// The waypoint route is invalid.
    #[error(transparent)]
    Route(#[from] RouteError),
    /// A stick value is NaN or infinite (out-of-range values are clamped by the loop).
    #[error("stick values must be finite numbers in [-1, 1]")]
    StickNotFinite,
}

/// The flight action named by a route segment (`POST /api/flight/{action}`), by its serde name.
pub fn flight_action(name: &str) -> Result<FlightAction, InputError> {
    serde_json::from_value(serde_json::Value::String(name.to_owned()))
        .map_err(|_| InputError::UnknownAction(name.to_owned()))
}

/// A text message (`POST /api/command`, `{"type": "command"}`) as commands, whole or not at all.
pub fn text_commands(message: &str) -> Result<Vec<Command>, InputError> {
    Ok(text::parse(message)?)
}

/// Checks a command the loop would refuse later (so the caller gets the error now):
/// non-finite coordinates and invalid routes.
pub fn validate(cmd: &Command) -> Result<(), InputError> {
    match cmd {
        Command::Move { dx: a, dy: b } | Command::Goto { x: a, y: b }
            if !(a.is_finite() && b.is_finite()) =>
        {
            Err(InputError::NotFinite)
        }
        Command::Waypoints { waypoints } => Ok(validate_route(waypoints)?),
        Command::Stick {
            roll,
            pitch,
            gaz,
            yaw,
        } if ![roll, pitch, gaz, yaw].iter().all(|v| v.is_finite()) => {
            Err(InputError::StickNotFinite)
        }
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pursuit_drone::command::Waypoint;

    #[test]
    fn flight_actions_by_name() {
        assert_eq!(flight_action("takeoff"), Ok(FlightAction::Takeoff));
        assert_eq!(flight_action("land_now"), Ok(FlightAction::LandNow));
        assert_eq!(flight_action("emergency"), Ok(FlightAction::Emergency));
        assert!(matches!(
            flight_action("Takeoff"),
            Err(InputError::UnknownAction(_))
        ));
        assert!(flight_action("flip").is_err());
    }

    #[test]
    fn text_errors_name_the_token() {
        assert_eq!(text_commands("ACTD AUTO1").unwrap().len(), 1);
        let err = text_commands("ACTD AUTO7").unwrap_err();
        assert!(err.to_string().contains("AUTO7"), "{err}");
    }

    #[test]
    fn bad_coordinates_and_routes_are_refused() {
        assert_eq!(
            validate(&Command::Goto {
                x: f64::NAN,
                y: 0.0
            }),
            Err(InputError::NotFinite)
        );
        assert!(validate(&Command::Move { dx: 1.0, dy: 2.0 }).is_ok());
        let bad = Command::Waypoints {
            waypoints: vec![Waypoint {
                x: 0.0,
                y: 0.0,
                r: -1.0,
            }],
        };
        assert!(matches!(validate(&bad), Err(InputError::Route(_))));
    }
}
