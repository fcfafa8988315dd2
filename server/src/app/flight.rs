//! `POST /api/flight/{takeoff,land,hover,land_now,emergency}` (gcs.md §1).

use axum::extract::{Path, State};
use axum::http::StatusCode;
use axum::{Extension, Json};
use pursuit_drone::command::Command;

use super::error::ApiError;
use super::AppState;
use crate::auth::Client;
use crate::command::flight_action;

/// Queues the action for the loop (land-now and emergency on the priority path, never
/// refused); 202 once queued.
pub async fn flight(
    State(state): State<AppState>,
    Extension(client): Extension<Client>,
    Path(action): Path<String>,
) -> Result<(StatusCode, Json<serde_json::Value>), ApiError> {
    let action = flight_action(&action).map_err(|e| ApiError::not_found(e.to_string()))?;
    state.submit(&client, vec![Command::flight(action)])?;
    Ok((
        StatusCode::ACCEPTED,
        Json(serde_json::json!({ "accepted": action })),
    ))
}
