//! The command routes of gcs.md §1, each a small body → [`Command`] mapping onto the one
//! command channel (drone.md §4.3–4.6): `POST /api/command {"text"}`, `POST /api/key`,
//! `POST /api/move`, `POST /api/goto`, `PUT /api/waypoints`, `POST /api/autopilot`. A body the
//! loop would refuse (bad JSON, unknown key, non-finite coordinate, bad route, bad text token)
//! gets 400 here and nothing is queued; a full queue gets 503, an exhausted client bucket 429
//! (land-now and emergency are never refused: [`AppState::submit`]). Accepted → 202 with the
//! commands as queued.

use axum::extract::State;
use axum::http::StatusCode;
use axum::Extension;
use axum::Json;
use pursuit_drone::command::{AutopilotMode, Command, Waypoint};
use pursuit_drone::manual::Key;
use serde::Deserialize;

use super::error::{ApiError, JsonBody};
use super::AppState;
use crate::auth::Client;
use crate::command::{text_commands, validate, InputError};

/// 202 with what was queued.
type Accepted = (StatusCode, Json<serde_json::Value>);

fn bad(e: InputError) -> ApiError {
    ApiError::new(StatusCode::BAD_REQUEST, "bad_request", e.to_string())
}

/// Validates and queues `cmds`, all or none.
fn accept(state: &AppState, client: &Client, cmds: Vec<Command>) -> Result<Accepted, ApiError> {
    for c in &cmds {
        validate(c).map_err(bad)?;
    }
    let shown = serde_json::to_value(&cmds).unwrap_or_default();
    state.submit(client, cmds)?;
    Ok((
        StatusCode::ACCEPTED,
        Json(serde_json::json!({ "accepted": shown })),
    ))
}

/// `{"text": "ACTD AUTO3"}`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TextBody {
    text: String,
}

/// `POST /api/command`: a text command message (drone.md §4.6), whole or not at all.
pub async fn text(
    State(state): State<AppState>,
    Extension(client): Extension<Client>,
    JsonBody(body): JsonBody<TextBody>,
) -> Result<Accepted, ApiError> {
    let cmds = text_commands(&body.text).map_err(bad)?;
    accept(&state, &client, cmds)
}

/// `{"key": "W", "down": true}`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KeyBody {
    key: Key,
    down: bool,
}

/// `POST /api/key`: a key press / repeat / release (drone.md §4.5).
pub async fn key(
    State(state): State<AppState>,
    Extension(client): Extension<Client>,
    JsonBody(b): JsonBody<KeyBody>,
) -> Result<Accepted, ApiError> {
    accept(
        &state,
        &client,
        vec![Command::Key {
            key: b.key,
            down: b.down,
        }],
    )
}

/// `{"dx": 1.5, "dy": -2.0}`, metres north / east.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MoveBody {
    dx: f64,
    dy: f64,
}

/// `POST /api/move`: move by a map offset (drone.md §4.3).
pub async fn move_by(
    State(state): State<AppState>,
    Extension(client): Extension<Client>,
    JsonBody(b): JsonBody<MoveBody>,
) -> Result<Accepted, ApiError> {
    accept(&state, &client, vec![Command::Move { dx: b.dx, dy: b.dy }])
}

/// `{"x": .., "y": ..}`, map metres.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GotoBody {
    x: f64,
    y: f64,
}

/// `POST /api/goto`: fly to a map point (a map click, drone.md §4.3).
pub async fn goto(
    State(state): State<AppState>,
    Extension(client): Extension<Client>,
    JsonBody(b): JsonBody<GotoBody>,
) -> Result<Accepted, ApiError> {
    accept(&state, &client, vec![Command::Goto { x: b.x, y: b.y }])
}

/// `PUT /api/waypoints [{"x", "y", "r"}, ...]`: the search route (drone.md §4.4).
pub async fn waypoints(
    State(state): State<AppState>,
    Extension(client): Extension<Client>,
    JsonBody(waypoints): JsonBody<Vec<Waypoint>>,
) -> Result<Accepted, ApiError> {
    accept(&state, &client, vec![Command::Waypoints { waypoints }])
}

/// `{"armed": true, "mode": "search"}`; `mode` may be left out.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AutopilotBody {
    armed: bool,
    #[serde(default)]
    mode: Option<AutopilotMode>,
}

/// `POST /api/autopilot`: arm / disarm, optionally choosing the mode (drone.md §4.4).
pub async fn autopilot(
    State(state): State<AppState>,
    Extension(client): Extension<Client>,
    JsonBody(b): JsonBody<AutopilotBody>,
) -> Result<Accepted, ApiError> {
    accept(
        &state,
        &client,
        vec![Command::Autopilot {
            armed: b.armed,
            mode: b.mode,
        }],
    )
}
