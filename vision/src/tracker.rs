//! The `Tracker` trait shared by TTT and the OpenCV trackers (vision.md §3).
//!
//! Why a trait: the evaluation harness (`pursuit eval track`), the annotated-video
//! tool and the station's pursuit loop all drive "some tracker" frame by frame;
//! they must be able to swap TTT for OpenCV's KCF, CSRT or MIL without caring which.

pub mod opencv;

use ::opencv::core::{Mat, Rect};

pub use self::opencv::{OpenCvKind, OpenCvTracker};

/// Why a tracker call failed. Bad input (an empty frame, a box outside the
/// frame, `update` before `init`) is reported, never panicked on.
#[derive(Debug, thiserror::Error)]
pub enum TrackError {
    /// An OpenCV call failed.
    #[error("opencv: {0}")]
    Cv(#[from] ::opencv::Error),
    /// A Fourier transform refused its buffers (their lengths did not match its plan).
    #[error("fft: {0}")]
    Fft(#[from] realfft::FftError),
    /// `update` was called before a successful `init`.
    #[error("tracker not initialised")]
    NotInitialised,
    /// The frame is empty or not 8-bit BGR.
    #[error("frame must be a non-empty 8-bit 3-channel BGR image")]
    BadFrame,
    /// The initial box has no area inside the frame.
    #[error("initial box {0:?} has no area inside the frame")]
    BadBox(Rect),
    /// The configuration is inconsistent (e.g. a zero tier capacity).
    #[error("invalid tracker configuration: {0}")]
    Config(String),
}

/// What a tracker reports for one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackOutput {
    /// The target box in frame pixels (0-based, top-left + size). When `found`
    /// is false this is the last known box, so callers always have a box to show.
    pub bbox: Rect,
    /// The tracker's own confidence in [0, 1] (TTT: the combined probability P of
    /// the output region; OpenCV trackers: 1 when found, 0 when lost).
    pub confidence: f64,
    /// Which TTT tier (1 = stable, 2 = unstable, 3 = temporary) gave the output;
    /// `None` for trackers without tiers and for lost frames.
    pub tier: Option<u8>,
    /// Whether the target was found in this frame.
    pub found: bool,
}

/// A single-target tracker: initialise on a box, then follow it frame by frame.
pub trait Tracker {
    /// Start tracking the target inside `bbox` of `frame` (BGR 8-bit). Replaces
    /// any previous target.
    fn init(&mut self, frame: &Mat, bbox: Rect) -> Result<(), TrackError>;
    /// Locate the target in the next frame (same size as the `init` frame).
    fn update(&mut self, frame: &Mat) -> Result<TrackOutput, TrackError>;
    /// The tracker's name as used on the command line and in the JSON (`ttt`, `kcf`, ...).
    fn name(&self) -> &str;
}

/// Check that `frame` is a non-empty 8-bit BGR image (the input contract of every tracker).
pub fn check_frame(frame: &Mat) -> Result<(), TrackError> {
    use ::opencv::prelude::*;
    if frame.empty() || frame.typ() != ::opencv::core::CV_8UC3 {
        return Err(TrackError::BadFrame);
    }
    Ok(())
}

/// Clip `bbox` to the frame, failing when nothing of it remains.
pub fn clip_box(frame: &Mat, bbox: Rect) -> Result<Rect, TrackError> {
    use ::opencv::prelude::*;
    let frame_rect = Rect::new(0, 0, frame.cols(), frame.rows());
    let clipped = bbox & frame_rect;
    if clipped.width <= 0 || clipped.height <= 0 {
        return Err(TrackError::BadBox(bbox));
    }
    Ok(clipped)
}
