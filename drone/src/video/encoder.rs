//! The simulator's H.264 encoder: 640x360 BGR frames → Annex-B Baseline at the
//! drone's coded size 640x368 (drone.md §1.3).

use super::nal::{nal_units, NalType};
use super::{VideoError, CODED_HEIGHT, DISPLAY_HEIGHT, DISPLAY_WIDTH};
use opencv::core::{Mat, MatTraitConst, MatTraitConstManual, Scalar, BORDER_REPLICATE, CV_8UC3};
use opencv::imgproc;
use openh264::encoder::{
    BitRate, Encoder, EncoderConfig as OhConfig, FrameRate, IntraFramePeriod, RateControlMode,
};
use openh264::formats::YUVSlices;
use openh264::OpenH264API;
use serde::{Deserialize, Serialize};

/// Encoder tunables.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct EncoderConfig {
    /// Target bitrate in bit/s; the real drone streams 1–4 Mbit/s.
    pub bitrate_bps: u32,
    /// A forced IDR every this many frames (drone.md §1.3: "an IDR every ~15 frames").
    pub idr_interval: u32,
    /// Nominal frame rate given to the rate control (drone.md §1.3: ~30 fps).
    pub fps: f32,
}

impl Default for EncoderConfig {
    fn default() -> Self {
        EncoderConfig {
            bitrate_bps: 1_500_000,
            idr_interval: 15,
            fps: 30.0,
        }
    }
}

/// One encoded frame, ready to be wrapped in a PaVE header.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct EncodedFrame {
    /// The Annex-B byte stream (SPS + PPS + IDR slice for an IDR, else one P slice).
    pub annexb: Vec<u8>,
    /// Whether this is an IDR frame (PaVE `frame_type` 1, else 3).
    pub is_idr: bool,
    /// Bytes of the SPS unit including its start code (PaVE `header1_size`), 0 if none.
    pub sps_len: u8,
    /// Bytes of the PPS unit including its start code (PaVE `header2_size`), 0 if none.
    pub pps_len: u8,
}

/// openh264 encoder producing a Baseline stream with IDRs on demand and every
/// `idr_interval` frames.
pub struct H264Encoder {
    encoder: Encoder,
    width: i32,
    height: i32,
    idr_interval: u32,
    since_idr: Option<u32>,
    padded: Mat,
    yuv: Mat,
}

impl H264Encoder {
    /// An encoder for `width` x `height` BGR frames (coded height rounded up to
    /// a multiple of 16 by replicating the last row, like the drone's 368 rows).
    pub fn new(
        width: i32,
        height: i32,
        bitrate: u32,
        idr_interval: u32,
    ) -> Result<Self, VideoError> {
        let config = EncoderConfig {
            bitrate_bps: bitrate,
            idr_interval,
            ..EncoderConfig::default()
        };
        Self::with_config(width, height, &config)
    }

    /// An encoder for `width` x `height` frames with the given tunables.
    pub fn with_config(width: i32, height: i32, cfg: &EncoderConfig) -> Result<Self, VideoError> {
        if width <= 0 || height <= 0 || width % 16 != 0 {
            return Err(VideoError::BadFrame(format!(
                "unsupported size {width}x{height}"
            )));
        }
        // Baseline is openh264's default profile; single-threaded (the machine is shared);
        // no frame skipping so every rendered frame becomes one PaVE frame.
        let config = OhConfig::new()
            .bitrate(BitRate::from_bps(cfg.bitrate_bps))
            .rate_control_mode(RateControlMode::Bitrate)
            .max_frame_rate(FrameRate::from_hz(cfg.fps))
            .skip_frames(false)
            .scene_change_detect(false)
            .intra_frame_period(IntraFramePeriod::from_num_frames(0))
            .num_threads(1);
        let encoder = Encoder::with_api_config(OpenH264API::from_source(), config)?;
        Ok(H264Encoder {
            encoder,
            width,
            height,
            idr_interval: cfg.idr_interval.max(1),
            since_idr: None,
            padded: Mat::default(),
            yuv: Mat::default(),
        })
    }

    /// The drone's front stream (640x360 displayed) with the given tunables.
    pub fn drone(cfg: &EncoderConfig) -> Result<Self, VideoError> {
        Self::with_config(DISPLAY_WIDTH, DISPLAY_HEIGHT, cfg)
    }

    /// Height actually coded (multiple of 16).
    pub fn coded_height(&self) -> i32 {
        coded_height_of(self.height)
    }

    /// Make the next frame an IDR (a new video client must start with one).
    pub fn request_idr(&mut self) {
        self.since_idr = None;
    }

    /// Encode one BGR frame of the configured size.
    pub fn encode_bgr(&mut self, bgr: &Mat) -> Result<EncodedFrame, VideoError> {
        self.check_frame(bgr)?;
        let coded_h = self.coded_height();
        opencv::core::copy_make_border(
            bgr,
            &mut self.padded,
            0,
            coded_h - self.height,
            0,
            0,
            BORDER_REPLICATE,
            Scalar::all(0.0),
        )?;
        imgproc::cvt_color(&self.padded, &mut self.yuv, imgproc::COLOR_BGR2YUV_I420, 0)?;
        let force = match self.since_idr {
            None => true,
            Some(n) => n + 1 >= self.idr_interval,
        };
        if force {
            self.encoder.force_intra_frame();
        }
        let annexb = {
            let data = self.yuv.data_bytes()?;
            let (w, h) = (self.width as usize, coded_h as usize);
            let (y, rest) = data.split_at(w * h);
            let (u, v) = rest.split_at(w * h / 4);
            let src = YUVSlices::new((y, u, v), (w, h), (w, w / 2, w / 2));
            self.encoder.encode(&src)?.to_vec()
        };
        let frame = describe(annexb);
        self.since_idr = if frame.is_idr {
            Some(0)
        } else {
            self.since_idr.map(|n| n + 1)
        };
        Ok(frame)
    }

    fn check_frame(&self, bgr: &Mat) -> Result<(), VideoError> {
        if bgr.cols() != self.width || bgr.rows() != self.height || bgr.typ() != CV_8UC3 {
            return Err(VideoError::BadFrame(format!(
                "expected {}x{} BGR, got {}x{} type {}",
                self.width,
                self.height,
                bgr.cols(),
                bgr.rows(),
                bgr.typ()
            )));
        }
        Ok(())
    }
}

/// Classify an encoded access unit and measure its parameter sets.
fn describe(annexb: Vec<u8>) -> EncodedFrame {
    let units = nal_units(&annexb);
    let len_of = |t: NalType| {
        units
            .iter()
            .find(|u| u.0 == t)
            .map_or(0, |u| u8::try_from(u.1.len()).unwrap_or(u8::MAX))
    };
    let is_idr = units.iter().any(|u| u.0 == NalType::Idr);
    let (sps_len, pps_len) = (len_of(NalType::Sps), len_of(NalType::Pps));
    EncodedFrame {
        annexb,
        is_idr,
        sps_len,
        pps_len,
    }
}

/// The coded height the drone uses for a displayed height (drone.md §1.3: 360 → 368).
pub const fn coded_height_of(display: i32) -> i32 {
    (display + 15) / 16 * 16
}

const _: () = assert!(coded_height_of(DISPLAY_HEIGHT) == CODED_HEIGHT);
