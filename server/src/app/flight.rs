//! `POST /api/flight/{takeoff,land,hover,emergency}` (gcs.md §1).

use axum::extract::{Path, State};
use axum::http::StatusCode;
use axum::Json;
use tokio::sync::mpsc::error::TrySendError;

use super::error::ApiError;
use super::AppState;
use crate::command::{FlightAction, StationCommand};

/// Queues the action for the station task; 202 once queued.
pub async fn flight(
    State(state): State<AppState>,
    Path(action): Path<String>,
) -> Result<(StatusCode, Json<serde_json::Value>), ApiError> {
    let action = FlightAction::from_name(&action).ok_or_else(|| {
        ApiError::not_found(format!(
            "no flight action {action:?}: takeoff, land, hover, emergency"
        ))
    })?;
    submit(&state, StationCommand::Flight(action))?;
    Ok((
        StatusCode::ACCEPTED,
        Json(serde_json::json!({ "accepted": action.name() })),
    ))
}

/// Puts a command on the one command channel without waiting (busy → 503).
pub fn submit(state: &AppState, cmd: StationCommand) -> Result<(), ApiError> {
    state.station.commands.try_send(cmd).map_err(|e| match e {
        TrySendError::Full(_) => ApiError::unavailable("command queue full, try again"),
        TrySendError::Closed(_) => ApiError::unavailable("the station task has stopped"),
    })
}
