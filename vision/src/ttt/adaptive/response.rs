//! The response map of the adaptive variant: P = I(1 − w) + wC per window
//! (I = (NCC + 1)/2 as in vision.md §3.1, C the fg/bg colour likelihood mean)
//! minus a motion-prior penalty, its peak and a sub-pixel refinement of it.

use opencv::core::Mat;
use opencv::prelude::*;

use super::colour::box_mean;
use crate::tracker::TrackError;

/// Where the motion model expects the target's window (map coordinates) and
/// how strongly distance from there is penalised.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prior {
    /// Expected window position, x.
    pub x: f64,
    /// Expected window position, y.
    pub y: f64,
    /// Distance unit: a window this far away pays `penalty`.
    pub radius: f64,
    /// Penalty on P at one `radius`, growing with the squared distance.
    pub penalty: f64,
}

impl Prior {
    /// The penalty of the window at (x, y).
    pub fn cost(&self, x: f64, y: f64) -> f64 {
        let r2 = self.radius.max(1e-9).powi(2);
        self.penalty * ((x - self.x).powi(2) + (y - self.y).powi(2)) / r2
    }
}

/// The best window of a response map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peak {
    /// Sub-pixel position of the best window's top-left, map coordinates.
    pub x: f64,
    /// Sub-pixel position of the best window's top-left, y, map coordinates.
    pub y: f64,
    /// Its integer position.
    pub at: (usize, usize),
    /// P of that window without the motion penalty.
    pub p: f64,
    /// Its intensity part I.
    pub i: f64,
    /// Its colour part C.
    pub c: f64,
}

/// I = (NCC + 1)/2 (vision.md §3.1); flat windows (NaN) count as no correlation.
pub fn intensity(ncc: f32) -> f64 {
    if ncc.is_finite() {
        (f64::from(ncc).clamp(-1.0, 1.0) + 1.0) / 2.0
    } else {
        0.5
    }
}

/// Reused buffer of penalised scores.
#[derive(Default)]
pub struct Response {
    score: Vec<f64>,
}

impl Response {
    /// The peak of P − prior over every window: `ncc` is the
    /// `TM_CCOEFF_NORMED` map, `integral` the colour-likelihood integral image
    /// of the searched window (row stride `stride`), `tsize` the template's
    /// (width, height), `weight` the colour weight. `None` for an empty map.
    pub fn peak(
        &mut self,
        ncc: &Mat,
        integral: &[f64],
        stride: usize,
        tsize: (usize, usize),
        weight: f64,
        prior: &Prior,
    ) -> Result<Option<Peak>, TrackError> {
        let (cols, rows) = (ncc.cols() as usize, ncc.rows() as usize);
        if cols == 0 || rows == 0 {
            return Ok(None);
        }
        self.score.clear();
        let mut best = (0usize, f64::NEG_INFINITY);
        for y in 0..rows {
            for (x, &v) in ncc.at_row::<f32>(y as i32)?.iter().enumerate() {
                let c = box_mean(integral, stride, x, y, tsize.0, tsize.1);
                let s = intensity(v) * (1.0 - weight) + weight * c - prior.cost(x as f64, y as f64);
                if s > best.1 {
                    best = (self.score.len(), s);
                }
                self.score.push(s);
            }
        }
        let (x, y) = (best.0 % cols, best.0 / cols);
        let i = intensity(*ncc.at_2d::<f32>(y as i32, x as i32)?);
        let c = box_mean(integral, stride, x, y, tsize.0, tsize.1);
        let at = |xx: usize, yy: usize| self.score[yy * cols + xx];
        let dx = (x > 0 && x + 1 < cols).then(|| vertex(at(x - 1, y), best.1, at(x + 1, y)));
        let dy = (y > 0 && y + 1 < rows).then(|| vertex(at(x, y - 1), best.1, at(x, y + 1)));
        Ok(Some(Peak {
            x: x as f64 + dx.unwrap_or(0.0),
            y: y as f64 + dy.unwrap_or(0.0),
            at: (x, y),
            p: i * (1.0 - weight) + weight * c,
            i,
            c,
        }))
    }
}

/// Offset in (−½, ½) of the vertex of the parabola through three samples
/// around a maximum (0 when they are collinear).
pub fn vertex(left: f64, mid: f64, right: f64) -> f64 {
    let den = left - 2.0 * mid + right;
    if den < -1e-12 {
        ((left - right) / (2.0 * den)).clamp(-0.5, 0.5)
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use opencv::core::{Scalar, CV_32F};

    fn flat_integral(w: usize, h: usize, v: f64) -> Vec<f64> {
        let mut out = vec![0.0; (w + 1) * (h + 1)];
        for y in 0..=h {
            for x in 0..=w {
                out[y * (w + 1) + x] = v * (x * y) as f64;
            }
        }
        out
    }

    #[test]
    fn the_prior_prefers_the_nearer_of_two_equal_peaks() {
        let mut ncc = Mat::new_rows_cols_with_default(21, 21, CV_32F, Scalar::all(0.0)).unwrap();
        *ncc.at_2d_mut::<f32>(10, 4).unwrap() = 0.9;
        *ncc.at_2d_mut::<f32>(10, 17).unwrap() = 0.9;
        let integral = flat_integral(25, 25, 0.5);
        let mut r = Response::default();
        for (px, want) in [(6.0, 4), (15.0, 17)] {
            let prior = Prior {
                x: px,
                y: 10.0,
                radius: 10.0,
                penalty: 0.1,
            };
            let peak = r
                .peak(&ncc, &integral, 26, (5, 5), 0.3, &prior)
                .unwrap()
                .unwrap();
            assert_eq!(peak.at, (want, 10), "prior at {px}");
            assert!((peak.i - 0.95).abs() < 1e-6 && (peak.c - 0.5).abs() < 1e-12);
        }
    }

    #[test]
    fn sub_pixel_vertex_of_a_symmetric_and_a_skewed_peak() {
        assert_eq!(vertex(0.5, 1.0, 0.5), 0.0);
        // Samples of −(x − 0.25)² at −1, 0, 1.
        let f = |x: f64| -(x - 0.25f64).powi(2);
        assert!((vertex(f(-1.0), f(0.0), f(1.0)) - 0.25).abs() < 1e-12);
        assert_eq!(vertex(1.0, 1.0, 1.0), 0.0, "flat: no shift");
    }
}
