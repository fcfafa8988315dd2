//! One open recording: its folder and the files it writes (gcs.md §4). Everything here runs
//! on the recorder thread; any write error ends the recording (the caller raises the alert).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use opencv::core::Mat;
use opencv::prelude::*;
use pursuit_drone::video::{EncoderConfig, H264Encoder};

use super::blackbox::{self, CommandsRecord, Kind};
use super::events::{Data, JournalRecord, TickRecord};
use super::fmp4::{Fmp4Writer, TIMESCALE};
use super::framing::{write_record, MAGIC};
use super::manifest::{unix_ms_now, Manifest};
use super::trajectory::{self, TrajectoryCsv};

/// The drone's raw H.264 as received, fMP4.
pub const RAW_VIDEO: &str = "video_raw.mp4";
/// The annotated view re-encoded with openh264, fMP4.
pub const ANNOTATED_VIDEO: &str = "video.mp4";
/// The final map.
pub const MAP: &str = "map.png";
/// The effective configuration.
pub const CONFIG: &str = "config.json";
/// The target photo.
pub const PHOTO: &str = "target.png";
/// The target's template.
pub const TEMPLATE: &str = "template.png";

/// A write failure, with what was being written.
pub type WriteError = String;

/// Settings a session needs.
#[derive(Debug, Clone)]
pub struct SessionSettings {
    /// The drone (`sim` or its address), for the manifest.
    pub drone: String,
    /// The effective configuration, JSON.
    pub config_json: Vec<u8>,
    /// fMP4 fragment length, ms.
    pub fragment_ms: u32,
    /// Annotated video bit rate.
    pub bitrate_bps: u32,
}

struct Annotated {
    mp4: Fmp4Writer,
    encoder: H264Encoder,
}

/// An open recording.
pub struct Session {
    dir: PathBuf,
    started: Instant,
    manifest: Manifest,
    settings: SessionSettings,
    csv: Option<TrajectoryCsv>,
    bb: Option<BufWriter<File>>,
    raw: Option<Fmp4Writer>,
    annotated: Option<Annotated>,
    /// Frames counted by finished video files.
    raw_done: u64,
    video_done: u64,
}

fn io<E: std::fmt::Display>(what: &str) -> impl Fn(E) -> WriteError + '_ {
    move |e| format!("{what}: {e}")
}

impl Session {
    /// Creates the folder `root/id` and its manifest.
    pub fn open(root: &Path, id: String, settings: SessionSettings) -> Result<Self, WriteError> {
        let dir = root.join(&id);
        std::fs::create_dir_all(&dir).map_err(io("recording folder"))?;
        let manifest = Manifest::started(id, unix_ms_now(), settings.drone.clone());
        std::fs::write(dir.join(CONFIG), &settings.config_json).map_err(io("config"))?;
        let session = Self {
            dir,
            started: Instant::now(),
            manifest,
            settings,
            csv: None,
            bb: None,
            raw: None,
            annotated: None,
            raw_done: 0,
            video_done: 0,
        };
        session
            .manifest
            .store(&session.dir)
            .map_err(io("manifest"))?;
        Ok(session)
    }

    /// The recording id.
    pub fn id(&self) -> &str {
        &self.manifest.id
    }

    /// Whether the video files are open.
    pub fn video(&self) -> bool {
        self.raw.is_some() || self.annotated.is_some()
    }

    /// Whether the trajectory and blackbox are open.
    pub fn blackbox(&self) -> bool {
        self.bb.is_some()
    }

    fn t_us(&self, at: Instant) -> u64 {
        at.saturating_duration_since(self.started).as_micros() as u64
    }

    /// Opens or closes the video files.
    pub fn set_video(&mut self, on: bool) -> Result<(), WriteError> {
        if on == self.video() {
            return Ok(());
        }
        if !on {
            return self.close_video();
        }
        let (w, h) = (
            pursuit_drone::video::DISPLAY_WIDTH,
            pursuit_drone::video::DISPLAY_HEIGHT,
        );
        let frag = self.settings.fragment_ms;
        self.raw = Some(
            Fmp4Writer::create(&self.dir.join(RAW_VIDEO), w as u32, h as u32, frag)
                .map_err(io("raw video"))?,
        );
        let enc_cfg = EncoderConfig {
            bitrate_bps: self.settings.bitrate_bps,
            idr_interval: 30,
            fps: 30.0,
        };
        let encoder = H264Encoder::drone(&enc_cfg).map_err(io("H.264 encoder"))?;
        let mp4 = Fmp4Writer::create(&self.dir.join(ANNOTATED_VIDEO), w as u32, h as u32, frag)
            .map_err(io("annotated video"))?;
        self.annotated = Some(Annotated { mp4, encoder });
        Ok(())
    }

    fn close_video(&mut self) -> Result<(), WriteError> {
        if let Some(raw) = self.raw.take() {
            self.raw_done += raw.finish().map_err(io("raw video"))?;
        }
        if let Some(a) = self.annotated.take() {
            self.video_done += a.mp4.finish().map_err(io("annotated video"))?;
        }
        Ok(())
    }

    /// Opens (with the config record) or closes the trajectory and blackbox; the map PNG
    /// is written when they close.
    pub fn set_blackbox(&mut self, on: bool, map_png: Option<&[u8]>) -> Result<(), WriteError> {
        if on == self.blackbox() {
            return Ok(());
        }
        if on {
            self.csv = Some(
                TrajectoryCsv::create(&self.dir.join(trajectory::FILE))
                    .map_err(io("trajectory"))?,
            );
            let mut bb = BufWriter::new(
                File::create(self.dir.join(blackbox::FILE)).map_err(io("blackbox"))?,
            );
            bb.write_all(MAGIC).map_err(io("blackbox"))?;
            let config = self.settings.config_json.clone();
            write_record(&mut bb, Kind::Config as u8, 0, &config).map_err(io("blackbox"))?;
            self.bb = Some(bb);
            return Ok(());
        }
        if let Some(csv) = self.csv.take() {
            csv.finish().map_err(io("trajectory"))?;
        }
        if let Some(mut bb) = self.bb.take() {
            bb.flush().map_err(io("blackbox"))?;
            bb.get_ref().sync_all().map_err(io("blackbox"))?;
        }
        if let Some(png) = map_png {
            std::fs::write(self.dir.join(MAP), png).map_err(io("map"))?;
        }
        Ok(())
    }

    fn record(&mut self, kind: Kind, at: Instant, payload: &[u8]) -> Result<(), WriteError> {
        let t = self.t_us(at);
        if let Some(bb) = self.bb.as_mut() {
            write_record(bb, kind as u8, t, payload).map_err(io("blackbox"))?;
        }
        Ok(())
    }

    /// Writes one event to the files it belongs to.
    pub fn data(&mut self, data: Data) -> Result<(), WriteError> {
        match data {
            Data::Tick(tick, at) => self.tick(&tick, at),
            Data::Journal(entry, at) => self.journal(entry, at),
            Data::Annotated(bgr, at) => self.annotated(&bgr, at),
            Data::Template(bgr, at) => self.image(&bgr, at, Kind::Template, TEMPLATE),
            Data::Navdata(t) => self.record(Kind::Navdata, t.at, &t.bytes),
            Data::At(t) => self.record(Kind::At, t.at, &t.bytes),
            Data::Video(v) => {
                let pts = self.pts(v.at);
                if let Some(raw) = self.raw.as_mut() {
                    raw.write(&v.frame.payload, v.frame.header.is_idr(), pts)
                        .map_err(io("raw video"))?;
                }
                if self.bb.is_some() {
                    let payload = blackbox::video_payload(&v.frame.header, &v.frame.payload);
                    self.record(Kind::Video, v.at, &payload)?;
                }
                Ok(())
            }
        }
    }

    fn pts(&self, at: Instant) -> u64 {
        let s = at.saturating_duration_since(self.started).as_secs_f64();
        (s * f64::from(TIMESCALE)) as u64
    }

    fn tick(&mut self, tick: &TickRecord, at: Instant) -> Result<(), WriteError> {
        if self.bb.is_none() {
            return Ok(());
        }
        let t = at.saturating_duration_since(self.started).as_secs_f64();
        if let Some(csv) = self.csv.as_mut() {
            csv.row(t, tick).map_err(io("trajectory"))?;
        }
        let json = serde_json::to_vec(tick).map_err(io("decision"))?;
        self.record(Kind::Decision, at, &json)?;
        self.manifest.ticks += 1;
        Ok(())
    }

    fn journal(&mut self, entry: JournalRecord, at: Instant) -> Result<(), WriteError> {
        match entry {
            JournalRecord::Target(photo) => self.image(&photo, at, Kind::Photo, PHOTO),
            JournalRecord::ClearTarget => self.record(Kind::ClearTarget, at, &[]),
            JournalRecord::FocalPx(f) => {
                let json = serde_json::to_vec(&f).map_err(io("focal"))?;
                self.record(Kind::FocalPx, at, &json)
            }
            JournalRecord::Commands(commands, now_ms) => {
                let rec = CommandsRecord { now_ms, commands };
                let json = serde_json::to_vec(&rec).map_err(io("commands"))?;
                self.record(Kind::Commands, at, &json)
            }
        }
    }

    /// A PNG both as a file (the latest) and as a blackbox record.
    fn image(&mut self, bgr: &Mat, at: Instant, kind: Kind, file: &str) -> Result<(), WriteError> {
        if self.bb.is_none() {
            return Ok(());
        }
        let png = crate::encode::png(bgr).map_err(io("png"))?;
        std::fs::write(self.dir.join(file), &png).map_err(io(file))?;
        self.record(kind, at, &png)
    }

    fn annotated(&mut self, bgr: &Mat, at: Instant) -> Result<(), WriteError> {
        let pts = self.pts(at);
        let Some(a) = self.annotated.as_mut() else {
            return Ok(());
        };
        if bgr.cols() != pursuit_drone::video::DISPLAY_WIDTH
            || bgr.rows() != pursuit_drone::video::DISPLAY_HEIGHT
        {
            return Ok(());
        }
        let enc = a.encoder.encode_bgr(bgr).map_err(io("H.264 encoder"))?;
        a.mp4
            .write(&enc.annexb, enc.is_idr, pts)
            .map_err(io("annotated video"))
    }

    /// Pushes buffered rows and records to disk and rewrites the manifest.
    pub fn flush(&mut self, dropped: u64) -> Result<(), WriteError> {
        if let Some(csv) = self.csv.as_mut() {
            csv.flush().map_err(io("trajectory"))?;
        }
        if let Some(bb) = self.bb.as_mut() {
            bb.flush().map_err(io("blackbox"))?;
        }
        self.update_manifest(dropped)
    }

    fn update_manifest(&mut self, dropped: u64) -> Result<(), WriteError> {
        let m = &mut self.manifest;
        m.duration_s = self.started.elapsed().as_secs_f64();
        m.dropped = dropped;
        m.raw_frames = self.raw_done + self.raw.as_ref().map_or(0, Fmp4Writer::frames);
        m.video_frames = self.video_done + self.annotated.as_ref().map_or(0, |a| a.mp4.frames());
        m.scan_files(&self.dir).map_err(io("manifest"))?;
        m.store(&self.dir).map_err(io("manifest"))
    }

    /// Closes every file and writes the final manifest (with `error` when the recording
    /// ended on a write failure). Returns the first error met while closing.
    pub fn finish(
        mut self,
        map_png: Option<&[u8]>,
        dropped: u64,
        error: Option<WriteError>,
    ) -> Result<(), WriteError> {
        let video = self.close_video();
        let bb = self.set_blackbox(false, map_png);
        self.manifest.stopped_unix_ms = Some(unix_ms_now());
        self.manifest.error = error
            .or_else(|| video.clone().err())
            .or_else(|| bb.clone().err());
        let m = self.update_manifest(dropped);
        video.and(bb).and(m)
    }
}
