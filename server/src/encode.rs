//! Image encoding for what the station serves, mails and records: JPEG for the video and the
//! photos, PNG for the templates and snapshots that are read back pixel for pixel.

use opencv::core::{Mat, Vector};
use opencv::imgcodecs;
use opencv::prelude::*;

/// JPEG-encodes a BGR image at `quality` (1–100, clamped).
pub fn jpeg(m: &Mat, quality: i32) -> opencv::Result<Vec<u8>> {
    imencode(
        ".jpg",
        m,
        &[imgcodecs::IMWRITE_JPEG_QUALITY, quality.clamp(1, 100)],
    )
}

/// PNG-encodes an image, lossless, at OpenCV's default compression.
pub fn png(m: &Mat) -> opencv::Result<Vec<u8>> {
    imencode(".png", m, &[])
}

/// An encoder that reports success but writes nothing is an error too, so that no caller
/// serves or stores an empty image.
fn imencode(ext: &str, m: &Mat, params: &[i32]) -> opencv::Result<Vec<u8>> {
    let mut buf = Vector::<u8>::new();
    if !imgcodecs::imencode(ext, m, &mut buf, &Vector::from_slice(params))? || buf.is_empty() {
        return Err(opencv::Error::new(
            opencv::core::StsError,
            format!("the {ext} encoder produced no output"),
        ));
    }
    Ok(buf.to_vec())
}
