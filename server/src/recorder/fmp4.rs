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
    last_dts: Option<u64>,
    frames: u64,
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
            last_dts: None,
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
        let mut t = pts.saturating_sub(first);
        if let Some(last) = self.last_dts {
            t = t.max(last + 1);
        }
        self.last_dts = Some(t);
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
