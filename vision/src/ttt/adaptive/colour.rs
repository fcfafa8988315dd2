//! Foreground/background colour model (as in DAT and CSRT): the faithful
//! colour probability (vision.md §3.1) back-projects the object's own
//! histogram, so a background of the object's colours scores as high as the
//! object. Here each joint RGB cell gets the likelihood that a pixel of that
//! colour belongs to the object rather than to its surroundings,
//! L = p(c | object) / (p(c | object) + p(c | surround)), and a window's
//! colour probability C is the mean of L over it (one integral image gives C
//! for every window).

use opencv::core::{Mat, Rect, Vec3b};
use opencv::prelude::*;

use crate::tracker::TrackError;

/// The per-cell object likelihood and the two normalised histograms behind it.
pub struct ColourModel {
    bins: u32,
    object: Vec<f32>,
    surround: Vec<f32>,
    likelihood: Vec<f32>,
    scratch: [Vec<f32>; 2],
}

impl ColourModel {
    /// An empty model with `bins` bins per channel (likelihood ½ everywhere).
    pub fn new(bins: u32) -> Self {
        let cells = (bins * bins * bins) as usize;
        Self {
            bins,
            object: vec![0.0; cells],
            surround: vec![0.0; cells],
            likelihood: vec![0.5; cells],
            scratch: [vec![0.0; cells], vec![0.0; cells]],
        }
    }

    /// Learn from a BGR window where `object` is the target and the rest is
    /// surround: blend the new normalised histograms in with weight `rate`
    /// (1 = replace) and recompute the likelihoods.
    pub fn learn(&mut self, window: &Mat, object: Rect, rate: f64) -> Result<(), TrackError> {
        let [obj, sur] = &mut self.scratch;
        obj.iter_mut().for_each(|v| *v = 0.0);
        sur.iter_mut().for_each(|v| *v = 0.0);
        let (mut n_obj, mut n_sur) = (0f32, 0f32);
        for y in 0..window.rows() {
            let inside_y = y >= object.y && y < object.y + object.height;
            for (x, &px) in window.at_row::<Vec3b>(y)?.iter().enumerate() {
                let x = x as i32;
                let c = cell(self.bins, px);
                if inside_y && x >= object.x && x < object.x + object.width {
                    obj[c] += 1.0;
                    n_obj += 1.0;
                } else {
                    sur[c] += 1.0;
                    n_sur += 1.0;
                }
            }
        }
        let r = rate as f32;
        let blend = |model: &mut [f32], new: &[f32], n: f32| {
            if n > 0.0 {
                for (m, v) in model.iter_mut().zip(new) {
                    *m = (1.0 - r) * *m + r * v / n;
                }
            }
        };
        blend(&mut self.object, obj, n_obj);
        blend(&mut self.surround, sur, n_sur);
        for ((l, &o), &s) in self
            .likelihood
            .iter_mut()
            .zip(&self.object)
            .zip(&self.surround)
        {
            *l = if o + s > 0.0 { o / (o + s) } else { 0.5 };
        }
        Ok(())
    }

    /// The object likelihood of one pixel.
    pub fn likelihood(&self, px: Vec3b) -> f32 {
        self.likelihood[cell(self.bins, px)]
    }

    /// Fill `integral` ((w + 1)·(h + 1), row-major) with the integral image of
    /// the per-pixel likelihood of a BGR window.
    pub fn integral(&self, window: &Mat, integral: &mut Vec<f64>) -> Result<(), TrackError> {
        let (w, h) = (window.cols() as usize, window.rows() as usize);
        integral.clear();
        integral.resize((w + 1) * (h + 1), 0.0);
        for y in 0..h {
            let mut row = 0f64;
            for (x, &px) in window.at_row::<Vec3b>(y as i32)?.iter().enumerate() {
                row += f64::from(self.likelihood(px));
                integral[(y + 1) * (w + 1) + x + 1] = integral[y * (w + 1) + x + 1] + row;
            }
        }
        Ok(())
    }
}

/// The joint RGB cell of a BGR pixel with `bins` bins per channel.
fn cell(bins: u32, px: Vec3b) -> usize {
    let q = |v: u8| (u32::from(v) * bins) >> 8;
    ((q(px[2]) * bins + q(px[1])) * bins + q(px[0])) as usize
}

/// Mean of an integral image over the `w`×`h` box at (x, y); `stride` = image width + 1.
pub fn box_mean(integral: &[f64], stride: usize, x: usize, y: usize, w: usize, h: usize) -> f64 {
    let at = |xx: usize, yy: usize| integral[yy * stride + xx];
    let sum = at(x + w, y + h) - at(x + w, y) - at(x, y + h) + at(x, y);
    sum / (w * h).max(1) as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use opencv::core::{Scalar, CV_8UC3};

    /// A 20×20 window: grey surround, a red 8×8 object at (6, 6).
    fn scene() -> Mat {
        let mut m = Mat::new_rows_cols_with_default(20, 20, CV_8UC3, Scalar::all(128.0)).unwrap();
        let mut roi = Mat::roi_mut(&mut m, Rect::new(6, 6, 8, 8)).unwrap();
        roi.set_to_def(&Scalar::new(0.0, 0.0, 230.0, 0.0)).unwrap();
        m
    }

    #[test]
    fn object_colours_score_one_and_surround_colours_zero() {
        let mut model = ColourModel::new(8);
        model.learn(&scene(), Rect::new(6, 6, 8, 8), 1.0).unwrap();
        assert_eq!(model.likelihood(Vec3b::from([0, 0, 230])), 1.0);
        assert_eq!(model.likelihood(Vec3b::from([128, 128, 128])), 0.0);
        assert_eq!(model.likelihood(Vec3b::from([250, 10, 10])), 0.5, "unseen");
    }

    #[test]
    fn the_integral_gives_the_window_mean() {
        let mut model = ColourModel::new(8);
        let s = scene();
        model.learn(&s, Rect::new(6, 6, 8, 8), 1.0).unwrap();
        let mut integral = Vec::new();
        model.integral(&s, &mut integral).unwrap();
        assert_eq!(box_mean(&integral, 21, 6, 6, 8, 8), 1.0);
        assert_eq!(
            box_mean(&integral, 21, 10, 6, 8, 8),
            0.5,
            "half on the object"
        );
        assert_eq!(box_mean(&integral, 21, 0, 0, 4, 4), 0.0);
    }

    #[test]
    fn learning_rate_blends_the_histograms() {
        let mut model = ColourModel::new(8);
        let s = scene();
        model.learn(&s, Rect::new(6, 6, 8, 8), 1.0).unwrap();
        // Now call the grey surround "object": grey gets likelihood from a 10 % blend.
        model.learn(&s, Rect::new(0, 0, 20, 20), 0.1).unwrap();
        let grey = model.likelihood(Vec3b::from([128, 128, 128]));
        assert!(grey > 0.0 && grey < 0.5, "{grey}");
    }
}
