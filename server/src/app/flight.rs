//! `POST /api/flight/{takeoff,land,hover,land_now,emergency}` (gcs.md §1).

use axum::extract::{Path, State};
use axum::http::StatusCode;
use axum::{Extension, Json};
use pursuit_drone::command::{Command, FlightAction};
use serde::Serialize;

use super::error::ApiError;
use super::AppState;
use crate::auth::Client;
use crate::command::flight_action;

/// The body of a 202.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, utoipa::ToSchema)]
pub struct FlightQueued {
    /// The queued action.
    pub accepted: FlightAction,
}

/// Queues the action for the loop (land-now and emergency on the priority path, never
/// refused); 202 once queued.
#[utoipa::path(post, path = "/api/flight/{action}", tag = "control",
    params(("action" = FlightAction, Path, description = "What the drone does")),
    request_body(content = serde_json::Value, description = "`{}` or empty", content_type = "application/json"),
    responses(
        (status = 202, description = "Queued (land-now and emergency: on the priority path)", body = FlightQueued),
        (status = 404, description = "No such action", body = super::error::ErrorBody),
        (status = 503, description = "The command queue is full (never for land-now and emergency)", body = super::error::ErrorBody),
    ))]
pub async fn flight(
    State(state): State<AppState>,
    Extension(client): Extension<Client>,
    Path(action): Path<String>,
) -> Result<(StatusCode, Json<FlightQueued>), ApiError> {
    let action = flight_action(&action).map_err(|e| ApiError::not_found(e.to_string()))?;
    state.submit(&client, vec![Command::flight(action)])?;
    Ok((
        StatusCode::ACCEPTED,
        Json(FlightQueued { accepted: action }),
    ))
}
