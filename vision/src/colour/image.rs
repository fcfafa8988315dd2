//! Whole-image plumbing shared by the colour methods: type checks and row-slice pixel maps
//! over OpenCV `Mat`s (vision.md: BGR 8-bit in, RGB maths in [0, 1]), with no per-pixel
//! allocation.

use opencv::core::{Mat, Scalar, Vec3b};
use opencv::prelude::*;

use super::maths::Rgb;
use super::ColourError;

/// Fail with a typed error unless `img` is non-empty and of OpenCV type `typ`.
pub(crate) fn check_type(img: &Mat, typ: i32) -> Result<(), ColourError> {
    if img.empty() {
        return Err(ColourError::EmptyImage);
    }
    if img.typ() != typ {
        return Err(ColourError::WrongType {
            expected: typ,
            found: img.typ(),
        });
    }
    Ok(())
}

/// RGB in [0, 1] of a BGR 8-bit pixel.
#[inline]
pub(crate) fn rgb_of(px: &Vec3b) -> Rgb {
    const K: f64 = 1.0 / 255.0;
    [
        f64::from(px[2]) * K,
        f64::from(px[1]) * K,
        f64::from(px[0]) * K,
    ]
}

/// BGR 8-bit pixel of an RGB colour in [0, 1] (rounded, clamped).
#[inline]
pub(crate) fn to_bgr8(rgb: Rgb) -> Vec3b {
    let q = |v: f64| (v * 255.0).round().clamp(0.0, 255.0) as u8;
    Vec3b::from([q(rgb[2]), q(rgb[1]), q(rgb[0])])
}

/// A new `Mat` of the same size as `src` and type `dst_type` whose every pixel is `f` of the
/// matching `src` pixel (`src` must be of type `src_type`). Works row by row on slices.
pub(crate) fn map_pixels<S: DataType, T: DataType>(
    src: &Mat,
    src_type: i32,
    dst_type: i32,
    mut f: impl FnMut(&S) -> T,
) -> Result<Mat, ColourError> {
    check_type(src, src_type)?;
    let mut dst =
        Mat::new_rows_cols_with_default(src.rows(), src.cols(), dst_type, Scalar::all(0.0))?;
    for row in 0..src.rows() {
        let s = src.at_row::<S>(row)?;
        let d = dst.at_row_mut::<T>(row)?;
        for (o, i) in d.iter_mut().zip(s) {
            *o = f(i);
        }
    }
    Ok(dst)
}

/// Call `f` on every pixel of a BGR 8-bit image (row slices).
pub(crate) fn for_each_pixel(img: &Mat, mut f: impl FnMut(&Vec3b)) -> Result<(), ColourError> {
    check_type(img, opencv::core::CV_8UC3)?;
    for row in 0..img.rows() {
        img.at_row::<Vec3b>(row)?.iter().for_each(&mut f);
    }
    Ok(())
}

/// A binary mask (`CV_8UC1`, 255 where `keep`) of a BGR 8-bit image.
pub(crate) fn mask_of(img: &Mat, mut keep: impl FnMut(&Vec3b) -> bool) -> Result<Mat, ColourError> {
    map_pixels(img, opencv::core::CV_8UC3, opencv::core::CV_8UC1, |px| {
        if keep(px) {
            255u8
        } else {
            0u8
        }
    })
}
