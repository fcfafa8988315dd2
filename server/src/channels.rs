//! The seam between the station task (later the pursuit loop) and the app
//! (architecture.md data flow; INTERFACES.md "server station"):
//! - video: `watch` of the latest annotated JPEG — a slow viewer skips frames,
//!   it never slows the producer;
//! - telemetry: `broadcast` of serialised JSON (gcs.md §1.1), lagging
//!   receivers skip, plus a `watch` of the latest message for `GET /api/state`;
//! - commands: one bounded `mpsc` of typed commands into the task.

use std::sync::Arc;

use bytes::Bytes;
use tokio::sync::{broadcast, mpsc, watch};

use crate::command::StationCommand;
use crate::telemetry::Telemetry;

/// Commands queued before the app answers "busy" (503); the task drains it every tick.
pub const COMMAND_QUEUE: usize = 64;
/// Telemetry messages a WebSocket client may fall behind before it skips.
pub const TELEMETRY_BACKLOG: usize = 32;

/// The consumer ends, held by the app (cheap to clone).
#[derive(Clone)]
pub struct AppSide {
    /// Latest annotated JPEG; `None` before the first frame.
    pub video: watch::Receiver<Option<Bytes>>,
    /// Telemetry JSON messages (subscribe per WebSocket client).
    pub telemetry: broadcast::Sender<Arc<str>>,
    /// The latest telemetry message.
    pub latest: watch::Receiver<Arc<Telemetry>>,
    /// Commands into the task.
    pub commands: mpsc::Sender<StationCommand>,
}

/// The producer ends, owned by the station task.
pub struct TaskSide {
    /// Publishes annotated JPEG frames.
    pub video: watch::Sender<Option<Bytes>>,
    /// Publishes telemetry.
    pub telemetry: TelemetryOut,
    /// Commands from the app.
    pub commands: mpsc::Receiver<StationCommand>,
}

/// The producer end of the telemetry channels.
pub struct TelemetryOut {
    broadcast: broadcast::Sender<Arc<str>>,
    latest: watch::Sender<Arc<Telemetry>>,
}

/// A connected pair of ends.
pub fn channels() -> (AppSide, TaskSide) {
    let (video_tx, video_rx) = watch::channel(None);
    let (telemetry, _) = broadcast::channel(TELEMETRY_BACKLOG);
    let (latest_tx, latest_rx) = watch::channel(Arc::new(Telemetry::default()));
    let (cmd_tx, cmd_rx) = mpsc::channel(COMMAND_QUEUE);
    let app = AppSide {
        video: video_rx,
        telemetry: telemetry.clone(),
        latest: latest_rx,
        commands: cmd_tx,
    };
    let telemetry = TelemetryOut {
        broadcast: telemetry,
        latest: latest_tx,
    };
    let task = TaskSide {
        video: video_tx,
        telemetry,
        commands: cmd_rx,
    };
    (app, task)
}

impl TelemetryOut {
    /// Publishes one telemetry message to every WebSocket client and `/api/state`.
    pub fn publish(&self, msg: Telemetry) {
        match serde_json::to_string(&msg) {
            // No subscriber is not an error: nobody is watching right now.
            Ok(json) => drop(self.broadcast.send(Arc::from(json))),
            Err(e) => tracing::error!("telemetry not serialisable: {e}"),
        }
        self.latest.send_replace(Arc::new(msg));
    }

    /// The latest published message (the HUD draws it).
    pub fn latest(&self) -> watch::Receiver<Arc<Telemetry>> {
        self.latest.subscribe()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test]
    async fn publish_reaches_subscribers_and_the_latest_value() {
        let (app, task) = channels();
        let mut sub = app.telemetry.subscribe();
        task.telemetry.publish(Telemetry {
            t: 1.5,
            ..Telemetry::default()
        });
        let json: serde_json::Value = serde_json::from_str(&sub.recv().await.unwrap()).unwrap();
        assert_eq!(json["t"], 1.5);
        assert_eq!(app.latest.borrow().t, 1.5);
        assert_eq!(task.telemetry.latest().borrow().t, 1.5);
    }
}
