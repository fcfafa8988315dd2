//! The station task between `drone::link` and the app (architecture.md data flow).
//!
//! Two tokio tasks share the link:
//! - **control**: takes typed [`StationCommand`]s from the one command channel
//!   and forwards them to the link, and publishes telemetry (gcs.md §1.1) from
//!   the latest navdata and link health at `telemetry_hz`;
//! - **video**: waits for the link's latest decoded frame, draws the HUD and
//!   JPEG-encodes it on a blocking thread (OpenCV never runs on the executor),
//!   and puts it into the latest-JPEG `watch`. Frames that arrive while one is
//!   being encoded are skipped, so the link is never slowed.
//!
//! The pursuit loop of issue 9 takes over this module's place later; the
//! channels ([`crate::channels`]) stay the same.

use std::sync::Arc;
use std::time::{Duration, Instant};

use bytes::Bytes;
use opencv::core::Mat;
use opencv::prelude::*;
use pursuit_drone::link::{Frame, Link, LinkCommand, LinkHealth};
use pursuit_drone::protocol::navdata::Navdata;
use tokio::sync::{mpsc, watch};
use tokio::task::JoinHandle;
use tokio::time::MissedTickBehavior;

use crate::channels::{TaskSide, TelemetryOut};
use crate::command::{FlightAction, StationCommand};
use crate::config::StationConfig;
use crate::hud;
use crate::telemetry::{LinkTelemetry, NavSample, Telemetry};

/// The running station task; [`Station::shutdown`] stops it and the link.
pub struct Station {
    stop: watch::Sender<bool>,
    control: JoinHandle<()>,
    video: JoinHandle<()>,
}

impl Station {
    /// Starts both tasks on the current runtime; the station owns the link from now on.
    pub fn spawn(link: Link, task: TaskSide, cfg: StationConfig) -> Station {
        let (stop, stop_rx) = watch::channel(false);
        let TaskSide {
            video,
            telemetry,
            commands,
        } = task;
        let frames = link.frames();
        let video = tokio::spawn(video_task(
            frames,
            telemetry.latest(),
            video,
            cfg.clone(),
            stop_rx.clone(),
        ));
        let control = tokio::spawn(control_task(link, commands, telemetry, cfg, stop_rx));
        Station {
            stop,
            control,
            video,
        }
    }

    /// Stops both tasks and shuts the link down cleanly.
    pub async fn shutdown(self) {
        self.stop.send_replace(true);
        if let Err(e) = self.video.await {
            tracing::error!("station video task failed: {e}");
        }
        if let Err(e) = self.control.await {
            tracing::error!("station control task failed: {e}");
        }
    }
}

/// The link command for a flight action. Emergency is a toggle on the wire
/// (REF bit 8), so it is only sent while the drone is *not* in emergency:
/// pressing it twice must never restart the motors.
fn link_command(action: FlightAction, in_emergency: bool) -> Option<LinkCommand> {
    match action {
        FlightAction::Takeoff => Some(LinkCommand::Takeoff),
        FlightAction::Land => Some(LinkCommand::Land),
        FlightAction::Hover => Some(LinkCommand::Hover),
        FlightAction::Emergency if in_emergency => None,
        FlightAction::Emergency => Some(LinkCommand::Emergency),
    }
}

async fn control_task(
    link: Link,
    mut commands: mpsc::Receiver<StationCommand>,
    telemetry: TelemetryOut,
    cfg: StationConfig,
    mut stop: watch::Receiver<bool>,
) {
    let started = Instant::now();
    let navdata = link.navdata();
    let mut tick = tokio::time::interval(Duration::from_secs_f64(
        1.0 / cfg.telemetry_hz.clamp(1.0, 100.0),
    ));
    tick.set_missed_tick_behavior(MissedTickBehavior::Skip);
    let mut app_gone = false;
    loop {
        tokio::select! {
            _ = stop.wait_for(|s| *s) => break,
            cmd = commands.recv(), if !app_gone => match cmd {
                Some(StationCommand::Flight(action)) => {
                    let in_emergency = navdata.borrow().as_ref().is_some_and(|n| n.state.emergency());
                    match link_command(action, in_emergency) {
                        Some(c) => { tracing::info!("flight command: {}", action.name()); link.send(c) }
                        None => tracing::info!("emergency ignored: the motors are already cut"),
                    }
                }
                None => app_gone = true,
            },
            _ = tick.tick() => {
                let nav = navdata.borrow().as_deref().map(nav_sample);
                let msg = Telemetry::from_link(started.elapsed().as_secs_f64(), nav.as_ref(), link_values(&link.health()), cfg.navdata_stale_ms);
                telemetry.publish(msg);
            }
        }
    }
    link.shutdown().await;
}

/// The demo-block values and state bits the telemetry shows (drone.md §1.2).
pub fn nav_sample(n: &Navdata) -> NavSample {
    let demo = n.demo().unwrap_or_default();
    NavSample {
        ctrl_major: u32::from(demo.ctrl_state.major),
        battery_pct: demo.battery_pct,
        altitude_mm: demo.altitude_mm,
        v_mm_s: [demo.vx, demo.vy, demo.vz],
        theta_phi_psi_mdeg: [demo.theta_mdeg, demo.phi_mdeg, demo.psi_mdeg],
        emergency: n.state.emergency(),
        battery_low: n.state.battery_low(),
        com_lost: n.state.communication_lost(),
    }
}

fn link_values(h: &LinkHealth) -> LinkTelemetry {
    LinkTelemetry {
        navdata_age_ms: h.navdata_age_ms,
        video_fps: h.video_age_ms.map(|_| h.video_fps),
        loss_pct: h.navdata_age_ms.map(|_| h.navdata_loss_pct),
    }
}

async fn video_task(
    mut frames: watch::Receiver<Option<Arc<Frame>>>,
    latest: watch::Receiver<Arc<Telemetry>>,
    out: watch::Sender<Option<Bytes>>,
    cfg: StationConfig,
    mut stop: watch::Receiver<bool>,
) {
    let mut canvas = Mat::default();
    let mut failures = 0u64;
    loop {
        tokio::select! {
            _ = stop.wait_for(|s| *s) => return,
            changed = frames.changed() => if changed.is_err() { return },
        }
        let Some(frame) = frames.borrow_and_update().clone() else {
            continue;
        };
        let telemetry = latest.borrow().clone();
        let cfg = cfg.clone();
        let job = tokio::task::spawn_blocking(move || {
            let jpeg = annotate(&frame.bgr, &telemetry, &mut canvas, &cfg);
            (canvas, jpeg)
        });
        let Ok((back, jpeg)) = job.await else { return };
        canvas = back;
        match jpeg {
            Ok(bytes) => drop(out.send_replace(Some(Bytes::from(bytes)))),
            Err(e) => {
                failures += 1;
                if failures.is_power_of_two() {
                    tracing::warn!("frame not annotated ({failures} so far): {e}");
                }
            }
        }
    }
}

/// Copies the frame, draws the HUD, encodes JPEG (runs on a blocking thread).
fn annotate(
    bgr: &Mat,
    t: &Telemetry,
    canvas: &mut Mat,
    cfg: &StationConfig,
) -> Result<Vec<u8>, hud::HudError> {
    bgr.copy_to(canvas)?;
    if cfg.hud {
        hud::draw(canvas, t)?;
    }
    hud::encode_jpeg(canvas, cfg.jpeg_quality)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn emergency_is_never_sent_twice() {
        assert_eq!(
            link_command(FlightAction::Emergency, false),
            Some(LinkCommand::Emergency)
        );
        assert_eq!(link_command(FlightAction::Emergency, true), None);
        assert_eq!(
            link_command(FlightAction::Takeoff, true),
            Some(LinkCommand::Takeoff)
        );
        assert_eq!(
            link_command(FlightAction::Hover, false),
            Some(LinkCommand::Hover)
        );
        assert_eq!(
            link_command(FlightAction::Land, false),
            Some(LinkCommand::Land)
        );
    }

    #[test]
    fn link_values_are_null_until_data_arrives() {
        let none = link_values(&LinkHealth::default());
        assert_eq!(none, LinkTelemetry::default());
        let h = LinkHealth {
            navdata_age_ms: Some(5),
            video_age_ms: Some(30),
            video_fps: 29.0,
            navdata_loss_pct: 1.5,
            ..LinkHealth::default()
        };
        assert_eq!(
            link_values(&h),
            LinkTelemetry {
                navdata_age_ms: Some(5),
                video_fps: Some(29.0),
                loss_pct: Some(1.5)
            }
        );
    }
}
