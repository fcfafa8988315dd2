//! Decoding an uploaded target photo under limits (gcs.md §5): the header is read first and a
//! photo larger than the configured dimensions is refused before a single pixel is decoded (a
//! decompression bomb costs nothing); the decoder then runs with the same limits on dimensions
//! and memory. A JPEG must be complete: the image crate's decoder is lenient and would return a
//! truncated file with its missing part filled in, so the marker structure is checked to end
//! in EOI first ([`jpeg_is_complete`]).

use std::io::Cursor;

use image::{ImageError, ImageFormat, ImageReader, Limits};
use opencv::core::{Mat, Vec3b, CV_8UC3};
use opencv::prelude::*;

use crate::config::UploadConfig;

/// Bytes per decoded pixel the memory limit allows for (RGBA 8-bit, the widest layout the
/// enabled decoders produce), plus a fixed allowance for decoder buffers.
const BYTES_PER_PIXEL: u64 = 4;
const DECODER_SLACK: u64 = 64 * 1024 * 1024;

/// Why a photo was refused (nothing changed).
#[derive(Debug, thiserror::Error)]
pub enum PhotoError {
    /// Not a JPEG or PNG.
    #[error("not a JPEG or PNG image")]
    NotAnImage,
    /// The header claims more pixels than allowed.
    #[error(
        "image of {width}x{height} px is over the limit ({max_pixels} px, {max_side} px a side)"
    )]
    TooLarge {
        /// Width from the header.
        width: u32,
        /// Height from the header.
        height: u32,
        /// Pixel limit.
        max_pixels: u64,
        /// Side limit.
        max_side: u32,
    },
    /// The data is damaged or cut short.
    #[error("the image is damaged or truncated: {0}")]
    Corrupt(String),
    /// OpenCV could not hold the pixels.
    #[error("opencv: {0}")]
    Cv(#[from] opencv::Error),
}

/// `photo` scaled down (area interpolation) to at most `max_pixels`; a smaller photo is
/// returned as it is.
pub fn downscale(photo: Mat, max_pixels: u64) -> Result<Mat, PhotoError> {
    let pixels = photo.total() as u64;
    if pixels <= max_pixels.max(1) {
        return Ok(photo);
    }
    let f = (max_pixels.max(1) as f64 / pixels as f64).sqrt();
    let size = opencv::core::Size::new(
        ((f64::from(photo.cols()) * f).floor() as i32).max(1),
        ((f64::from(photo.rows()) * f).floor() as i32).max(1),
    );
    let mut out = Mat::default();
    opencv::imgproc::resize(
        &photo,
        &mut out,
        size,
        0.0,
        0.0,
        opencv::imgproc::INTER_AREA,
    )?;
    Ok(out)
}

/// The photo as a BGR 8-bit [`Mat`], or why not.
pub fn decode(bytes: &[u8], limits: &UploadConfig) -> Result<Mat, PhotoError> {
    let format = image::guess_format(bytes).map_err(|_| PhotoError::NotAnImage)?;
    if !matches!(format, ImageFormat::Jpeg | ImageFormat::Png) {
        return Err(PhotoError::NotAnImage);
    }
    let (width, height) = reader(bytes, format)
        .into_dimensions()
        .map_err(|e| PhotoError::Corrupt(e.to_string()))?;
    let pixels = u64::from(width) * u64::from(height);
    if pixels > limits.max_pixels || width.max(height) > limits.max_side {
        return Err(PhotoError::TooLarge {
            width,
            height,
            max_pixels: limits.max_pixels,
            max_side: limits.max_side,
        });
    }
    if format == ImageFormat::Jpeg && !jpeg_is_complete(bytes) {
        return Err(PhotoError::Corrupt(
            "JPEG ends before its end marker".into(),
        ));
    }
    let mut decoder = reader(bytes, format);
    let mut l = Limits::default();
    l.max_image_width = Some(limits.max_side);
    l.max_image_height = Some(limits.max_side);
    l.max_alloc = Some(limits.max_pixels * BYTES_PER_PIXEL + DECODER_SLACK);
    decoder.limits(l);
    let rgb = decoder.decode().map_err(corrupt)?.into_rgb8();
    to_bgr(&rgb)
}

fn reader(bytes: &[u8], format: ImageFormat) -> ImageReader<Cursor<&[u8]>> {
    ImageReader::with_format(Cursor::new(bytes), format)
}

fn corrupt(e: ImageError) -> PhotoError {
    PhotoError::Corrupt(e.to_string())
}

fn to_bgr(rgb: &image::RgbImage) -> Result<Mat, PhotoError> {
    let (w, h) = rgb.dimensions();
    let (w, h) = (to_i32(w)?, to_i32(h)?);
    let mut mat = Mat::new_rows_cols_with_default(h, w, CV_8UC3, Default::default())?;
    let out = mat.data_typed_mut::<Vec3b>()?;
    for (dst, src) in out.iter_mut().zip(rgb.pixels()) {
        let [r, g, b] = src.0;
        *dst = Vec3b::from([b, g, r]);
    }
    Ok(mat)
}

fn to_i32(v: u32) -> Result<i32, PhotoError> {
    i32::try_from(v).map_err(|_| PhotoError::Corrupt("dimension out of range".into()))
}

/// Whether a JPEG's marker structure runs from SOI through every segment and scan to an EOI
/// (ITU T.81 §B.1): segment lengths are followed, entropy-coded data is skipped up to the next
/// marker (`FF 00` is a stuffed byte, `FF D0`–`D7` are restart markers inside a scan).
pub fn jpeg_is_complete(b: &[u8]) -> bool {
    if !b.starts_with(&[0xFF, 0xD8]) {
        return false;
    }
    let mut i = 2;
    loop {
        // Fill bytes (FF FF ...) may precede a marker.
        while b.get(i) == Some(&0xFF) && b.get(i + 1) == Some(&0xFF) {
            i += 1;
        }
        let (Some(0xFF), Some(&marker)) = (b.get(i), b.get(i + 1)) else {
            return false;
        };
        i += 2;
        match marker {
            0xD9 => return true,
            0x01 | 0xD0..=0xD7 => continue, // stand-alone markers
            _ => {}
        }
        let Some(len) = b
            .get(i..i + 2)
            .map(|l| usize::from(u16::from_be_bytes([l[0], l[1]])))
        else {
            return false;
        };
        if len < 2 || i + len > b.len() {
            return false;
        }
        i += len;
        if marker == 0xDA {
            match skip_scan(b, i) {
                Some(next) => i = next,
                None => return false,
            }
        }
    }
}

/// The index of the marker that ends the entropy-coded data starting at `i`.
fn skip_scan(b: &[u8], mut i: usize) -> Option<usize> {
    loop {
        let at = i + b.get(i..)?.iter().position(|&x| x == 0xFF)?;
        match b.get(at + 1)? {
            0x00 | 0xD0..=0xD7 | 0xFF => i = at + 1,
            _ => return Some(at),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn jpeg(w: u32, h: u32) -> Vec<u8> {
        let img = image::RgbImage::from_fn(w, h, |x, y| image::Rgb([x as u8, y as u8, 128]));
        let mut out = Cursor::new(Vec::new());
        img.write_to(&mut out, ImageFormat::Jpeg).unwrap();
        out.into_inner()
    }

    #[test]
    fn a_good_jpeg_decodes_to_bgr() {
        let data = jpeg(64, 48);
        assert!(jpeg_is_complete(&data));
        let mat = decode(&data, &UploadConfig::default()).unwrap();
        assert_eq!((mat.cols(), mat.rows()), (64, 48));
        let px = mat.at_2d::<Vec3b>(10, 60).unwrap();
        assert!(px[0] > 100 && px[2] > 40, "blue 128 first, red ≈ x: {px:?}");
    }

    #[test]
    fn large_photos_are_scaled_to_the_analysis_limit_small_ones_kept() {
        let mat = decode(&jpeg(400, 300), &UploadConfig::default()).unwrap();
        let small = downscale(mat.clone(), 1_000_000).unwrap();
        assert_eq!((small.cols(), small.rows()), (400, 300));
        let scaled = downscale(mat, 30_000).unwrap();
        assert_eq!((scaled.cols(), scaled.rows()), (200, 150), "aspect kept");
        assert!(scaled.total() <= 30_000);
    }

    #[test]
    fn truncated_or_foreign_data_is_refused() {
        let data = jpeg(64, 48);
        for cut in [3, 20, data.len() / 2, data.len() - 2] {
            assert!(!jpeg_is_complete(&data[..cut]), "cut at {cut}");
            assert!(matches!(
                decode(&data[..cut], &UploadConfig::default()),
                Err(PhotoError::Corrupt(_))
            ));
        }
        assert!(matches!(
            decode(b"GIF89a not really", &UploadConfig::default()),
            Err(PhotoError::NotAnImage)
        ));
        assert!(matches!(
            decode(b"hello", &UploadConfig::default()),
            Err(PhotoError::NotAnImage)
        ));
    }

    #[test]
    fn size_limits_apply_before_decoding() {
        let small = UploadConfig {
            max_pixels: 1000,
            ..UploadConfig::default()
        };
        let err = decode(&jpeg(64, 48), &small).unwrap_err();
        assert!(
            matches!(
                err,
                PhotoError::TooLarge {
                    width: 64,
                    height: 48,
                    ..
                }
            ),
            "{err}"
        );
    }
}
