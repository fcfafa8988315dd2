//! Adapters for OpenCV's KCF, CSRT (contrib `tracking`) and MIL (`video`)
//! trackers behind [`Tracker`], so the harness runs them side by side with TTT
//! on the same frames (evaluation.md, `pursuit eval track`).

use opencv::core::{Mat, Ptr, Rect};
use opencv::prelude::*;

use super::{check_frame, clip_box, TrackError, TrackOutput, Tracker};

/// Which OpenCV tracker an [`OpenCvTracker`] wraps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OpenCvKind {
    /// Kernelized correlation filter (`cv::TrackerKCF`), default parameters.
    Kcf,
    /// Discriminative correlation filter with channel and spatial reliability (`cv::TrackerCSRT`).
    Csrt,
    /// Multiple-instance learning (`cv::TrackerMIL`).
    Mil,
}

impl OpenCvKind {
    /// Every kind, in the order the harness reports them.
    pub const ALL: [OpenCvKind; 3] = [OpenCvKind::Kcf, OpenCvKind::Csrt, OpenCvKind::Mil];

    /// Command-line / JSON name.
    pub fn name(self) -> &'static str {
        match self {
            OpenCvKind::Kcf => "kcf",
            OpenCvKind::Csrt => "csrt",
            OpenCvKind::Mil => "mil",
        }
    }

    fn create(self) -> opencv::Result<Ptr<opencv::video::Tracker>> {
        Ok(match self {
            OpenCvKind::Kcf => opencv::tracking::TrackerKCF::create_def()?.into(),
            OpenCvKind::Csrt => opencv::tracking::TrackerCSRT::create_def()?.into(),
            OpenCvKind::Mil => opencv::video::TrackerMIL::create_def()?.into(),
        })
    }
}

/// An OpenCV tracker with default parameters. OpenCV trackers cannot be
/// re-initialised reliably, so `init` creates a fresh instance every time.
pub struct OpenCvTracker {
    kind: OpenCvKind,
    inner: Option<Ptr<opencv::video::Tracker>>,
    last: Rect,
}

impl OpenCvTracker {
    /// A tracker of `kind`, not yet initialised.
    pub fn new(kind: OpenCvKind) -> Self {
        Self {
            kind,
            inner: None,
            last: Rect::default(),
        }
    }
}

impl Tracker for OpenCvTracker {
    fn init(&mut self, frame: &Mat, bbox: Rect) -> Result<(), TrackError> {
        check_frame(frame)?;
        let bbox = clip_box(frame, bbox)?;
        let mut tracker = self.kind.create()?;
        tracker.init(frame, bbox)?;
        self.inner = Some(tracker);
        self.last = bbox;
        Ok(())
    }

    fn update(&mut self, frame: &Mat) -> Result<TrackOutput, TrackError> {
        check_frame(frame)?;
        let tracker = self.inner.as_mut().ok_or(TrackError::NotInitialised)?;
        let mut bbox = self.last;
        let found = tracker.update(frame, &mut bbox)?;
        if found {
            self.last = bbox;
        }
        Ok(TrackOutput {
            bbox: self.last,
            confidence: if found { 1.0 } else { 0.0 },
            tier: None,
            found,
        })
    }

    fn name(&self) -> &str {
        self.kind.name()
    }
}
