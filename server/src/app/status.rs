//! `GET /api/state` (telemetry once) and `GET /api/health` (public liveness).

use axum::extract::State;
use axum::Json;

use super::AppState;
use crate::telemetry::Telemetry;

/// Everything the WebSocket sends, once (gcs.md §1).
pub async fn state(State(state): State<AppState>) -> Json<Telemetry> {
    Json(Telemetry::clone(&state.station.latest.borrow()))
}

/// Process up, link up/down — no data (gcs.md §1, unauthenticated).
pub async fn health(State(state): State<AppState>) -> Json<serde_json::Value> {
    let up = state
        .station
        .latest
        .borrow()
        .link_up(state.settings.stale_ms);
    Json(serde_json::json!({ "status": "ok", "link": if up { "up" } else { "down" } }))
}
