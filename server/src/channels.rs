//! The seam between the pursuit loop ([`crate::pursuit::task::PursuitTask`]) and the app
//! (architecture.md data flow):
//! - video: the loop's `watch` of the latest annotated JPEG — a slow viewer skips frames, it
//!   never slows the loop;
//! - telemetry: a [`Publisher`] task builds one message (gcs.md §1.1) at `telemetry_hz` from
//!   the link's navdata and health and the loop's latest status, and sends it on a `broadcast`
//!   (lagging WebSocket clients skip) and a `watch` of the latest message (`GET /api/state`);
//! - commands: the loop's one bounded `mpsc` of typed [`Command`]s (REST and `/ws` alike);
//!   land-now and emergency take the loop's [`PrioritySlot`] instead, which no flood can fill;
//! - core requests: typed questions and changes that need the mission itself (target, map,
//!   trajectory: [`CoreRequest`]), answered on a oneshot by the loop thread between two ticks;
//! - frames: the link's latest decoded frame, for measurements on raw pixels (calibration).

use std::sync::Arc;
use std::time::{Duration, Instant};

use bytes::Bytes;
use pursuit_drone::command::Command;
use pursuit_drone::link::{Frame, Link};
use tokio::sync::mpsc::error::TrySendError;
use tokio::sync::{broadcast, mpsc, oneshot, watch};
use tokio::task::JoinHandle;
use tokio::time::MissedTickBehavior;

use crate::mail::status::MailTelemetry;
use crate::pursuit::priority::{is_priority, PrioritySlot};
use crate::pursuit::request::{CoreRequest, Reply};
use crate::pursuit::status::PursuitStatus;
use crate::pursuit::StationGhd;
use crate::telemetry::Telemetry;

/// Telemetry messages a WebSocket client may fall behind before it skips.
pub const TELEMETRY_BACKLOG: usize = 32;

/// Why a request could not reach the loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum LoopError {
    /// Its queue is full: try again.
    #[error("the pursuit loop is busy, try again")]
    Busy,
    /// The loop has stopped.
    #[error("the pursuit loop has stopped")]
    Stopped,
}

impl<T> From<TrySendError<T>> for LoopError {
    fn from(e: TrySendError<T>) -> Self {
        match e {
            TrySendError::Full(_) => LoopError::Busy,
            TrySendError::Closed(_) => LoopError::Stopped,
        }
    }
}

/// The consumer ends, held by the app (cheap to clone).
#[derive(Clone)]
pub struct AppSide {
    /// Latest annotated JPEG; `None` before the first frame.
    pub video: watch::Receiver<Option<Bytes>>,
    /// Telemetry JSON messages (subscribe per WebSocket client).
    pub telemetry: broadcast::Sender<Arc<str>>,
    /// The latest telemetry message.
    pub latest: watch::Receiver<Arc<Telemetry>>,
    /// Commands into the loop.
    pub commands: mpsc::Sender<Command>,
    /// Land-now and emergency into the loop, ahead of the queue.
    pub priority: PrioritySlot,
    /// Requests answered by the loop thread.
    pub core: mpsc::Sender<CoreRequest<StationGhd>>,
    /// The link's latest decoded frame (no overlays).
    pub frames: watch::Receiver<Option<Arc<Frame>>>,
}

impl AppSide {
    /// Raises the priority commands among `cmds` (never refused) and queues the others without
    /// waiting, all or none (a full queue → [`LoopError::Busy`]).
    pub fn submit(&self, cmds: Vec<Command>) -> Result<(), LoopError> {
        let (urgent, cmds): (Vec<_>, Vec<_>) = cmds.into_iter().partition(is_priority);
        for cmd in urgent {
            self.priority.raise(cmd);
        }
        if cmds.is_empty() {
            return Ok(());
        }
        let permits = self.commands.try_reserve_many(cmds.len())?;
        for (permit, cmd) in permits.zip(cmds) {
            permit.send(cmd);
        }
        Ok(())
    }

    /// Asks the core on the loop thread and waits for its answer, e.g.
    /// `station.ask(CoreRequest::Target)` or
    /// `station.ask(|reply| CoreRequest::Select { candidate, reply })`.
    pub async fn ask<T>(
        &self,
        request: impl FnOnce(Reply<T>) -> CoreRequest<StationGhd>,
    ) -> Result<T, LoopError> {
        let (tx, rx) = oneshot::channel();
        self.core.try_send(request(tx))?;
        rx.await.map_err(|_| LoopError::Stopped)
    }
}

/// The producer end of the telemetry channels.
pub struct TelemetryOut {
    broadcast: broadcast::Sender<Arc<str>>,
    latest: watch::Sender<Arc<Telemetry>>,
}

/// Connected telemetry channels: the producer end and the app's two receivers.
pub fn telemetry_channels() -> (
    TelemetryOut,
    broadcast::Sender<Arc<str>>,
    watch::Receiver<Arc<Telemetry>>,
) {
    let (broadcast, _) = broadcast::channel(TELEMETRY_BACKLOG);
    let (latest, latest_rx) = watch::channel(Arc::new(Telemetry::default()));
    let out = TelemetryOut {
        broadcast: broadcast.clone(),
        latest,
    };
    (out, broadcast, latest_rx)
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
}

/// The telemetry publisher task; [`Publisher::shutdown`] stops it and releases the link.
pub struct Publisher {
    stop: watch::Sender<bool>,
    task: JoinHandle<()>,
}

impl Publisher {
    /// Publishes at `hz` (clamped to 1–100) from `link` and the loop's `status`; `stale_ms` is
    /// the navdata age that raises the stale alert (drone.md §4.7); `mail` is the email
    /// trigger's status (gcs.md §3), copied into every message.
    pub fn spawn(
        link: Arc<Link>,
        status: watch::Receiver<Arc<PursuitStatus>>,
        out: TelemetryOut,
        hz: f64,
        stale_ms: u64,
        mail: watch::Receiver<MailTelemetry>,
    ) -> Publisher {
        let (stop, mut stopped) = watch::channel(false);
        let period = Duration::from_secs_f64(1.0 / hz.clamp(1.0, 100.0));
        let task = tokio::spawn(async move {
            let started = Instant::now();
            let navdata = link.navdata();
            let mut tick = tokio::time::interval(period);
            tick.set_missed_tick_behavior(MissedTickBehavior::Skip);
            loop {
                tokio::select! {
                    _ = stopped.wait_for(|s| *s) => return,
                    _ = tick.tick() => {}
                }
                let nav = navdata.borrow().clone();
                let status = status.borrow().clone();
                let mut msg = Telemetry::from_link_and_loop(
                    started.elapsed().as_secs_f64(),
                    nav.as_deref(),
                    &link.health(),
                    &status,
                    stale_ms,
                );
                msg.mail = mail.borrow().clone();
                out.publish(msg);
            }
        });
        Publisher { stop, task }
    }

    /// Stops publishing (the task drops its handle on the link).
    pub async fn shutdown(self) {
        self.stop.send_replace(true);
        if let Err(e) = self.task.await {
            tracing::error!("telemetry publisher failed: {e}");
        }
    }
}

/// The producer ends of an [`AppSide`] without a loop behind it (router tests).
#[cfg(test)]
pub struct Producers {
    /// Publishes JPEG frames.
    pub video: watch::Sender<Option<Bytes>>,
    /// Publishes telemetry.
    pub telemetry: TelemetryOut,
    /// What the app queued.
    pub commands: mpsc::Receiver<Command>,
    /// Core requests the app sent.
    pub core: mpsc::Receiver<CoreRequest<StationGhd>>,
    /// Publishes raw frames.
    pub frames: watch::Sender<Option<Arc<Frame>>>,
    /// What the app raised on the priority path.
    pub priority: PrioritySlot,
}

/// An [`AppSide`] connected to [`Producers`] instead of a loop.
#[cfg(test)]
pub fn detached(command_queue: usize) -> (AppSide, Producers) {
    let (video_tx, video) = watch::channel(None);
    let (telemetry_out, telemetry, latest) = telemetry_channels();
    let (cmd_tx, cmd_rx) = mpsc::channel(command_queue);
    let (core_tx, core_rx) = mpsc::channel(4);
    let (frames_tx, frames) = watch::channel(None);
    let priority = PrioritySlot::default();
    let app = AppSide {
        video,
        telemetry,
        latest,
        commands: cmd_tx,
        priority: priority.clone(),
        core: core_tx,
        frames,
    };
    let producers = Producers {
        video: video_tx,
        telemetry: telemetry_out,
        commands: cmd_rx,
        core: core_rx,
        frames: frames_tx,
        priority,
    };
    (app, producers)
}

#[cfg(test)]
mod tests {
    use super::*;
    use pursuit_drone::command::FlightAction;

    #[tokio::test]
    async fn publish_reaches_subscribers_and_the_latest_value() {
        let (app, producers) = detached(4);
        let mut sub = app.telemetry.subscribe();
        producers.telemetry.publish(Telemetry {
            t: 1.5,
            ..Telemetry::default()
        });
        let json: serde_json::Value = serde_json::from_str(&sub.recv().await.unwrap()).unwrap();
        assert_eq!(json["t"], 1.5);
        assert_eq!(app.latest.borrow().t, 1.5);
    }

    #[tokio::test]
    async fn submit_is_all_or_nothing() {
        let (app, mut producers) = detached(2);
        let land = Command::flight(FlightAction::Land);
        assert_eq!(
            app.submit(vec![land.clone(), land.clone(), land.clone()]),
            Err(LoopError::Busy)
        );
        assert!(producers.commands.try_recv().is_err(), "nothing queued");
        app.submit(vec![land.clone(), land.clone()]).unwrap();
        assert_eq!(producers.commands.try_recv().unwrap(), land);
        drop(producers);
        assert_eq!(app.submit(vec![land]), Err(LoopError::Stopped));
    }

    #[tokio::test]
    async fn emergency_is_raised_even_when_the_queue_is_full_or_closed() {
        let (app, producers) = detached(1);
        let land = Command::flight(FlightAction::Land);
        app.submit(vec![land.clone()]).unwrap();
        assert_eq!(app.submit(vec![land.clone()]), Err(LoopError::Busy));
        let emergency = Command::flight(FlightAction::Emergency);
        app.submit(vec![emergency.clone()]).unwrap();
        assert_eq!(
            producers.priority.take().map(|r| r.command),
            Some(emergency.clone())
        );
        drop(producers);
        assert_eq!(app.submit(vec![emergency]), Ok(()), "never refused");
    }
}
