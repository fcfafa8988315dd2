//! Deterministic synthetic frames for the tracker's tests and benchmarks: a
//! seeded LCG noise image smoothed by a Gaussian, so NCC peaks are sharp and
//! unique (no randomness crate, identical on every machine).

use opencv::core::{Mat, Size};
use opencv::imgproc;
use opencv::prelude::*;

/// A `cols`×`rows` BGR texture from `seed`, blurred with a `ksize`×`ksize`
/// Gaussian of standard deviation `sigma`.
pub fn texture(cols: i32, rows: i32, seed: u64, ksize: i32, sigma: f64) -> opencv::Result<Mat> {
    let mut s = seed;
    let len = (cols.max(0) * rows.max(0) * 3) as usize;
    let mut data = Vec::with_capacity(len);
    for _ in 0..len {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        data.push((s >> 56) as u8);
    }
    let flat = Mat::new_rows_cols_with_data(rows, cols * 3, &data)?.try_clone()?;
    let m = flat.reshape(3, rows)?.try_clone()?;
    let mut out = Mat::default();
    imgproc::gaussian_blur_def(&m, &mut out, Size::new(ksize, ksize), sigma)?;
    Ok(out)
}
