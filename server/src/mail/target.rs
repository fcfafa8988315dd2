//! A mailed photo becomes the target exactly like an upload (gcs.md §3 "Photos run through GHD
//! exactly like an upload"): [`apply`] hands it to the app's one photo path
//! ([`AppState::target_from_photo`]: decode under the upload limits, GHD off the loop thread,
//! the swap between two ticks, placement into the simulator), with the sender recorded so that
//! `GET /api/target` reports `source: "email"` and who sent it.
//!
//! The reply's pictures (the template PNG, the photo with GHD's part boxes as a JPEG) are
//! drawn and encoded off the loop thread.

use opencv::core::{Mat, Rect, Scalar, Vector};
use opencv::imgcodecs;
use opencv::imgproc;
use opencv::prelude::*;

use crate::app::{AppState, PhotoTargetError, TargetInfo, TargetSource};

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
    /// Not decodable, too large, corrupt, no person, or the loop refused.
    #[error(transparent)]
    Target(#[from] PhotoTargetError),
    /// A blocking task died, or OpenCV failed drawing the reply pictures.
    #[error("internal: {0}")]
    Internal(String),
}

impl TargetError {
    /// Whether the photo itself is at fault (the next image of the message may be better).
    pub fn is_photo_problem(&self) -> bool {
        matches!(
            self,
            TargetError::Target(PhotoTargetError::Photo(_) | PhotoTargetError::Core(_))
        )
    }
}

/// Makes `photo_bytes` the target; on success the source becomes `email` from `sender`.
pub async fn apply(
    app: &AppState,
    photo_bytes: Vec<u8>,
    sender: &str,
) -> Result<Accepted, TargetError> {
    let installed = app
        .target_from_photo(
            photo_bytes.into(),
            TargetSource::Email,
            Some(sender.to_owned()),
        )
        .await?;
    let info = installed.info;
    let parts = info.parts.clone();
    let template = installed.template;
    let jpeg = installed.jpeg;
    let (template_png, annotated_jpeg) = tokio::task::spawn_blocking(move || {
        let photo = imgcodecs::imdecode(&Vector::from_slice(&jpeg), imgcodecs::IMREAD_COLOR)?;
        pictures(&template, photo, &parts)
    })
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
    let png = crate::encode::png(template)?;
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
    let jpeg = crate::encode::jpeg(&photo, 85)?;
    Ok((png, jpeg))
}
