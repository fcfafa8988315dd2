//! Test frames: the calibration template drawn through a pinhole camera (f = 560 px, 640×360,
//! principal point at the centre) with exact box-filtered pixel coverage, so edges fall at
//! fractional pixel positions as they do in a real camera.

use opencv::core::{Mat, Scalar, Vec3b, CV_8UC3};
use opencv::prelude::*;

/// Focal length of the drawn camera, px.
pub(crate) const FOCAL_PX: f64 = 560.0;

const WALL: [f64; 3] = [110.0, 115.0, 100.0];
const PAPER: [f64; 3] = [235.0, 235.0, 232.0];
const RED: [f64; 3] = [190.0, 35.0, 40.0];
const GREEN: [f64; 3] = [40.0, 150.0, 70.0];
const BLUE: [f64; 3] = [35.0, 60.0, 170.0];

/// An axis-aligned rectangle [x0, x1) × [y0, y1) in pixels, with its RGB colour.
struct Patch {
    x: [f64; 2],
    y: [f64; 2],
    rgb: [f64; 3],
}

impl Patch {
    /// A rectangle of `size_mm` (width, height) centred `c_mm` from the optical axis, on a
    /// plane `d_mm` from the camera, moved by `offset` px in the image.
    fn at(
        d_mm: f64,
        offset: (f64, f64),
        c_mm: (f64, f64),
        size_mm: (f64, f64),
        rgb: [f64; 3],
    ) -> Self {
        let k = FOCAL_PX / d_mm;
        let (cx, cy) = (320.0 + offset.0 + c_mm.0 * k, 180.0 + offset.1 + c_mm.1 * k);
        let (hw, hh) = (size_mm.0 * k / 2.0, size_mm.1 * k / 2.0);
        Patch {
            x: [cx - hw, cx + hw],
            y: [cy - hh, cy + hh],
            rgb,
        }
    }

    /// Share of pixel (px, py) covered by the rectangle.
    fn coverage(&self, px: f64, py: f64) -> f64 {
        let overlap = |a: [f64; 2], p: f64| (a[1].min(p + 1.0) - a[0].max(p)).max(0.0);
        overlap(self.x, px) * overlap(self.y, py)
    }
}

/// The template (A4 paper, squares of 55 mm with 55 mm gaps: green left, red, blue right) at
/// `d_mm` from the camera, shifted by `offset` px; the green square is scaled by `green_scale`
/// (1 = parallel planes).
pub(crate) fn draw_template(d_mm: f64, offset: (f64, f64), green_scale: f64) -> Mat {
    let s = 55.0;
    let patches = [
        Patch::at(d_mm, offset, (0.0, 0.0), (297.0, 210.0), PAPER),
        Patch::at(
            d_mm,
            offset,
            (-2.0 * s, 0.0),
            (s * green_scale, s * green_scale),
            GREEN,
        ),
        Patch::at(d_mm, offset, (0.0, 0.0), (s, s), RED),
        Patch::at(d_mm, offset, (2.0 * s, 0.0), (s, s), BLUE),
    ];
    let mut img =
        Mat::new_rows_cols_with_default(360, 640, CV_8UC3, Scalar::all(0.0)).expect("mat");
    for y in 0..360 {
        let row = img.at_row_mut::<Vec3b>(y).expect("row");
        for (x, px) in row.iter_mut().enumerate() {
            let mut c = WALL;
            for p in &patches {
                let a = p.coverage(x as f64, f64::from(y));
                c = [0, 1, 2].map(|k| (1.0 - a) * c[k] + a * p.rgb[k]);
            }
            *px = Vec3b::from([c[2], c[1], c[0]].map(|v| v.round() as u8));
        }
    }
    img
}
