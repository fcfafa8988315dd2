//! `pursuit replay DIR` (gcs.md §4): re-runs the pursuit loop offline from a blackbox. The
//! recorded PaVE frames are decoded again, and the recorded inputs drive the SAME
//! [`PursuitCore`] the station's loop thread runs: the photo target, the commands between
//! ticks (with the loop clock they had), then for every tick the recorded navdata inputs,
//! `on_frame` or `on_idle`. No simulator, no sockets. Each replayed order and tracked box is
//! compared with the recorded one.
//!
//! Determinism: the live loop takes a finished GHD result on whatever frame polls after the
//! GHD thread is done, which depends on the machine's speed. The blackbox records how many
//! results each frame took, and the replay makes the core take exactly as many, waiting for
//! them ([`PursuitCore::replay_landings`]). The video tap is forwarded by its own task, so a
//! frame's record can land after the loop's decision on it: the replay holds such a decision,
//! and everything recorded after it, until its frame arrives. What still can differ: a recording started
//! mid-mission (the core's state before its first record is not in it — the pilot starts
//! disarmed and landed), events the recorder dropped (counted in the manifest), and frames
//! the live decoder skipped after a lost packet (replay decodes every frame).

use std::collections::{BTreeMap, VecDeque};
use std::path::Path;

use opencv::core::{Mat, Rect, Vector};
use pursuit_drone::link::LinkCommand;
use pursuit_drone::video::H264Decoder;
use serde::Serialize;

use super::blackbox::{self, CommandsRecord, Kind};
use super::events::{BoxRecord, TickRecord};
use super::framing::{FramingError, Reader, Record};
use crate::config::Config;
use crate::pursuit::task::link_command;
use crate::pursuit::{CoreError, PursuitCore, Step, Tracked};

/// Why a replay could not run.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// No readable blackbox in the folder.
    #[error("{path}: {source}")]
    Open {
        /// The blackbox path.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// The blackbox is not one.
    #[error(transparent)]
    Framing(#[from] FramingError),
    /// The blackbox has no config record to build the loop from.
    #[error("the blackbox has no configuration record")]
    NoConfig,
    /// A record could not be decoded.
    #[error("bad {what} record: {detail}")]
    BadRecord {
        /// Which kind.
        what: &'static str,
        /// Why.
        detail: String,
    },
    /// The loop could not be built (e.g. the detector's data files are missing).
    #[error("pursuit loop: {0}")]
    Core(#[from] CoreError),
    /// The H.264 decoder.
    #[error("video: {0}")]
    Video(#[from] pursuit_drone::video::VideoError),
}

/// The JSON of `pursuit replay` (gcs.md §4: at least `frames`, `orders_equal_share`,
/// `box_iou_mean`).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct ReplayReport {
    /// Frame ticks replayed.
    pub frames: u64,
    /// Idle ticks replayed.
    pub idle_ticks: u64,
    /// Recorded frame ticks whose frame was not in the blackbox (not replayed).
    pub frames_missing: u64,
    /// Replayed orders equal to the recorded ones, of all ticks replayed.
    pub orders_equal: u64,
    /// `orders_equal` / ticks replayed (1 when none).
    pub orders_equal_share: f64,
    /// Frame ticks where the recording or the replay had a tracked box.
    pub boxes_compared: u64,
    /// Mean IoU of the tracked boxes over `boxes_compared` (a box on one side only counts 0;
    /// 1 when none).
    pub box_iou_mean: f64,
    /// The first tick whose order differed.
    pub first_order_difference: Option<u64>,
    /// Records read.
    pub records: u64,
    /// Whether the blackbox ended inside a record (a killed station).
    pub truncated: bool,
}

/// What the replay shows the caller per frame tick (progress, annotated output).
pub struct ReplayedFrame<'a> {
    /// The decoded frame the step was computed on.
    pub frame: &'a Mat,
    /// The replayed step (draw it with [`crate::pursuit::annotate::draw`]).
    pub step: &'a Step,
    /// Monotonic µs since the recording started.
    pub t_us: u64,
}

/// Reads every record of `dir/blackbox.bin` up to the last complete one.
pub fn read_blackbox(dir: &Path) -> Result<(Vec<Record>, bool), ReplayError> {
    let path = dir.join(blackbox::FILE);
    let file = std::fs::File::open(&path).map_err(|source| ReplayError::Open {
        path: path.display().to_string(),
        source,
    })?;
    let mut reader = Reader::new(std::io::BufReader::new(file))?;
    let mut records = Vec::new();
    while let Some(r) = reader.next_record()? {
        records.push(r);
    }
    Ok((records, reader.truncated))
}

fn bad(what: &'static str, detail: impl std::fmt::Display) -> ReplayError {
    ReplayError::BadRecord {
        what,
        detail: detail.to_string(),
    }
}

/// Intersection over union of two boxes.
pub fn iou(a: [i32; 4], b: [i32; 4]) -> f64 {
    let (ra, rb) = (
        Rect::new(a[0], a[1], a[2], a[3]),
        Rect::new(b[0], b[1], b[2], b[3]),
    );
    let inter = ra & rb;
    let i = f64::from(inter.width.max(0)) * f64::from(inter.height.max(0));
    let u = f64::from(ra.area()) + f64::from(rb.area()) - i;
    if u <= 0.0 {
        return if a == b { 1.0 } else { 0.0 };
    }
    i / u
}

fn box_of(t: Option<Tracked>) -> Option<[i32; 4]> {
    t.map(|t| [t.bbox.x, t.bbox.y, t.bbox.width, t.bbox.height])
}

/// The replay's running comparison.
#[derive(Default)]
struct Tally {
    report: ReplayReport,
    iou_sum: f64,
}

impl Tally {
    fn order(&mut self, tick: u64, recorded: &LinkCommand, replayed: &LinkCommand) {
        if recorded == replayed {
            self.report.orders_equal += 1;
        } else if self.report.first_order_difference.is_none() {
            self.report.first_order_difference = Some(tick);
        }
    }

    fn boxes(&mut self, recorded: Option<BoxRecord>, replayed: Option<[i32; 4]>) {
        match (recorded.map(|b| b.bbox), replayed) {
            (None, None) => {}
            (Some(a), Some(b)) => {
                self.report.boxes_compared += 1;
                self.iou_sum += iou(a, b);
            }
            _ => self.report.boxes_compared += 1,
        }
    }

    fn finish(mut self) -> ReplayReport {
        let r = &mut self.report;
        let ticks = r.frames + r.idle_ticks;
        r.orders_equal_share = if ticks == 0 {
            1.0
        } else {
            r.orders_equal as f64 / ticks as f64
        };
        r.box_iou_mean = if r.boxes_compared == 0 {
            1.0
        } else {
            self.iou_sum / r.boxes_compared as f64
        };
        self.report
    }
}

/// The station's configuration from the blackbox's config record.
pub fn recorded_config(records: &[Record]) -> Result<Config, ReplayError> {
    let rec = records
        .iter()
        .find(|r| r.kind == Kind::Config as u8)
        .ok_or(ReplayError::NoConfig)?;
    serde_json::from_slice(&rec.payload).map_err(|e| bad("config", e))
}

/// A blackbox record the core consumes, in recorded order.
enum Event {
    Photo(Mat),
    ClearTarget,
    FocalPx(f64),
    Commands(CommandsRecord),
    Tick(Box<TickRecord>, u64),
}

impl Event {
    /// The event of a non-video record (`None` for records the replay does not use).
    fn of(rec: &Record) -> Result<Option<Self>, ReplayError> {
        Ok(Some(match Kind::of(rec.kind) {
            Some(Kind::Photo) => Event::Photo(png(&rec.payload).map_err(|e| bad("photo", e))?),
            Some(Kind::ClearTarget) => Event::ClearTarget,
            Some(Kind::FocalPx) => {
                Event::FocalPx(serde_json::from_slice(&rec.payload).map_err(|e| bad("focal", e))?)
            }
            Some(Kind::Commands) => Event::Commands(
                serde_json::from_slice(&rec.payload).map_err(|e| bad("commands", e))?,
            ),
            Some(Kind::Decision) => Event::Tick(
                Box::new(serde_json::from_slice(&rec.payload).map_err(|e| bad("decision", e))?),
                rec.t_us,
            ),
            _ => return Ok(None),
        }))
    }
}

/// The decoded frames and what the replay knows about the video so far.
struct Video {
    decoder: H264Decoder,
    frames: BTreeMap<u32, Mat>,
    /// The newest frame number recorded (decoded or not).
    newest: Option<u32>,
}

impl Video {
    /// Whether a tick on frame `n` must wait for video still to come: the video tap is
    /// forwarded by its own task, so a frame's record can land after the loop's decision on
    /// it (decisions are never reordered among themselves).
    fn waits_for(&self, n: u32, eof: bool) -> bool {
        !eof && !self.frames.contains_key(&n) && self.newest.is_none_or(|v| v < n)
    }
}

/// Replays the blackbox of `dir`; `each` sees every replayed frame tick, `progress` gets
/// (records done, records total).
pub fn replay(
    dir: &Path,
    mut each: impl FnMut(ReplayedFrame<'_>),
    mut progress: impl FnMut(u64, u64),
) -> Result<ReplayReport, ReplayError> {
    let (records, truncated) = read_blackbox(dir)?;
    let cfg = recorded_config(&records)?;
    let mut core = PursuitCore::new(cfg.pursuit)?;
    let mut video = Video {
        decoder: H264Decoder::new()?,
        frames: BTreeMap::new(),
        newest: None,
    };
    let mut pending: VecDeque<Event> = VecDeque::new();
    let mut tally = Tally::default();
    let total = records.len() as u64;
    for (i, rec) in records.iter().enumerate() {
        if Kind::of(rec.kind) == Some(Kind::Video) {
            decode(&mut video, rec);
        } else if let Some(event) = Event::of(rec)? {
            pending.push_back(event);
        }
        run(
            &mut core,
            &mut pending,
            &mut video,
            false,
            &mut tally,
            &mut each,
        )?;
        tally.report.records += 1;
        progress(i as u64 + 1, total);
    }
    run(
        &mut core,
        &mut pending,
        &mut video,
        true,
        &mut tally,
        &mut each,
    )?;
    let mut report = tally.finish();
    report.truncated = truncated;
    Ok(report)
}

/// Applies the pending events in order, up to the first tick whose frame may still come
/// (all of them at the end of the blackbox, `eof`).
fn run(
    core: &mut PursuitCore,
    pending: &mut VecDeque<Event>,
    video: &mut Video,
    eof: bool,
    tally: &mut Tally,
    each: &mut impl FnMut(ReplayedFrame<'_>),
) -> Result<(), ReplayError> {
    while let Some(event) = pending.front() {
        if let Event::Tick(d, _) = event {
            if d.frame.is_some_and(|n| video.waits_for(n, eof)) {
                return Ok(());
            }
        }
        match pending.pop_front() {
            Some(Event::Photo(photo)) => drop(core.set_target(&photo)?),
            Some(Event::ClearTarget) => core.clear_target(),
            Some(Event::FocalPx(f)) => core.set_focal_px(f),
            Some(Event::Commands(c)) => drop(core.on_commands(c.commands, c.now_ms)),
            Some(Event::Tick(d, t_us)) => tick(core, &d, t_us, &mut video.frames, tally, each),
            None => {}
        }
    }
    Ok(())
}

/// One recorded tick through the core.
fn tick(
    core: &mut PursuitCore,
    d: &TickRecord,
    t_us: u64,
    frames: &mut BTreeMap<u32, Mat>,
    tally: &mut Tally,
    each: &mut impl FnMut(ReplayedFrame<'_>),
) {
    let Some(n) = d.frame else {
        let out = core.on_idle(&d.inputs);
        tally.report.idle_ticks += 1;
        tally.order(d.tick, &d.order, &link_command(&out.order));
        return;
    };
    // Frames older than this one were skipped by the live loop (latest wins).
    let Some(frame) = frames.remove(&n) else {
        tally.report.frames_missing += 1;
        return;
    };
    frames.retain(|k, _| *k > n);
    core.replay_landings(d.landed);
    let step = core.on_frame(&frame, &d.inputs);
    tally.report.frames += 1;
    tally.order(d.tick, &d.order, &link_command(&step.order));
    tally.boxes(d.tracked, box_of(step.tracked));
    each(ReplayedFrame {
        frame: &frame,
        step: &step,
        t_us,
    });
}

/// Decodes a recorded PaVE frame and keeps it for its tick.
fn decode(video: &mut Video, rec: &Record) {
    let Some((header, h264)) = blackbox::split_video(rec) else {
        return;
    };
    let n = header.frame_number;
    video.newest = Some(video.newest.map_or(n, |v| v.max(n)));
    if let Ok(Some(bgr)) = video.decoder.decode(h264) {
        video.frames.insert(n, bgr);
    }
    // A long run of frames nobody ticked on (video without decisions) must not pile up.
    while video.frames.len() > 64 {
        video.frames.pop_first();
    }
}

fn png(bytes: &[u8]) -> opencv::Result<Mat> {
    let buf = Vector::<u8>::from_slice(bytes);
    opencv::imgcodecs::imdecode(&buf, opencv::imgcodecs::IMREAD_COLOR)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iou_of_boxes() {
        assert_eq!(iou([0, 0, 10, 10], [0, 0, 10, 10]), 1.0);
        assert_eq!(iou([0, 0, 10, 10], [20, 20, 5, 5]), 0.0);
        let half = iou([0, 0, 10, 10], [5, 0, 10, 10]);
        assert!((half - 50.0 / 150.0).abs() < 1e-9, "{half}");
        assert_eq!(iou([0, 0, 0, 0], [0, 0, 0, 0]), 1.0);
    }

    #[test]
    fn a_tick_waits_only_for_a_frame_that_may_still_come() {
        let mut v = Video {
            decoder: H264Decoder::new().expect("decoder"),
            frames: BTreeMap::new(),
            newest: None,
        };
        assert!(v.waits_for(3, false), "no video yet");
        assert!(!v.waits_for(3, true), "the blackbox ended: missing");
        v.newest = Some(2);
        assert!(v.waits_for(3, false), "frame 3 not recorded yet");
        v.newest = Some(4);
        assert!(!v.waits_for(3, false), "frame 3 went by undecoded: missing");
        v.frames.insert(3, Mat::default());
        assert!(!v.waits_for(3, false), "decoded");
    }

    #[test]
    fn the_tally_counts_orders_and_boxes() {
        let mut t = Tally::default();
        t.report.frames = 3;
        t.order(1, &LinkCommand::Hover, &LinkCommand::Hover);
        t.order(2, &LinkCommand::Hover, &LinkCommand::Land);
        t.order(3, &LinkCommand::Land, &LinkCommand::Land);
        let b = BoxRecord {
            bbox: [0, 0, 10, 10],
            tier: Some(1),
            p: 1.0,
            found: true,
        };
        t.boxes(Some(b), Some([0, 0, 10, 10]));
        t.boxes(Some(b), None);
        t.boxes(None, None);
        let r = t.finish();
        assert_eq!(r.orders_equal, 2);
        assert!((r.orders_equal_share - 2.0 / 3.0).abs() < 1e-9);
        assert_eq!(r.first_order_difference, Some(2));
        assert_eq!(r.boxes_compared, 2);
        assert!((r.box_iou_mean - 0.5).abs() < 1e-9);
    }
}
