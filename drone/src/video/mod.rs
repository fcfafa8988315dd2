//! H.264 video for the AR.Drone 2.0 stream (drone.md §1.3): the simulator's
//! encoder (BGR frames → Annex-B Baseline, IDR on demand and every N frames) and
//! the link's decoder (Annex-B → 640x360 BGR, dropping frames until the first IDR).
//!
//! Both use openh264 (architecture.md: "H.264 decode (link) and encode
//! (simulator)"); colour conversion is done by OpenCV, which is much faster than
//! openh264's scalar helpers.

mod decoder;
mod encoder;
mod nal;

pub use decoder::H264Decoder;
pub use encoder::{EncodedFrame, EncoderConfig, H264Encoder};
pub use nal::{nal_units, NalType};

/// Displayed frame size of the AR.Drone 2.0 front camera stream (drone.md §1.3).
pub const DISPLAY_WIDTH: i32 = 640;
/// Displayed frame height; the stream is coded with 368 rows (23 macroblocks).
pub const DISPLAY_HEIGHT: i32 = 360;
/// Coded height of the stream: 360 rounded up to whole 16-row macroblocks, as the
/// real drone sends it (PaVE `encoded_height` = 368, drone.md §1.3).
pub const CODED_HEIGHT: i32 = 368;

/// What can go wrong while encoding or decoding video.
#[derive(Debug, thiserror::Error)]
pub enum VideoError {
    /// openh264 reported an error (corrupt bitstream, bad parameters).
    #[error("openh264: {0}")]
    Codec(String),
    /// OpenCV failed during colour conversion or padding.
    #[error("opencv: {0}")]
    OpenCv(#[from] opencv::Error),
    /// The input frame does not have the expected size or type.
    #[error("bad input frame: {0}")]
    BadFrame(String),
}

impl From<openh264::Error> for VideoError {
    fn from(e: openh264::Error) -> Self {
        VideoError::Codec(e.to_string())
    }
}
