//! Resampling a working window out of a frame: the target is always seen at
//! the same size in working pixels, whatever its size in the frame, so the
//! matching cost is fixed and scale steps are continuous (not rounded to
//! whole template pixels). Large reductions go through a Gaussian pyramid
//! first so the bilinear resampling does not alias.

use opencv::core::{self, Mat, Scalar, Size};
use opencv::imgproc;
use opencv::prelude::*;

use crate::tracker::TrackError;

/// A point in frame pixels, pixel-centre convention (pixel (0, 0) covers
/// [−0.5, 0.5)²; a box [x, x + w) has its centre at x + w/2 − 0.5).
pub type Centre = (f64, f64);

/// Resampler with its pyramid and matrix buffers, reused from frame to frame.
#[derive(Default)]
pub struct Sampler {
    /// Pyramid levels 1, 2, … of the current frame (level 0 is the frame).
    levels: Vec<Mat>,
    /// How many of `levels` belong to the current frame.
    built: usize,
    affine: Mat,
}

impl Sampler {
    /// Forget the previous frame's pyramid (call once per new frame).
    pub fn new_frame(&mut self) {
        self.built = 0;
    }

    /// The pyramid level whose bilinear reduction stays above ½ for `factor`
    /// (working pixels per frame pixel, the smaller of x and y), and that level's image.
    fn level<'a>(&'a mut self, frame: &'a Mat, factor: f64) -> Result<(u32, &'a Mat), TrackError> {
        let mut k = 0u32;
        while factor * f64::from(1u32 << (k + 1)) <= 1.0 && k < 6 {
            k += 1;
        }
        while self.built < k as usize {
            if self.levels.len() <= self.built {
                self.levels.push(Mat::default());
            }
            let (done, rest) = self.levels.split_at_mut(self.built);
            let src = done.last().unwrap_or(frame);
            imgproc::pyr_down_def(src, &mut rest[0])?;
            self.built += 1;
        }
        let img = match k {
            0 => frame,
            k => &self.levels[k as usize - 1],
        };
        Ok((k, img))
    }

    /// Fill `out` (BGR, `size`) with the frame around `centre` at `factor`
    /// (x, y) working pixels per frame pixel: the working window's centre pixel
    /// ((size − 1)/2) lands on `centre`. Outside the frame, edge pixels repeat.
    pub fn sample(
        &mut self,
        frame: &Mat,
        centre: Centre,
        factor: (f64, f64),
        size: Size,
        out: &mut Mat,
    ) -> Result<(), TrackError> {
        let mut affine = std::mem::take(&mut self.affine);
        let (k, img) = self.level(frame, factor.0.min(factor.1))?;
        // Level k holds frame point p at p / 2^k (pyrDown keeps pixel 2j as j).
        let down = f64::from(1u32 << k);
        let (fx, fy) = (factor.0 * down, factor.1 * down);
        let (cx, cy) = (centre.0 / down, centre.1 / down);
        let rows = [
            [fx, 0.0, f64::from(size.width - 1) / 2.0 - fx * cx],
            [0.0, fy, f64::from(size.height - 1) / 2.0 - fy * cy],
        ];
        if affine.rows() != 2 || affine.cols() != 3 {
            affine = Mat::new_rows_cols_with_default(2, 3, core::CV_64F, Scalar::all(0.0))?;
        }
        for (r, row) in rows.iter().enumerate() {
            affine.at_row_mut::<f64>(r as i32)?.copy_from_slice(row);
        }
        imgproc::warp_affine(
            img,
            out,
            &affine,
            size,
            imgproc::INTER_LINEAR,
            core::BORDER_REPLICATE,
            Scalar::all(0.0),
        )?;
        self.affine = affine;
        Ok(())
    }
}

/// The f32 feature image NCC runs on: the three BGR channels, not grey as in
/// vision.md §3.1 (NCC summed over the channels, so two regions of equal
/// brightness but different colour no longer match). The grey-NCC variant
/// (also colour weight 0.35 and no drift guard) scored val AUC 0.250 against
/// 0.459 (vision.md §3.5).
pub fn features(bgr: &Mat, out: &mut Mat) -> Result<(), TrackError> {
    Ok(bgr.convert_to(out, core::CV_32F, 1.0, 0.0)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use opencv::core::{Rect, Vec3b};

    /// A frame whose pixel (x, y) has value (x + 3y) mod 256 in every channel.
    fn ramp(cols: i32, rows: i32) -> Mat {
        let mut m =
            Mat::new_rows_cols_with_default(rows, cols, core::CV_8UC3, Scalar::all(0.0)).unwrap();
        for y in 0..rows {
            for (x, px) in m.at_row_mut::<Vec3b>(y).unwrap().iter_mut().enumerate() {
                let v = ((x as i32 + 3 * y) % 256) as u8;
                *px = Vec3b::from([v, v, v]);
            }
        }
        m
    }

    #[test]
    fn unit_factor_sampling_is_an_exact_crop() {
        let frame = ramp(60, 40);
        let mut s = Sampler::default();
        s.new_frame();
        let mut out = Mat::default();
        // Box [10, 21) × [5, 14): centre (15, 9) in pixel-centre coordinates.
        s.sample(&frame, (15.0, 9.0), (1.0, 1.0), Size::new(11, 9), &mut out)
            .unwrap();
        let crop = Mat::roi(&frame, Rect::new(10, 5, 11, 9)).unwrap();
        let mut diff = Mat::default();
        core::absdiff(&out, &crop, &mut diff).unwrap();
        assert_eq!(core::norm_def(&diff).unwrap(), 0.0);
    }

    #[test]
    fn strong_reductions_use_the_pyramid_and_keep_the_centre() {
        let frame = ramp(200, 160);
        let mut s = Sampler::default();
        s.new_frame();
        let mut out = Mat::default();
        s.sample(
            &frame,
            (100.0, 80.0),
            (0.2, 0.25),
            Size::new(21, 21),
            &mut out,
        )
        .unwrap();
        assert_eq!(s.built, 2, "0.2 → level 2 (0.8 bilinear)");
        let centre = out.at_2d::<Vec3b>(10, 10).unwrap()[0];
        let expect = (100 + 3 * 80) % 256;
        assert!(
            (i32::from(centre) - expect).abs() <= 3,
            "{centre} vs {expect}"
        );
    }
}
