//! `GET /ws` (gcs.md §1.1): telemetry out, commands in.
//!
//! Out: every message the station publishes (≥ 10 Hz), starting with the
//! latest one; a client that falls behind skips messages. In: JSON commands with
//! the same meaning as the REST routes, onto the same command channel. A bad
//! message gets a `{"error", "detail"}` reply and changes nothing.

use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::State;
use axum::response::Response;
use serde::Deserialize;
use tokio::sync::broadcast::error::RecvError;

use super::error::ApiError;
use super::flight::submit;
use super::AppState;
use crate::command::{FlightAction, StationCommand};

/// Largest client message accepted, bytes (commands are tiny).
const MAX_CLIENT_MESSAGE: usize = 16 * 1024;

/// Client → server messages handled so far.
#[derive(Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
enum ClientMessage {
    Flight { action: FlightAction },
}

/// Message types of gcs.md §1.1 that later parts of the station will handle.
const NOT_YET: [&str; 3] = ["key", "command", "goto"];

/// Upgrades to a WebSocket (authentication already passed).
pub async fn upgrade(State(state): State<AppState>, ws: WebSocketUpgrade) -> Response {
    ws.max_message_size(MAX_CLIENT_MESSAGE)
        .on_upgrade(move |socket| session(state, socket))
}

async fn session(state: AppState, mut socket: WebSocket) {
    let mut telemetry = state.station.telemetry.subscribe();
    let first = serde_json::to_string(&**state.station.latest.borrow()).unwrap_or_default();
    if socket.send(Message::Text(first.into())).await.is_err() {
        return;
    }
    loop {
        tokio::select! {
            msg = telemetry.recv() => match msg {
                Ok(json) => if socket.send(Message::Text(json.as_ref().into())).await.is_err() { return },
                Err(RecvError::Lagged(_)) => continue,
                Err(RecvError::Closed) => return,
            },
            incoming = socket.recv() => match incoming {
                Some(Ok(Message::Text(text))) => {
                    if let Err(e) = handle(&state, &text) {
                        let reply = serde_json::json!({ "error": e.error, "detail": e.detail }).to_string();
                        if socket.send(Message::Text(reply.into())).await.is_err() { return }
                    }
                }
                Some(Ok(Message::Close(_))) | Some(Err(_)) | None => return,
                Some(Ok(_)) => {} // ping/pong handled by axum; binary ignored
            },
        }
    }
}

/// Parses one client message and queues its command.
fn handle(state: &AppState, text: &str) -> Result<(), ApiError> {
    let bad =
        |detail: String| ApiError::new(axum::http::StatusCode::BAD_REQUEST, "bad_message", detail);
    let value: serde_json::Value =
        serde_json::from_str(text).map_err(|e| bad(format!("not JSON: {e}")))?;
    if let Some(kind) = value
        .get("type")
        .and_then(|t| t.as_str())
        .filter(|k| NOT_YET.contains(k))
    {
        return Err(bad(format!("message type {kind:?} is not supported yet")));
    }
    let msg: ClientMessage = serde_json::from_value(value).map_err(|e| bad(e.to_string()))?;
    match msg {
        ClientMessage::Flight { action } => submit(state, StationCommand::Flight(action)),
    }
}
