//! `GET /api/state` (telemetry once) and `GET /api/health` (public liveness).

use axum::extract::State;
use axum::Json;
use serde::Serialize;

use super::AppState;
use crate::telemetry::Telemetry;

/// Everything the WebSocket sends, once (gcs.md §1).
#[utoipa::path(get, path = "/api/state", tag = "telemetry",
    responses((status = 200, description = "The latest telemetry message (gcs.md §1.1)", body = Telemetry)))]
pub async fn state(State(state): State<AppState>) -> Json<Telemetry> {
    Json(Telemetry::clone(&state.station.latest.borrow()))
}

/// Whether the link to the drone is up.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum LinkState {
    /// Navdata arrived within `stale_ms`.
    Up,
    /// No recent navdata.
    Down,
}

/// The answer of `GET /api/health`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, utoipa::ToSchema)]
pub struct Health {
    /// Always `ok`: the process answers.
    pub status: &'static str,
    /// The drone link.
    pub link: LinkState,
}

/// Process up, link up/down — no data (gcs.md §1, unauthenticated).
#[utoipa::path(get, path = "/api/health", tag = "station",
    responses((status = 200, description = "The station answers", body = Health)))]
pub async fn health(State(state): State<AppState>) -> Json<Health> {
    let up = state
        .station
        .latest
        .borrow()
        .link_up(state.settings.stale_ms);
    Json(Health {
        status: "ok",
        link: if up { LinkState::Up } else { LinkState::Down },
    })
}
