//! H.264 into fragmented MP4 (gcs.md §4: a crash leaves a playable prefix): the init segment
//! (ftyp + moov) is written when the first IDR brings SPS and PPS, then one `moof + mdat`
//! fragment every `fragment_ms`, each flushed to the file as it is made. Muxing is muxide's;
//! the stream is not re-encoded.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use muxide::codec::{annexb_to_avcc, extract_avc_config};
use muxide::fragmented::{FragmentConfig, FragmentedMuxer};

/// The MP4 clock: 90 kHz, the usual video timescale.
pub const TIMESCALE: u32 = 90_000;

/// Why a frame could not be written.
#[derive(Debug, thiserror::Error)]
pub enum Fmp4Error {
    /// The file could not be written.
    #[error("video file: {0}")]
    Io(#[from] std::io::Error),
    /// The muxer refused the stream.
    #[error("mp4 muxer: {0}")]
    Mux(String),
}

/// One fMP4 file being written.
pub struct Fmp4Writer {
    file: BufWriter<File>,
    size: (u32, u32),
    fragment_ms: u32,
    muxer: Option<FragmentedMuxer>,
    first_pts: Option<u64>,
    clock: FragmentClock,
    frames: u64,
}

/// Where the muxer will place the next fragment. muxide does not take a fragment's start from
/// its first sample: it starts fragment k+1 at fragment k's last timestamp plus k's mean frame
/// interval. A frame that comes sooner than that (a loaded loop delivers frames in bursts)
/// would be placed before the previous fragment's last frame, and players drop frames whose
/// decode time goes back. So no frame after a flush is stamped before that start
/// (docs/recordings.md, on SIGTERM). Timestamps are also strictly increasing.
#[derive(Debug, Default)]
struct FragmentClock {
    /// The last timestamp given, if any.
    last: Option<u64>,
    /// The first timestamp of the open fragment (meaningful while `queued > 0`).
    first: u64,
    /// Frames in the open fragment.
    queued: u64,
    /// The earliest timestamp the next frame may have.
    next_start: u64,
}

impl FragmentClock {
    /// muxide's interval for a fragment of one frame: 1/30 s.
    const ONE_FRAME: u64 = TIMESCALE as u64 / 30;

    /// The timestamp to give a frame due at `t`: after the last one, and never before the
    /// open fragment's start.
    fn stamp(&mut self, t: u64) -> u64 {
        let after_last = self.last.map_or(0, |l| l + 1);
        let t = t.max(self.next_start).max(after_last);
        if self.queued == 0 {
            self.first = t;
        }
        self.last = Some(t);
        self.queued += 1;
        t
    }

    /// The open fragment was written: the next one starts where the muxer puts it.
    fn flushed(&mut self) {
        let Some(last) = self.last.filter(|_| self.queued > 0) else {
            return;
        };
        let interval = match self.queued {
            1 => Self::ONE_FRAME,
            n => (last - self.first) / (n - 1),
        };
        self.next_start = last + interval;
        self.queued = 0;
    }
}

impl Fmp4Writer {
    /// Creates `path` for a `width`x`height` stream.
    pub fn create(path: &Path, width: u32, height: u32, fragment_ms: u32) -> std::io::Result<Self> {
        Ok(Self {
            file: BufWriter::new(File::create(path)?),
            size: (width, height),
            fragment_ms: fragment_ms.max(100),
            muxer: None,
            first_pts: None,
            clock: FragmentClock::default(),
            frames: 0,
        })
    }

    /// Frames written so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Adds one Annex-B access unit at `pts` (90 kHz, any origin; made strictly increasing).
    /// Frames before the first IDR are skipped (nothing could decode them).
    pub fn write(&mut self, annexb: &[u8], is_idr: bool, pts: u64) -> Result<(), Fmp4Error> {
        if self.muxer.is_none() {
            if !is_idr {
                return Ok(());
            }
            self.start(annexb)?;
        }
        let first = *self.first_pts.get_or_insert(pts);
        let t = self.clock.stamp(pts.saturating_sub(first));
        let avcc = annexb_to_avcc(annexb);
        let Some(muxer) = self.muxer.as_mut() else {
            return Ok(());
        };
        muxer
            .write_video(t, t, &avcc, is_idr)
            .map_err(|e| Fmp4Error::Mux(e.to_string()))?;
        self.frames += 1;
        if muxer.ready_to_flush() {
            self.flush_fragment()?;
        }
        Ok(())
    }

    fn start(&mut self, idr: &[u8]) -> Result<(), Fmp4Error> {
        let avc = extract_avc_config(idr)
            .ok_or_else(|| Fmp4Error::Mux("the IDR carries no SPS/PPS".into()))?;
        let mut cfg = FragmentConfig::new(self.size.0, self.size.1, TIMESCALE)
            .with_fragment_duration_ms(self.fragment_ms);
        cfg.sps = avc.sps;
        cfg.pps = avc.pps;
        let mut muxer = FragmentedMuxer::new(cfg).map_err(|e| Fmp4Error::Mux(e.to_string()))?;
        self.file.write_all(&muxer.init_segment())?;
        self.file.flush()?;
        self.muxer = Some(muxer);
        Ok(())
    }

    /// Writes the queued frames as one fragment and pushes it to the file.
    pub fn flush_fragment(&mut self) -> Result<(), Fmp4Error> {
        if let Some(segment) = self.muxer.as_mut().and_then(FragmentedMuxer::flush_segment) {
            self.clock.flushed();
            self.file.write_all(&segment)?;
            self.file.flush()?;
        }
        Ok(())
    }

    /// The last fragment, then the file is synced and closed.
    pub fn finish(mut self) -> Result<u64, Fmp4Error> {
        self.flush_fragment()?;
        self.file.flush()?;
        self.file.get_ref().sync_all()?;
        Ok(self.frames)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use opencv::core::{Mat, Scalar, CV_8UC3};
    use pursuit_drone::video::{EncoderConfig, H264Encoder, DISPLAY_HEIGHT, DISPLAY_WIDTH};
    use std::process::Command;

    /// Frames decoded by ffprobe (the player's view of the file).
    fn ffprobe_frames(path: &Path) -> u64 {
        let out = Command::new("ffprobe")
            .args(["-v", "error", "-count_frames", "-select_streams", "v:0"])
            .args(["-show_entries", "stream=nb_read_frames", "-of", "csv=p=0"])
            .arg(path)
            .output()
            .unwrap_or_else(|e| panic!("ffprobe missing ({e}): run `make deps`"));
        let text = String::from_utf8_lossy(&out.stdout);
        text.trim()
            .parse()
            .unwrap_or_else(|e| panic!("ffprobe said {text:?}: {e}"))
    }

    /// A loaded loop delivers frames in bursts: a frame right after a fragment boundary
    /// arrives sooner than the fragment's average interval. Every frame must still play.
    #[test]
    fn frames_bunched_at_fragment_boundaries_all_play() {
        let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
        let path = dir.path().join("v.mp4");
        let (w, h) = (DISPLAY_WIDTH, DISPLAY_HEIGHT);
        let mut mp4 =
            Fmp4Writer::create(&path, w as u32, h as u32, 100).unwrap_or_else(|e| panic!("{e}"));
        let cfg = EncoderConfig {
            bitrate_bps: 500_000,
            idr_interval: 30,
            fps: 30.0,
        };
        let mut enc = H264Encoder::drone(&cfg).unwrap_or_else(|e| panic!("{e}"));
        let mut pts = 0;
        for i in 0..60u32 {
            // Four frames 33 ms apart close a 100 ms fragment; a burst 5 ms apart follows.
            let burst = i % 25 >= 4;
            let grey = Scalar::all(f64::from(i * 4));
            let bgr = Mat::new_rows_cols_with_default(h, w, CV_8UC3, grey)
                .unwrap_or_else(|e| panic!("{e}"));
            let frame = enc.encode_bgr(&bgr).unwrap_or_else(|e| panic!("{e}"));
            pts += if burst { 450 } else { 3000 };
            mp4.write(&frame.annexb, frame.is_idr, pts)
                .unwrap_or_else(|e| panic!("{e}"));
        }
        let written = mp4.finish().unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(written, 60);
        assert_eq!(ffprobe_frames(&path), written, "every frame written plays");
    }
}
