//! Optional notifications (gcs.md §3 "optionally a notification with a snapshot when the
//! target is acquired or lost"): watches the telemetry for the tracked target appearing or
//! disappearing and mails the last triggering sender the latest annotated frame, at most one
//! mail per `min_interval_s`.

use std::sync::Arc;
use std::time::{Duration, Instant};

use tokio::sync::watch;

use super::context::Context;
use super::reply::{Attached, Outgoing};

/// Runs until `stop` is raised (only spawned when `notify.acquired` or `notify.lost`).
pub async fn run(ctx: Arc<Context>, mut stop: watch::Receiver<bool>) {
    let mut latest = ctx.station.latest.clone();
    let mut had = latest.borrow().target.is_some();
    let min = Duration::from_secs(ctx.cfg.notify.min_interval_s);
    let mut last: Option<Instant> = None;
    loop {
        tokio::select! {
            _ = stop.wait_for(|s| *s) => return,
            r = latest.changed() => if r.is_err() { return },
        }
        let has = latest.borrow().target.is_some();
        if has == had {
            continue;
        }
        had = has;
        let wanted = if has {
            ctx.cfg.notify.acquired
        } else {
            ctx.cfg.notify.lost
        };
        let Some(to) = ctx.notify_to() else { continue };
        if !wanted || last.is_some_and(|t| t.elapsed() < min) {
            continue;
        }
        last = Some(Instant::now());
        let what = if has { "acquired" } else { "lost" };
        let snapshot = ctx.station.video.borrow().clone();
        let attachments = snapshot
            .map(|jpeg| Attached {
                name: "snapshot.jpg".into(),
                content_type: "image/jpeg",
                bytes: jpeg.to_vec(),
            })
            .into_iter()
            .collect();
        tracing::info!("mail: target {what}, notifying {to}");
        ctx.send(Outgoing {
            to,
            subject: format!("[pursuit] Target {what}"),
            body: format!("The target was {what}. The attached snapshot is the live view.\n"),
            in_reply_to: None,
            attachments,
        })
        .await;
    }
}
