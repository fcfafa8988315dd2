//! The depth-calibration template of drone.md §4.2: red, green and blue squares of 55 mm
//! in a row (red in the middle, 55 mm gaps) on a white A4 sheet in landscape.

use super::{bgr_from_fn, Rgb};
use opencv::core::Mat;

/// Square side H (m), drone.md §4.2.
pub const SQUARE_M: f64 = 0.055;
/// A4 landscape width (m).
pub const SHEET_W_M: f64 = 0.297;
/// A4 landscape height (m).
pub const SHEET_H_M: f64 = 0.210;
/// Texels per metre (0.5 mm: the square's edges stay sharp down to 0.5 m range).
const PX_PER_M: f64 = 2000.0;

/// Printed colours, left to right: green, red, blue (RGB).
const COLOURS: [Rgb; 3] = [
    [40.0, 160.0, 60.0],
    [220.0, 30.0, 30.0],
    [30.0, 60.0, 200.0],
];
const PAPER: Rgb = [236.0, 236.0, 232.0];

/// The template texture (594 x 420 px).
pub fn template() -> opencv::Result<Mat> {
    let w = (SHEET_W_M * PX_PER_M).round() as i32;
    let h = (SHEET_H_M * PX_PER_M).round() as i32;
    let sq = SQUARE_M * PX_PER_M;
    // Five squares' worth (3 squares + 2 gaps) centred on the sheet.
    let x0 = (f64::from(w) - 5.0 * sq) / 2.0;
    let y0 = (f64::from(h) - sq) / 2.0;
    bgr_from_fn(w, h, |c, r| {
        let (x, y) = (f64::from(c) + 0.5, f64::from(r) + 0.5);
        if y < y0 || y >= y0 + sq {
            return PAPER;
        }
        for (i, colour) in COLOURS.iter().enumerate() {
            let left = x0 + 2.0 * sq * i as f64;
            if x >= left && x < left + sq {
                return *colour;
            }
        }
        PAPER
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use opencv::prelude::*;

    #[test]
    fn red_square_is_55_mm_in_the_middle() {
        let t = template().unwrap();
        let row = t.rows() / 2;
        let red: i32 = (0..t.cols())
            .filter(|&c| {
                let p = t.at_2d::<opencv::core::Vec3b>(row, c).unwrap();
                p[2] > 200 && p[1] < 50
            })
            .count() as i32;
        assert_eq!(red, (SQUARE_M * PX_PER_M).round() as i32);
        let mid = t.at_2d::<opencv::core::Vec3b>(row, t.cols() / 2).unwrap();
        assert!(mid[2] > 200 && mid[1] < 50);
    }
}
