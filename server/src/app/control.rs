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
use pursuit_drone::autopilot::MAX_WAYPOINTS;
use pursuit_drone::command::{AutopilotMode, Command, Waypoint};
use pursuit_drone::manual::Key;
use serde::{Deserialize, Serialize};
use utoipa::openapi::{ArrayBuilder, Object, Ref, RefOr, Schema};

use super::schema::string_matching;

use super::error::{ApiError, JsonBody};
use super::AppState;
use crate::auth::Client;
use crate::command::{text_commands, validate, InputError};

/// The body of a 202: the commands as queued (`Command` of drone.md §4.3–4.6, tagged by `type`).
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Queued {
    /// The commands, in order.
    #[schema(value_type = Vec<Object>)]
    pub accepted: Vec<Command>,
}

/// 202 with what was queued.
type Accepted = (StatusCode, Json<Queued>);

fn bad(e: InputError) -> ApiError {
    ApiError::new(StatusCode::BAD_REQUEST, "bad_request", e.to_string())
}

/// Validates and queues `cmds`, all or none.
fn accept(state: &AppState, client: &Client, cmds: Vec<Command>) -> Result<Accepted, ApiError> {
    for c in &cmds {
        validate(c).map_err(bad)?;
    }
    state.submit(client, cmds.clone())?;
    Ok((StatusCode::ACCEPTED, Json(Queued { accepted: cmds })))
}

/// The key names the parser takes (drone.md §4.5).
fn key_name() -> Object {
    string_matching(pursuit_drone::key::PATTERN)
        .description(Some(
            "A key of `GET /api/ui-config`, case-insensitive (`\" \"` is Space, `Escape` is Esc)",
        ))
        .build()
}

/// The text messages the parser takes (drone.md §4.6).
fn text_message() -> Object {
    string_matching(pursuit_drone::text::PATTERN)
        .description(Some(
            "`ACTD` then command tokens (drone.md §4.6), case-insensitive",
        ))
        .build()
}

/// `{"text": "ACTD AUTO3"}`.
#[derive(Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct TextBody {
    /// Space-separated tokens of drone.md §4.6.
    #[schema(schema_with = text_message)]
    text: String,
}

/// `POST /api/command`: a text command message (drone.md §4.6), whole or not at all.
#[utoipa::path(post, path = "/api/command", tag = "control", request_body = TextBody,
    responses(
        (status = 202, description = "Queued, whole", body = Queued),
        (status = 400, description = "Refused before queueing (bad value or text token)", body = super::error::ErrorBody),
        (status = 503, description = "The command queue is full; nothing was queued", body = super::error::ErrorBody),
    ))]
pub async fn text(
    State(state): State<AppState>,
    Extension(client): Extension<Client>,
    JsonBody(body): JsonBody<TextBody>,
) -> Result<Accepted, ApiError> {
    let cmds = text_commands(&body.text).map_err(bad)?;
    accept(&state, &client, cmds)
}

/// `{"key": "W", "down": true}`.
#[derive(Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct KeyBody {
    /// A key of `GET /api/ui-config`, case-insensitive (`" "` is Space, `Escape` is Esc).
    #[schema(schema_with = key_name)]
    key: Key,
    /// `true` on press and every repeat, `false` on release.
    down: bool,
}

/// `POST /api/key`: a key press / repeat / release (drone.md §4.5).
#[utoipa::path(post, path = "/api/key", tag = "control", request_body = KeyBody,
    responses(
        (status = 202, description = "Queued", body = Queued),
        (status = 400, description = "Refused before queueing (bad value or text token)", body = super::error::ErrorBody),
        (status = 503, description = "The command queue is full; nothing was queued", body = super::error::ErrorBody),
    ))]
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
#[derive(Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct MoveBody {
    /// North, m.
    dx: f64,
    /// East, m.
    dy: f64,
}

/// `POST /api/move`: move by a map offset (drone.md §4.3).
#[utoipa::path(post, path = "/api/move", tag = "control", request_body = MoveBody,
    responses(
        (status = 202, description = "Queued", body = Queued),
        (status = 400, description = "Refused before queueing (bad value or text token)", body = super::error::ErrorBody),
        (status = 503, description = "The command queue is full; nothing was queued", body = super::error::ErrorBody),
    ))]
pub async fn move_by(
    State(state): State<AppState>,
    Extension(client): Extension<Client>,
    JsonBody(b): JsonBody<MoveBody>,
) -> Result<Accepted, ApiError> {
    accept(&state, &client, vec![Command::Move { dx: b.dx, dy: b.dy }])
}

/// `{"x": .., "y": ..}`, map metres.
#[derive(Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct GotoBody {
    /// North, m.
    x: f64,
    /// East, m.
    y: f64,
}

/// `POST /api/goto`: fly to a map point (a map click, drone.md §4.3).
#[utoipa::path(post, path = "/api/goto", tag = "control", request_body = GotoBody,
    responses(
        (status = 202, description = "Queued", body = Queued),
        (status = 400, description = "Refused before queueing (bad value or text token)", body = super::error::ErrorBody),
        (status = 503, description = "The command queue is full; nothing was queued", body = super::error::ErrorBody),
    ))]
pub async fn goto(
    State(state): State<AppState>,
    Extension(client): Extension<Client>,
    JsonBody(b): JsonBody<GotoBody>,
) -> Result<Accepted, ApiError> {
    accept(&state, &client, vec![Command::Goto { x: b.x, y: b.y }])
}

/// The body of `PUT /api/waypoints`: the closed route in patrol order.
#[derive(Deserialize)]
#[serde(transparent)]
pub struct WaypointList(Vec<Waypoint>);

impl utoipa::PartialSchema for WaypointList {
    /// An array of [`Waypoint`]s, at most [`MAX_WAYPOINTS`] (what `validate_route` accepts).
    fn schema() -> RefOr<Schema> {
        ArrayBuilder::new()
            .items(Ref::from_schema_name("Waypoint"))
            .max_items(Some(MAX_WAYPOINTS))
            .into()
    }
}

impl utoipa::ToSchema for WaypointList {
    fn schemas(schemas: &mut Vec<(String, RefOr<Schema>)>) {
        schemas.push((
            "Waypoint".to_owned(),
            <Waypoint as utoipa::PartialSchema>::schema(),
        ));
    }
}

/// `PUT /api/waypoints [{"x", "y", "r"}, ...]`: the search route (drone.md §4.4).
#[utoipa::path(put, path = "/api/waypoints", tag = "control", request_body = WaypointList,
    responses(
        (status = 202, description = "The route is queued", body = Queued),
        (status = 400, description = "Refused before queueing (bad value or text token)", body = super::error::ErrorBody),
        (status = 503, description = "The command queue is full; nothing was queued", body = super::error::ErrorBody),
    ))]
pub async fn waypoints(
    State(state): State<AppState>,
    Extension(client): Extension<Client>,
    JsonBody(WaypointList(waypoints)): JsonBody<WaypointList>,
) -> Result<Accepted, ApiError> {
    accept(&state, &client, vec![Command::Waypoints { waypoints }])
}

/// `{"armed": true, "mode": "search"}`; `mode` may be left out.
#[derive(Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct AutopilotBody {
    /// Armed after this command.
    armed: bool,
    /// The new mode; left out or `null` keeps the current one.
    #[serde(default)]
    mode: Option<AutopilotMode>,
}

/// `POST /api/autopilot`: arm / disarm, optionally choosing the mode (drone.md §4.4).
#[utoipa::path(post, path = "/api/autopilot", tag = "control", request_body = AutopilotBody,
    responses(
        (status = 202, description = "Queued", body = Queued),
        (status = 400, description = "Refused before queueing (bad value or text token)", body = super::error::ErrorBody),
        (status = 503, description = "The command queue is full; nothing was queued", body = super::error::ErrorBody),
    ))]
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
