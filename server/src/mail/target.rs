//! A mailed photo becomes the target exactly like an upload (gcs.md §3 "Photos run through GHD
//! exactly like an upload"): decoded under the upload limits on a blocking thread, GHD and
//! the target swap on the loop thread between two ticks, then the target's source is set to
//! `email` with the sender. [`apply`] is the one entry point, so the path can be re-pointed
//! at a station targeting service without touching the rest of the mail module.
//!
//! The reply's pictures (the template PNG, the photo with GHD's part boxes as a JPEG) are
//! drawn and encoded off the loop thread.

use opencv::core::{Mat, Rect, Scalar, Vector};
use opencv::imgcodecs;
use opencv::imgproc;
use opencv::prelude::*;

use crate::app::photo::{self, PhotoError};
use crate::app::{TargetInfo, TargetSource};
use crate::channels::{AppSide, LoopError};
use crate::config::UploadConfig;
use crate::pursuit::CoreError;

/// Tells the app that the current target came from mail `from` (sets `GET /api/target`'s
/// `source: "email"` and `source_from`).
pub type SourceHook = std::sync::Arc<dyn Fn(String) + Send + Sync>;

/// An accepted photo, for the reply.
#[derive(Debug, Clone)]
pub struct Accepted {
    /// The API's view of the target (confidence, part boxes).
    pub info: TargetInfo,
    /// The template, PNG.
    pub template_png: Vec<u8>,
    /// The photo with the part boxes drawn, JPEG.
    pub annotated_jpeg: Vec<u8>,
}

/// Why a photo did not become the target (nothing changed).
#[derive(Debug, thiserror::Error)]
pub enum TargetError {
    /// Not decodable, too large, corrupt.
    #[error(transparent)]
    Photo(#[from] PhotoError),
    /// GHD found no usable person, or the loop refused.
    #[error(transparent)]
    Core(#[from] CoreError),
    /// The loop is busy or stopped.
    #[error(transparent)]
    Loop(#[from] LoopError),
    /// A blocking task died, or OpenCV failed drawing the reply pictures.
    #[error("internal: {0}")]
    Internal(String),
}

impl TargetError {
    /// Whether the photo itself is at fault (the next image of the message may be better).
    pub fn is_photo_problem(&self) -> bool {
        matches!(self, TargetError::Photo(_) | TargetError::Core(_))
    }
}

/// Makes `photo_bytes` the target; on success the source becomes `email` from `sender`.
pub async fn apply(
    station: &AppSide,
    hook: &SourceHook,
    limits: UploadConfig,
    photo_bytes: Vec<u8>,
    sender: &str,
) -> Result<Accepted, TargetError> {
    let photo = tokio::task::spawn_blocking(move || photo::decode(&photo_bytes, &limits))
        .await
        .map_err(|e| TargetError::Internal(e.to_string()))??;
    let (photo, set) = station
        .with_core(move |core, _| {
            let set = core
                .set_target(&photo)
                .map(|t| (TargetInfo::of(t, TargetSource::Email), t.template.clone()));
            (photo, set)
        })
        .await?;
    let (info, template) = set?;
    hook(sender.to_owned());
    let parts = info.parts.clone();
    let (template_png, annotated_jpeg) =
        tokio::task::spawn_blocking(move || pictures(&template, photo, &parts))
            .await
            .map_err(|e| TargetError::Internal(e.to_string()))?
            .map_err(|e| TargetError::Internal(e.to_string()))?;
    Ok(Accepted {
        info,
        template_png,
        annotated_jpeg,
    })
}

fn pictures(
    template: &Mat,
    mut photo: Mat,
    parts: &crate::app::PartBoxes,
) -> opencv::Result<(Vec<u8>, Vec<u8>)> {
    let png = encode(".png", template, &[])?;
    let boxes = [
        (parts.person, Scalar::new(255.0, 255.0, 255.0, 0.0)),
        (parts.head, Scalar::new(0.0, 0.0, 255.0, 0.0)),
        (parts.shoulders, Scalar::new(0.0, 255.0, 255.0, 0.0)),
        (parts.upper_body, Scalar::new(0.0, 255.0, 0.0, 0.0)),
        (parts.lower_body, Scalar::new(255.0, 0.0, 0.0, 0.0)),
    ];
    let thickness = (photo.cols().max(photo.rows()) / 300).max(2);
    for ([x, y, w, h], colour) in boxes {
        imgproc::rectangle(
            &mut photo,
            Rect::new(x, y, w, h),
            colour,
            thickness,
            imgproc::LINE_8,
            0,
        )?;
    }
    let jpeg = encode(".jpg", &photo, &[imgcodecs::IMWRITE_JPEG_QUALITY, 85])?;
    Ok((png, jpeg))
}

fn encode(ext: &str, m: &Mat, params: &[i32]) -> opencv::Result<Vec<u8>> {
    let mut buf = Vector::<u8>::new();
    imgcodecs::imencode(ext, m, &mut buf, &Vector::from_slice(params))?;
    Ok(buf.to_vec())
}
