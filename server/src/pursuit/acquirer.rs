//! Who finds the photo's person in frames: the [`Acquirer`] trait, GHD behind it, and the
//! station's pair of GHD variants (one for the photo, one for live frames).

use opencv::core::{Mat, Rect};
use opencv::prelude::*;
use pursuit_vision::acquire::{self, AcquireConfig, AcquireError, Acquisition, PhotoTarget};
use pursuit_vision::ghd::{Ghd, GhdError, Parts, Region};

use super::config::PursuitConfig;

/// Finds the photo's person in frames: GHD in the station; any other person finder (e.g. a
/// fixed set of candidate squares in tests) plugs in the same way.
pub trait Acquirer: Send + Sync + 'static {
    /// Extracts the target (template and parts) from its photo.
    fn photo_target(&self, photo: &Mat, cfg: &AcquireConfig) -> Result<PhotoTarget, AcquireError>;
    /// Scores every person of `frame` against `target` (vision.md §4).
    fn acquire(
        &self,
        frame: &Mat,
        target: &PhotoTarget,
        cfg: &AcquireConfig,
    ) -> Result<Acquisition, AcquireError>;
}

impl Acquirer for Ghd {
    fn photo_target(&self, photo: &Mat, cfg: &AcquireConfig) -> Result<PhotoTarget, AcquireError> {
        PhotoTarget::from_photo(self, photo, cfg)
    }
    fn acquire(
        &self,
        frame: &Mat,
        target: &PhotoTarget,
        cfg: &AcquireConfig,
    ) -> Result<Acquisition, AcquireError> {
        acquire::acquire(self, frame, target, cfg)
    }
}

/// The station's person finder: one GHD detector for the target's photo and
/// one for live frames ([`PursuitConfig::photo_ghd`], [`PursuitConfig::ghd`]).
/// Why two: a photo is one large person whose wrong detection loses the
/// mission before it starts, while a frame must be cheap; each can be set on
/// its own. The photo's is `ghd-cut-cnn` (MTCNN over the whole photo, three
/// GrabCut iterations), the frames' `ghd-cut-cnn-frames` (MTCNN over the
/// whole frame, the cut's colour models from its seeds; vision.md §4.1). The
/// Haar station before it used `ghd-cut-skin` (face checks) on the photo and
/// `ghd-cut-faces` on frames.
#[derive(Debug)]
pub struct StationGhd {
    photo: Ghd,
    frames: Ghd,
}

impl StationGhd {
    /// Both detectors of `cfg`; fails when a cascade is missing.
    pub fn new(cfg: &PursuitConfig) -> Result<Self, GhdError> {
        Ok(Self {
            photo: Ghd::new(cfg.photo_ghd.clone())?,
            frames: Ghd::new(cfg.ghd.clone())?,
        })
    }
}

impl Acquirer for StationGhd {
    fn photo_target(&self, photo: &Mat, cfg: &AcquireConfig) -> Result<PhotoTarget, AcquireError> {
        self.photo.photo_target(photo, cfg)
    }
    fn acquire(
        &self,
        frame: &Mat,
        target: &PhotoTarget,
        cfg: &AcquireConfig,
    ) -> Result<Acquisition, AcquireError> {
        self.frames.acquire(frame, target, cfg)
    }
}

/// The whole of `photo` as the target: template, square and every part are the photo. What a
/// stand-in for GHD's photo analysis answers where the person is known already (the core's
/// tests, `pursuit bench pipeline`, which cuts the photo from a ground-truth box).
pub fn whole_photo_target(photo: &Mat) -> Result<PhotoTarget, AcquireError> {
    let whole = Region::new(0.0, 0.0, f64::from(photo.cols()), f64::from(photo.rows()));
    Ok(PhotoTarget {
        template: photo.try_clone()?,
        square: Rect::new(0, 0, photo.cols(), photo.rows()),
        mask: None,
        garment: None,
        parts: Parts {
            head: whole,
            neck: whole,
            shoulders: whole,
            upper_body: whole,
            lower_body: whole,
            person: whole,
            template: whole,
            face: None,
        },
        probability: 1.0,
    })
}
