//! The loop's side of recordings (gcs.md §4): the `RECV`/`RECB` (keys V/B) toggles, auto
//! recording from take-off to landing, one [`TickRecord`] per tick, the annotated frames,
//! the mission's inputs between ticks (the core's journal) and the final map. Everything
//! here only builds small values and queues them without waiting; the files are written on
//! the recorder's own thread.

use std::time::Instant;

use opencv::core::Mat;
use opencv::prelude::*;
use pursuit_drone::autopilot::TickOutput;
use pursuit_drone::command::{Command, Recording};
use pursuit_drone::control::FlightInputs;
use pursuit_drone::mapping::render_png;

use super::{Acquirer, PursuitStatus, Worker};
use crate::pursuit::core::Tracked;
use crate::pursuit::request::MapSnapshot;
use crate::pursuit::JournalEntry;
use crate::recorder::events::BoxRecord;
use crate::recorder::{Data, JournalRecord, RecorderHandle, TickRecord};

/// Side of the final map, px.
const MAP_SIDE_PX: u32 = 500;
/// Path points drawn at most on the final map.
const MAP_POINTS: usize = 4000;

/// The loop's recording state.
pub(super) struct LoopRecording {
    handle: RecorderHandle,
    ticks: u64,
    was_flying: bool,
    /// The running recording was started by `auto` (and is stopped on landing).
    auto_started: bool,
}

impl LoopRecording {
    pub(super) fn new(handle: RecorderHandle) -> Self {
        Self {
            handle,
            ticks: 0,
            was_flying: false,
            auto_started: false,
        }
    }
}

impl<A: Acquirer> Worker<A> {
    /// `RECV` / `RECB` (`on: None` toggles).
    pub(super) fn toggle_recording(&mut self, what: Recording, on: Option<bool>) {
        let Some(rec) = &mut self.rec else {
            return tracing::warn!("recording asked for, but the station has no recorder");
        };
        rec.auto_started = false;
        let (mut video, mut blackbox) = (rec.handle.video_on(), rec.handle.blackbox_on());
        match what {
            Recording::Video => video = on.unwrap_or(!video),
            Recording::Trajectory => blackbox = on.unwrap_or(!blackbox),
        }
        self.set_recording(video, blackbox);
    }

    /// Switches the recorder, starting the core's journal with the blackbox and handing
    /// over the final map when it stops.
    fn set_recording(&mut self, video: bool, blackbox: bool) {
        let Some(handle) = self.rec.as_ref().map(|r| r.handle.clone()) else {
            return;
        };
        let was = handle.blackbox_on();
        let map = (was && !blackbox).then(|| self.map_png()).flatten();
        if was && !blackbox {
            self.journal();
            self.core.journal(false);
        }
        handle.set(video, blackbox, map);
        if blackbox && !was {
            self.core.journal(true);
            self.offer_target(&handle);
        }
    }

    /// The current target's photo and template, at the start of a blackbox.
    fn offer_target(&self, handle: &RecorderHandle) {
        let Some(photo) = self.core.photo().and_then(|p| p.try_clone().ok()) else {
            return;
        };
        let now = Instant::now();
        handle.offer(Data::Journal(JournalRecord::Target(photo), now));
        self.offer_template(handle, now);
    }

    fn offer_template(&self, handle: &RecorderHandle, now: Instant) {
        if let Some(t) = self.core.target().and_then(|t| t.template.try_clone().ok()) {
            handle.offer(Data::Template(t, now));
        }
    }

    /// Hands the core's journal (inputs between ticks) to the blackbox.
    pub(super) fn journal(&mut self) {
        let entries = self.core.take_journal();
        let Some(rec) = &self.rec else { return };
        let now = Instant::now();
        for entry in entries {
            let record = match entry {
                JournalEntry::Target(photo) => {
                    rec.handle
                        .offer(Data::Journal(JournalRecord::Target(photo), now));
                    self.offer_template(&rec.handle, now);
                    continue;
                }
                JournalEntry::ClearTarget => JournalRecord::ClearTarget,
                JournalEntry::Commands(c, t) => JournalRecord::Commands(c, t),
                JournalEntry::FocalPx(f) => JournalRecord::FocalPx(f),
            };
            rec.handle.offer(Data::Journal(record, now));
        }
    }

    /// The trajectory map as PNG (drone.md §4.3): the same snapshot `GET /api/map.png` asks
    /// the core for ([`MapSnapshot::of`]), drawn the same way.
    fn map_png(&self) -> Option<Vec<u8>> {
        let map = MapSnapshot::of(&self.core, MAP_POINTS);
        render_png(&map.cfg, &map.scene(), MAP_SIDE_PX)
            .map_err(|e| tracing::warn!("final map not drawn: {e}"))
            .ok()
    }

    /// Auto recording: on at take-off, off at landing (`[recordings] auto`).
    fn auto(&mut self, flying: bool) {
        let Some(rec) = &mut self.rec else { return };
        let (was, auto) = (
            std::mem::replace(&mut rec.was_flying, flying),
            rec.handle.auto(),
        );
        let idle = !rec.handle.video_on() && !rec.handle.blackbox_on();
        if auto && flying && !was && idle {
            rec.auto_started = true;
            self.set_recording(true, true);
        } else if !flying && was && rec.auto_started {
            rec.auto_started = false;
            self.set_recording(false, false);
        }
    }

    /// One tick to the trajectory and blackbox (frame ticks carry the PaVE number).
    pub(super) fn record_tick(
        &mut self,
        frame: Option<u32>,
        inputs: &FlightInputs,
        tick: &TickOutput,
        tracked: Option<Tracked>,
        landed: u32,
    ) {
        self.auto(inputs.flying);
        let Some(rec) = &mut self.rec else { return };
        rec.ticks += 1;
        if !rec.handle.blackbox_on() {
            return;
        }
        let pilot = self.core.pilot();
        let pose = pilot.pose();
        let vz = self
            .navdata
            .borrow()
            .as_ref()
            .and_then(|n| n.demo())
            .map_or(0.0, |d| f64::from(d.vz) / 1000.0);
        let mode = serde_json::to_value(pilot.autopilot().mode)
            .ok()
            .and_then(|v| v.as_str().map(str::to_owned))
            .unwrap_or_default();
        let record = TickRecord {
            tick: rec.ticks,
            frame,
            inputs: *inputs,
            vz_mps: vz,
            pose: [pose.x, pose.y, pose.z, pose.psi_deg],
            mode,
            order: super::link_command(&tick.order),
            tracked: tracked.map(|t| BoxRecord {
                bbox: [t.bbox.x, t.bbox.y, t.bbox.width, t.bbox.height],
                tier: t.tier,
                p: t.p,
                found: t.found,
            }),
            distance_m: tick.target.map(|t| t.distance_m),
            target_xy: tick.target.map(|t| [t.position.x, t.position.y]),
            landed,
        };
        rec.handle
            .offer(Data::Tick(Box::new(record), Instant::now()));
    }

    /// The annotated frame (after the HUD: what the browser sees) to the video.
    /// Whether the blackbox (and with it the core's journal) is recording.
    pub(super) fn blackbox_recording(&self) -> bool {
        self.rec.as_ref().is_some_and(|r| r.handle.blackbox_on())
    }

    /// A whole command batch into the blackbox, as the core's journal would have noted it.
    pub(super) fn journal_batch(&self, batch: Vec<Command>, now_ms: u64) {
        if let Some(rec) = &self.rec {
            let record = JournalRecord::Commands(batch, now_ms);
            rec.handle.offer(Data::Journal(record, Instant::now()));
        }
    }

    /// Whether the annotated view is being recorded.
    pub(super) fn annotated_recording(&self) -> bool {
        self.rec.as_ref().is_some_and(|r| r.handle.video_on())
    }

    pub(super) fn record_annotated(&self, frame: Mat) {
        if let Some(rec) = self.rec.as_ref().filter(|r| r.handle.video_on()) {
            if !frame.empty() {
                rec.handle.offer(Data::Annotated(frame, Instant::now()));
            }
        }
    }

    /// The recording flags and a recorder alert in the status (gcs.md §1.1 `recording`).
    pub(super) fn recording_status(&self, status: &mut PursuitStatus) {
        let Some(rec) = &self.rec else { return };
        status.recording = crate::pursuit::status::Recording {
            video: rec.handle.video_on(),
            trajectory: rec.handle.blackbox_on(),
        };
        if let Some(alert) = rec.handle.alert() {
            status.alerts.push(alert);
        }
    }
}
