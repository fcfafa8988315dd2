//! `GET /ws` (gcs.md §1.1): telemetry out, commands in.
//!
//! Out: every message the station publishes (≥ 10 Hz), starting with the latest one (a client
//! that falls behind skips messages), and every `trajectory_period_ms` the points of the flown
//! path this client has not seen yet as `{"trajectory": [[x, y], ...]}` (the first one is the
//! whole path so far; nothing is sent while the path did not change). In: JSON commands — the
//! serde form of [`Command`] (`{"type": "key", "key": "W", "down": true}`, `{"type": "goto",
//! ...}`, `{"type": "flight", "action": "takeoff"}`, ...) or `{"type": "command", "text": ...}`
//! — through the same functions and onto the same command channel as the REST routes. A bad
//! message gets a `{"error", "detail"}` reply and changes nothing.
//!
//! Hygiene (gcs.md §5): the upgrade passed the same-origin check like any state change; a
//! message is at most [`MAX_CLIENT_MESSAGE`] bytes; one connection may send
//! `ws_messages_per_s` messages a second (burst twice that) — a flood is closed with 1008
//! (policy violation), and the commands it did send used its session's bucket like REST
//! ones. The socket closes when its session ends (logout, expiry) and when the station stops.

use std::time::{Duration, Instant};

use axum::extract::ws::{close_code, CloseFrame, Message, WebSocket, WebSocketUpgrade};
use axum::extract::State;
use axum::http::StatusCode;
use axum::response::Response;
use axum::Extension;
use pursuit_drone::command::Command;
use serde::Deserialize;
use tokio::sync::broadcast::error::RecvError;
use tokio::time::MissedTickBehavior;

use super::error::ApiError;
use super::AppState;
use crate::auth::Client;
use crate::command::{text_commands, validate};
use crate::pursuit::request::CoreRequest;

/// Largest client message accepted, bytes (commands are tiny).
const MAX_CLIENT_MESSAGE: usize = 16 * 1024;

/// `{"type": "command", "text": ...}`: a text command message (drone.md §4.6).
#[derive(Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
enum TextMessage {
    Command { text: String },
}

/// Upgrades to a WebSocket (origin and authentication already passed).
#[utoipa::path(get, path = "/ws", tag = "telemetry",
    responses(
        (status = 101, description = "Telemetry out, commands in (gcs.md §1.1)"),
        (status = 400, description = "Not a WebSocket upgrade request", content_type = "text/plain"),
        (status = 426, description = "The connection cannot be upgraded", content_type = "text/plain"),
    ))]
pub async fn upgrade(
    State(state): State<AppState>,
    Extension(client): Extension<Client>,
    ws: WebSocketUpgrade,
) -> Response {
    ws.max_message_size(MAX_CLIENT_MESSAGE)
        .max_frame_size(MAX_CLIENT_MESSAGE)
        .on_upgrade(move |socket| session(state, client, socket))
}

/// A token bucket of one connection's messages.
struct MessageBucket {
    tokens: f64,
    per_s: f64,
    last: Instant,
}

impl MessageBucket {
    fn new(per_s: u32) -> Self {
        let per_s = f64::from(per_s.max(1));
        Self {
            tokens: 2.0 * per_s,
            per_s,
            last: Instant::now(),
        }
    }

    /// Takes one message; false when the connection sends faster than allowed.
    fn take(&mut self) -> bool {
        let now = Instant::now();
        let refill = now.duration_since(self.last).as_secs_f64() * self.per_s;
        self.tokens = (self.tokens + refill).min(2.0 * self.per_s);
        self.last = now;
        if self.tokens >= 1.0 {
            self.tokens -= 1.0;
            true
        } else {
            false
        }
    }
}

/// Closes `socket` with `code` and a short reason (best effort: the peer may be gone).
async fn close(mut socket: WebSocket, code: u16, reason: &'static str) {
    let frame = CloseFrame {
        code,
        reason: reason.into(),
    };
    drop(socket.send(Message::Close(Some(frame))).await);
}

async fn session(state: AppState, client: Client, mut socket: WebSocket) {
    let ends = state.clone();
    let ends_for = client.clone();
    let ended = ends.stream_ends(&ends_for);
    tokio::pin!(ended);
    let mut bucket = MessageBucket::new(state.settings.ws_messages_per_s);
    let mut telemetry = state.station.telemetry.subscribe();
    let first = serde_json::to_string(&**state.station.latest.borrow()).unwrap_or_default();
    if socket.send(Message::Text(first.into())).await.is_err() {
        return;
    }
    // Every tick asks the loop thread for the path: at least 50 ms apart, so a tiny
    // `trajectory_period_ms` cannot make each socket ask it hundreds of times a second.
    let mut path =
        tokio::time::interval(Duration::from_millis(state.settings.trajectory_ms.max(50)));
    path.set_missed_tick_behavior(MissedTickBehavior::Skip);
    let mut cursor = None;
    loop {
        let out = tokio::select! {
            () = &mut ended => return close(socket, close_code::AWAY, "session ended").await,
            msg = telemetry.recv() => match msg {
                Ok(json) => Some(json.as_ref().to_owned()),
                Err(RecvError::Lagged(_)) => continue,
                Err(RecvError::Closed) => return,
            },
            _ = path.tick() => trajectory_delta(&state, &mut cursor).await,
            incoming = socket.recv() => match incoming {
                Some(Ok(_)) if !bucket.take() => {
                    tracing::warn!("WebSocket closed: over {} messages/s", bucket.per_s);
                    return close(socket, close_code::POLICY, "too many messages").await;
                }
                Some(Ok(Message::Text(text))) => handle(&state, &client, &text)
                    .err()
                    .map(|e| serde_json::json!({ "error": e.error, "detail": e.detail }).to_string()),
                Some(Ok(Message::Close(_))) | Some(Err(_)) | None => return,
                Some(Ok(_)) => None, // ping/pong handled by axum; binary ignored
            },
        };
        if let Some(text) = out {
            if socket.send(Message::Text(text.into())).await.is_err() {
                return;
            }
        }
    }
}

/// The path points after `cursor` as a `{"trajectory"}` message, `None` when there are none.
async fn trajectory_delta(state: &AppState, cursor: &mut Option<u64>) -> Option<String> {
    let since = *cursor;
    let points = state
        .station
        .ask(|reply| CoreRequest::Trajectory { since, reply })
        .await
        .ok()?;
    *cursor = points.last().map(|p| p.seq).or(since);
    if points.is_empty() {
        return None;
    }
    let xy: Vec<[f64; 2]> = points.iter().map(|p| [p.x, p.y]).collect();
    Some(serde_json::json!({ "trajectory": xy }).to_string())
}

/// Parses one client message and submits its commands as `client`'s.
fn handle(state: &AppState, client: &Client, text: &str) -> Result<(), ApiError> {
    let cmds = parse(text)?;
    state.submit(client, cmds)
}

/// A client message as the commands it asks for.
pub fn parse(text: &str) -> Result<Vec<Command>, ApiError> {
    let bad = |detail: String| ApiError::new(StatusCode::BAD_REQUEST, "bad_message", detail);
    let value: serde_json::Value =
        serde_json::from_str(text).map_err(|e| bad(format!("not JSON: {e}")))?;
    if value.get("type").and_then(|t| t.as_str()) == Some("command") {
        let TextMessage::Command { text } =
            serde_json::from_value(value).map_err(|e| bad(e.to_string()))?;
        return text_commands(&text).map_err(|e| bad(e.to_string()));
    }
    let cmd: Command = serde_json::from_value(value).map_err(|e| bad(e.to_string()))?;
    validate(&cmd).map_err(|e| bad(e.to_string()))?;
    Ok(vec![cmd])
}
