//! Resampling a working window out of a frame: the target is always seen at
//! the same size in working pixels, whatever its size in the frame, so the
//! matching cost is fixed and scale steps are continuous (not rounded to
//! whole template pixels). Large reductions go through a Gaussian pyramid
//! first so the bilinear resampling does not alias.
//!
//! The pyramid is built over a region around the windows asked for, not over the whole
//! frame: a person a few tens of pixels high needs a few per cent of a frame's levels. (The
//! tracker reduces frames only for targets above ≈ 64 px a side, so its measured speed-up
//! was within the noise of alternating runs; vision.md §3.5.) The region keeps a guard band
//! wide enough that every pixel a window reads is the one the whole frame's pyramid would
//! give (`GUARD`), so the output is the same to the bit.

use opencv::core::{self, Mat, Rect, Scalar, Size};
use opencv::imgproc;
use opencv::prelude::*;

use crate::tracker::TrackError;

/// A point in frame pixels, pixel-centre convention (pixel (0, 0) covers
/// [−0.5, 0.5)²; a box [x, x + w) has its centre at x + w/2 − 0.5).
pub type Centre = (f64, f64);

/// Deepest pyramid level: a reduction to 1/128 and beyond still reads level 6 bilinearly.
const MAX_LEVEL: u32 = 6;

/// Alignment (frame pixels) of a pyramid region's origin: pyrDown keeps pixel 2j as j, so
/// a region starting at a multiple of 2⁶ maps to whole pixels at every level.
const ALIGN: i32 = 1 << MAX_LEVEL;

/// Guard band (level-k pixels) between a window's footprint and the region's edge inside
/// the frame. Each pyrDown reads two pixels either side, so an edge that is not the frame's
/// changes at most 2 + 1 + ½ + … < 4 pixels of each level; bilinear reading adds one.
const GUARD: i32 = 6;

/// Resampler with its pyramid and matrix buffers, reused from frame to frame.
///
/// Invariant: `levels[..built]` are levels 1, 2, … of the frame's `region` (aligned to
/// `ALIGN`, clipped to the frame), and they equal the whole frame's levels at every pixel
/// at least `GUARD` level pixels inside an edge of `region` that is not the frame's.
#[derive(Default)]
pub struct Sampler {
    levels: Vec<Mat>,
    /// How many of `levels` belong to the current frame.
    built: usize,
    /// The frame region the levels were reduced from.
    region: Rect,
    affine: Mat,
}

impl Sampler {
    /// Forget the previous frame's pyramid (call once per new frame).
    pub fn new_frame(&mut self) {
        self.built = 0;
    }

    /// The pyramid level whose bilinear reduction stays above ½ for `factor`
    /// (working pixels per frame pixel, the smaller of x and y).
    fn level_for(factor: f64) -> u32 {
        let mut k = 0u32;
        while factor * f64::from(1u32 << (k + 1)) <= 1.0 && k < MAX_LEVEL {
            k += 1;
        }
        k
    }

    /// Level `k` (≥ 1) of the frame over a region that holds `footprint` (frame pixels)
    /// with its guard band, and the region's origin. The levels built for an earlier window
    /// of this frame serve when their region holds this one too (a deeper level is then
    /// reduced from them); otherwise they are rebuilt over the union, widened by half the
    /// footprint each way for the windows still to come (they lie around the same target).
    fn level<'a>(
        &'a mut self,
        frame: &'a Mat,
        k: u32,
        footprint: Rect,
    ) -> Result<(&'a Mat, (i32, i32)), TrackError> {
        let whole = Rect::new(0, 0, frame.cols(), frame.rows());
        let guard = GUARD << k;
        let needed = clamped(grown(footprint, guard, guard), whole);
        if self.built == 0 || (self.region & needed) != needed {
            let wide = grown(needed, footprint.width / 2, footprint.height / 2);
            let wanted = if self.built > 0 {
                wide | self.region
            } else {
                wide
            };
            let rebuilt = aligned(wanted) & whole;
            if rebuilt != self.region {
                self.built = 0;
                self.region = rebuilt;
            }
        }
        while self.built < k as usize {
            if self.levels.len() <= self.built {
                self.levels.push(Mat::default());
            }
            let (done, rest) = self.levels.split_at_mut(self.built);
            match done.last() {
                Some(src) => imgproc::pyr_down_def(src, &mut rest[0])?,
                None => imgproc::pyr_down_def(&Mat::roi(frame, self.region)?, &mut rest[0])?,
            }
            self.built += 1;
        }
        Ok((&self.levels[k as usize - 1], (self.region.x, self.region.y)))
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
        let k = Self::level_for(factor.0.min(factor.1));
        let (img, origin) = match k {
            0 => (frame, (0, 0)),
            k => self.level(frame, k, footprint(centre, factor, size))?,
        };
        // Level k holds frame point p at (p − origin) / 2^k (pyrDown keeps pixel 2j as j).
        let down = f64::from(1u32 << k);
        let (fx, fy) = (factor.0 * down, factor.1 * down);
        let (cx, cy) = (
            (centre.0 - f64::from(origin.0)) / down,
            (centre.1 - f64::from(origin.1)) / down,
        );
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

/// The frame pixels a `size` window at `centre` and `factor` reads (bilinearly, so one
/// more all round).
fn footprint(centre: Centre, factor: (f64, f64), size: Size) -> Rect {
    let half = (
        f64::from(size.width) / 2.0 / factor.0,
        f64::from(size.height) / 2.0 / factor.1,
    );
    let (x0, y0) = (
        (centre.0 - half.0).floor() - 1.0,
        (centre.1 - half.1).floor() - 1.0,
    );
    let (x1, y1) = (
        (centre.0 + half.0).ceil() + 1.0,
        (centre.1 + half.1).ceil() + 1.0,
    );
    // A centre far off the frame (a lost target's prediction) must not overflow i32 when the
    // region is grown and aligned; a million pixels is beyond any frame.
    let clamp = |v: f64| v.clamp(-1e6, 1e6) as i32;
    Rect::new(
        clamp(x0),
        clamp(y0),
        clamp(x1) - clamp(x0) + 1,
        clamp(y1) - clamp(y0) + 1,
    )
}

/// `r` with each edge moved into `whole` (a window outside the frame reads the frame's
/// nearest edge pixels, so its region is never empty).
fn clamped(r: Rect, whole: Rect) -> Rect {
    let x = |v: i32| v.clamp(whole.x, whole.x + whole.width - 1);
    let y = |v: i32| v.clamp(whole.y, whole.y + whole.height - 1);
    let (x0, y0) = (x(r.x), y(r.y));
    let (x1, y1) = (x(r.x + r.width - 1), y(r.y + r.height - 1));
    Rect::new(x0, y0, x1 - x0 + 1, y1 - y0 + 1)
}

/// `r` grown by `dx` and `dy` on each side.
fn grown(r: Rect, dx: i32, dy: i32) -> Rect {
    Rect::new(r.x - dx, r.y - dy, r.width + 2 * dx, r.height + 2 * dy)
}

/// `r` with its origin moved down to a multiple of [`ALIGN`] (its far edges stay).
fn aligned(r: Rect) -> Rect {
    let (x, y) = (r.x.div_euclid(ALIGN) * ALIGN, r.y.div_euclid(ALIGN) * ALIGN);
    Rect::new(x, y, r.x + r.width - x, r.y + r.height - y)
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

    /// What `sample` gives when the pyramid is the whole frame's: `frame` reduced `k` times,
    /// then the same bilinear warp.
    fn whole_frame_sample(frame: &Mat, centre: Centre, factor: (f64, f64), size: Size) -> Mat {
        let k = Sampler::level_for(factor.0.min(factor.1));
        let mut img = frame.clone();
        for _ in 0..k {
            let mut down = Mat::default();
            imgproc::pyr_down_def(&img, &mut down).unwrap();
            img = down;
        }
        let d = f64::from(1u32 << k);
        let (fx, fy) = (factor.0 * d, factor.1 * d);
        let rows = [
            [fx, 0.0, f64::from(size.width - 1) / 2.0 - fx * centre.0 / d],
            [
                0.0,
                fy,
                f64::from(size.height - 1) / 2.0 - fy * centre.1 / d,
            ],
        ];
        let affine = Mat::from_slice_2d(&rows).unwrap();
        let mut out = Mat::default();
        imgproc::warp_affine(
            &img,
            &mut out,
            &affine,
            size,
            imgproc::INTER_LINEAR,
            core::BORDER_REPLICATE,
            Scalar::all(0.0),
        )
        .unwrap();
        out
    }

    #[test]
    fn the_region_pyramid_samples_what_the_whole_frames_pyramid_does_to_the_bit() {
        let frame = crate::ttt::synthetic::texture(333, 250, 9, 3, 1.0).unwrap();
        let mut s = Sampler::default();
        let mut rng = 12345u64;
        let mut next = |lo: f64, hi: f64| {
            rng = rng
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            lo + (hi - lo) * ((rng >> 11) as f64 / (1u64 << 53) as f64)
        };
        let mut regions = std::collections::HashSet::new();
        for frame_no in 0..40 {
            s.new_frame();
            // A target somewhere (at times off the frame), then windows around it.
            let (cx, cy) = (next(-40.0, 370.0), next(-40.0, 290.0));
            let side = next(0.02, 0.6);
            for w in 0..5 {
                let centre = (cx + next(-15.0, 15.0), cy + next(-15.0, 15.0));
                let factor = (side * next(0.8, 1.25), side * next(0.8, 1.25));
                let size = Size::new(next(1.0, 100.0) as i32, next(1.0, 12.0) as i32);
                let mut got = Mat::default();
                s.sample(&frame, centre, factor, size, &mut got).unwrap();
                let want = whole_frame_sample(&frame, centre, factor, size);
                let mut diff = Mat::default();
                core::absdiff(&got, &want, &mut diff).unwrap();
                assert_eq!(
                    core::norm_def(&diff).unwrap(),
                    0.0,
                    "frame {frame_no} window {w}: {centre:?} {factor:?} {size:?}"
                );
                regions.insert((s.region.x, s.region.y, s.region.width, s.region.height));
            }
        }
        assert!(regions.len() > 20, "regions of part of the frame were used");
    }

    #[test]
    fn a_deeper_level_inside_the_region_is_reduced_from_the_levels_built() {
        let frame = crate::ttt::synthetic::texture(640, 360, 4, 3, 1.0).unwrap();
        let mut s = Sampler::default();
        s.new_frame();
        let mut out = Mat::default();
        let size = Size::new(20, 20);
        s.sample(&frame, (300.0, 180.0), (0.26, 0.26), size, &mut out)
            .unwrap();
        assert_eq!(s.built, 1, "0.26 → level 1");
        let region = s.region;
        // Scale windows either side of the level boundary (a target near 64 · 2ᵏ px): the
        // region holds the smaller one, so it stays, and level 1 with it.
        s.sample(&frame, (300.0, 180.0), (0.24, 0.24), size, &mut out)
            .unwrap();
        assert_eq!(s.built, 2, "0.24 → level 2");
        assert_eq!(s.region, region, "the region held the window");
        let want = whole_frame_sample(&frame, (300.0, 180.0), (0.24, 0.24), size);
        let mut diff = Mat::default();
        core::absdiff(&out, &want, &mut diff).unwrap();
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
