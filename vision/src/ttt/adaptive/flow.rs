//! The box's scale change between two frames measured from how points move, not from a
//! template: median flow (Kalal, Mikolajczyk and Matas 2010; vision.md §3.5). A 10 × 10 grid
//! of points over the box is followed by pyramidal Lucas–Kanade from the previous working
//! window to the current one and back again. The points whose forward–backward error is above
//! the median are dropped, and the scale is the median, over pairs of the points that are left,
//! of their distance after over their distance before.
//!
//! Why: the blended template learns the box's content at the box's own size, so it agrees
//! with itself at that size. A target that grows or shrinks by a per cent a frame is then
//! never seen to: at ±5 % neither template scores better, and the box lags a several-fold
//! change (`--zoom 3`: size_log_ratio −0.45 on dev, where a fixed box scores −0.55). The
//! points' spread follows the target whatever the templates have learned.
//!
//! Both windows are sampled at the same working factor, so the scale is the content's own
//! change between the frames. Each window's pyramid is built once and serves both directions.
//!
//! MedianFlow's failure check is kept too, in the box's own units: when the points' median
//! forward–backward error exceeds `max_step` box sides, twice the largest displacement the
//! largest allowed step gives a point at the box's rim, the measurement's noise is larger than
//! any scale it may report and nothing is measured (Kalal et al. use 10 px at full
//! resolution). With the 0.1 step that is 3.2 working pixels, which 13 of the 2515 measurements
//! on the development sequences exceed: 12 while skaters cross in OTB_Skating1, one on
//! DTB70_Surfing06's spray (vision.md §3.5).

use opencv::core::{self, Mat, Point2f, Size, TermCriteria, Vector};
use opencv::imgproc;
use opencv::prelude::*;
use opencv::video;

use crate::tracker::TrackError;

/// Points a side of the grid over the box: MedianFlow's 10 × 10.
const GRID: usize = 10;

/// Side of the Lucas–Kanade window (working pixels): about a quarter of the 32 px template,
/// so a window sees the texture around a point without spanning the box.
const LK_WINDOW: i32 = 9;

/// Pyramid levels above the base. The windows are registered on the localised box, so what
/// is left to find is the scale's displacement at the rim plus the localisation's error:
/// a few pixels, which two levels (×4) cover with a 9 px window.
const LK_LEVELS: i32 = 2;

/// Lucas–Kanade's iterations per level and the step (working pixels) that ends them
/// (OpenCV's defaults).
const LK_ITERATIONS: i32 = 20;
const LK_EPSILON: f64 = 0.03;

/// Points at which the minimum eigenvalue of the window's gradient matrix (per pixel) is below
/// this are dropped by Lucas–Kanade (OpenCV's default): a window on flat colour has no flow.
const LK_MIN_EIGEN: f64 = 1e-4;

/// Fewest points that must survive the forward–backward check for a measurement: below
/// this, a median of the pairwise ratios is a few pairs' noise.
const MIN_POINTS: usize = 8;

/// Pairs of points closer than this (working pixels) before are left out of the ratios: a
/// sub-pixel error over a short distance is a large ratio.
const MIN_PAIR_DISTANCE: f64 = 1.0;

/// A grey working window's Lucas–Kanade pyramid.
#[derive(Default)]
struct Pyramid {
    grey: Mat,
    levels: Vector<Mat>,
}

impl Pyramid {
    /// Build the pyramid of the BGR window `bgr`.
    fn build(&mut self, bgr: &Mat) -> Result<(), TrackError> {
        imgproc::cvt_color_def(bgr, &mut self.grey, imgproc::COLOR_BGR2GRAY)?;
        video::build_optical_flow_pyramid(
            &self.grey,
            &mut self.levels,
            Size::new(LK_WINDOW, LK_WINDOW),
            LK_LEVELS,
            true,
            core::BORDER_REFLECT_101,
            core::BORDER_CONSTANT,
            true,
        )?;
        Ok(())
    }
}

/// Follow `from` from pyramid `a` to pyramid `b` into `to` (which starts at `guess`).
fn follow(
    a: &Pyramid,
    b: &Pyramid,
    from: &Vector<Point2f>,
    guess: &Vector<Point2f>,
    to: &mut Vector<Point2f>,
    status: &mut Vector<u8>,
    err: &mut Vector<f32>,
) -> Result<(), TrackError> {
    let criteria = TermCriteria::new(
        core::TermCriteria_COUNT + core::TermCriteria_EPS,
        LK_ITERATIONS,
        LK_EPSILON,
    )?;
    to.clone_from(guess);
    video::calc_optical_flow_pyr_lk(
        &a.levels,
        &b.levels,
        from,
        to,
        status,
        err,
        Size::new(LK_WINDOW, LK_WINDOW),
        LK_LEVELS,
        criteria,
        video::OPTFLOW_USE_INITIAL_FLOW,
        LK_MIN_EIGEN,
    )?;
    Ok(())
}

/// The median of `values` (reordered); `None` when empty.
fn median<T: Copy>(values: &mut [T], cmp: impl FnMut(&T, &T) -> std::cmp::Ordering) -> Option<T> {
    if values.is_empty() {
        return None;
    }
    let mid = values.len() / 2;
    Some(*values.select_nth_unstable_by(mid, cmp).1)
}

/// Scale measurement by median flow between consecutive working windows.
///
/// Invariant: `grid` holds points of `previous`'s window, and is empty when there is no
/// previous window to measure against.
#[derive(Default)]
pub struct ScaleFlow {
    previous: Pyramid,
    /// The box's geometric-mean side in the remembered window, working pixels.
    side: f64,
    current: Pyramid,
    grid: Vector<Point2f>,
    forward: Vector<Point2f>,
    backward: Vector<Point2f>,
    status_forward: Vector<u8>,
    status_backward: Vector<u8>,
    err: Vector<f32>,
    /// Per-frame working lists, kept so a frame allocates nothing once they are sized:
    /// the points that passed (before, after, forward–backward error), and the values a
    /// median is taken of.
    kept: Vec<(Point2f, Point2f, f64)>,
    values: Vec<f64>,
}

impl ScaleFlow {
    /// Forget the previous window (after a frame where the target was lost: its window
    /// may not hold the target).
    pub fn forget(&mut self) {
        self.grid.clear();
    }

    /// Keep the BGR working window `bgr`, whose middle `object` pixels are the box, as the
    /// window the next measurement starts from, with a point grid over the box.
    pub fn remember(&mut self, bgr: &Mat, object: Size) -> Result<(), TrackError> {
        self.previous.build(bgr)?;
        let (w, h) = (f64::from(bgr.cols()), f64::from(bgr.rows()));
        let (ow, oh) = (f64::from(object.width), f64::from(object.height));
        self.side = (ow * oh).sqrt();
        self.grid.clear();
        for j in 0..GRID {
            for i in 0..GRID {
                let x = (w - ow) / 2.0 + (i as f64 + 0.5) / GRID as f64 * ow - 0.5;
                let y = (h - oh) / 2.0 + (j as f64 + 0.5) / GRID as f64 * oh - 0.5;
                self.grid.push(Point2f::new(x as f32, y as f32));
            }
        }
        Ok(())
    }

    /// The scale of the content of `bgr` relative to the remembered window (sampled at the
    /// same working factor and size, centred on the target's new position), clipped to
    /// 1 ± `max_step`; `None` when nothing is remembered, too few points survive the
    /// forward–backward check, or their median error fails the check of the module doc.
    pub fn scale(&mut self, bgr: &Mat, max_step: f64) -> Result<Option<f64>, TrackError> {
        if self.grid.is_empty() {
            return Ok(None);
        }
        self.current.build(bgr)?;
        let (prev, cur) = (&self.previous, &self.current);
        follow(
            prev,
            cur,
            &self.grid,
            &self.grid,
            &mut self.forward,
            &mut self.status_forward,
            &mut self.err,
        )?;
        follow(
            cur,
            prev,
            &self.forward,
            &self.grid,
            &mut self.backward,
            &mut self.status_backward,
            &mut self.err,
        )?;
        let scale = self.median_scale(max_step * self.side);
        Ok(scale.map(|s| s.clamp(1.0 / (1.0 + max_step), 1.0 + max_step)))
    }

    /// The median pairwise distance ratio over the points followed both ways whose
    /// forward–backward error is at most the median, unless that median exceeds `max_error`.
    fn median_scale(&mut self, max_error: f64) -> Option<f64> {
        let (kept, values) = (&mut self.kept, &mut self.values);
        kept.clear();
        for k in 0..self.grid.len() {
            let ok =
                self.status_forward.get(k).ok()? == 1 && self.status_backward.get(k).ok()? == 1;
            if ok {
                let (p, q) = (self.grid.get(k).ok()?, self.forward.get(k).ok()?);
                kept.push((p, q, (p - self.backward.get(k).ok()?).norm()));
            }
        }
        if kept.len() < MIN_POINTS {
            return None;
        }
        values.clear();
        values.extend(kept.iter().map(|k| k.2));
        let median_error = median(values, f64::total_cmp)?;
        if median_error > max_error {
            return None;
        }
        kept.retain(|k| k.2 <= median_error);
        if kept.len() < MIN_POINTS {
            return None;
        }
        values.clear();
        for (a, first) in kept.iter().enumerate() {
            for second in &kept[a + 1..] {
                let before = (first.0 - second.0).norm();
                if before >= MIN_PAIR_DISTANCE {
                    values.push((first.1 - second.1).norm() / before);
                }
            }
        }
        median(values, f64::total_cmp)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use opencv::core::{Scalar, CV_8UC3};

    /// A 64 × 64 window of `texture` magnified by `scale` about its centre and shifted by
    /// `shift` working pixels.
    fn window(texture: &Mat, scale: f64, shift: (f64, f64)) -> Mat {
        let c = 31.5;
        let rows = [
            [scale, 0.0, c - scale * c + shift.0],
            [0.0, scale, c - scale * c + shift.1],
        ];
        let mut m = Mat::new_rows_cols_with_default(2, 3, core::CV_64F, Scalar::all(0.0)).unwrap();
        for (r, row) in rows.iter().enumerate() {
            m.at_row_mut::<f64>(r as i32).unwrap().copy_from_slice(row);
        }
        let mut out = Mat::default();
        imgproc::warp_affine(
            texture,
            &mut out,
            &m,
            Size::new(64, 64),
            imgproc::INTER_LINEAR,
            core::BORDER_REPLICATE,
            Scalar::all(0.0),
        )
        .unwrap();
        out
    }

    /// The tracker's default largest step.
    const STEP: f64 = 0.1;

    fn texture() -> Mat {
        crate::ttt::synthetic::texture(64, 64, 9, 5, 1.5).unwrap()
    }

    /// The flow's scale from the texture to its warp by `scale` and `shift`.
    fn measured(first: &Mat, scale: f64, shift: (f64, f64)) -> Option<f64> {
        let mut flow = ScaleFlow::default();
        flow.remember(&window(first, 1.0, (0.0, 0.0)), Size::new(32, 32))
            .unwrap();
        flow.scale(&window(first, scale, shift), STEP).unwrap()
    }

    #[test]
    fn a_magnified_window_measures_its_magnification_whatever_the_shift() {
        let t = texture();
        for (scale, shift) in [(1.0, (0.0, 0.0)), (1.06, (0.0, 0.0)), (0.94, (2.0, -1.5))] {
            let s = measured(&t, scale, shift).expect("a textured window has flow");
            assert!(
                (s - scale).abs() < 0.01,
                "magnified {scale} shifted {shift:?}: measured {s:.4}"
            );
        }
    }

    #[test]
    fn nothing_is_measured_on_flat_colour_or_before_a_window_is_remembered() {
        let flat = Mat::new_rows_cols_with_default(64, 64, CV_8UC3, Scalar::all(90.0)).unwrap();
        assert_eq!(measured(&flat, 1.05, (0.0, 0.0)), None);
        let mut flow = ScaleFlow::default();
        assert_eq!(flow.scale(&texture(), STEP).unwrap(), None);
        flow.remember(&texture(), Size::new(32, 32)).unwrap();
        flow.forget();
        assert_eq!(flow.scale(&texture(), STEP).unwrap(), None);
    }

    #[test]
    fn a_window_of_other_content_fails_the_forward_backward_check() {
        let other = crate::ttt::synthetic::texture(64, 64, 4, 11, 2.5).unwrap();
        let mut flow = ScaleFlow::default();
        flow.remember(&texture(), Size::new(32, 32)).unwrap();
        assert_eq!(flow.scale(&other, STEP).unwrap(), None);
        assert!(measured(&texture(), 1.0, (0.0, 0.0)).is_some());
    }
}
