//! The 8-corner nearest-colour segmentation of vision.md §1.1 step 3.
//!
//! Squared Euclidean distance to a corner is a sum of per-channel terms, each minimised by
//! rounding that channel to 0 or 1, so the nearest corner is the per-channel rounding
//! (the unit test checks this against the brute-force arg-min).

use opencv::core::{Mat, Vec3b, CV_8UC1, CV_8UC3};
use serde::{Deserialize, Serialize};

use super::image::map_pixels;
use super::maths::{hue_distance, Rgb};
use super::ColourError;

/// One of the 8 corners of the RGB cube; the discriminant is r·4 + g·2 + b.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Corner {
    /// (0, 0, 0)
    Black = 0,
    /// (0, 0, 1)
    Blue = 1,
    /// (0, 1, 0)
    Green = 2,
    /// (0, 1, 1)
    Cyan = 3,
    /// (1, 0, 0)
    Red = 4,
    /// (1, 0, 1)
    Magenta = 5,
    /// (1, 1, 0)
    Yellow = 6,
    /// (1, 1, 1)
    White = 7,
}

impl Corner {
    /// All corners by discriminant.
    pub const ALL: [Corner; 8] = [
        Self::Black,
        Self::Blue,
        Self::Green,
        Self::Cyan,
        Self::Red,
        Self::Magenta,
        Self::Yellow,
        Self::White,
    ];

    /// The corner's RGB colour.
    pub fn rgb(self) -> Rgb {
        let k = self as u8;
        [
            f64::from(k >> 2 & 1),
            f64::from(k >> 1 & 1),
            f64::from(k & 1),
        ]
    }

    /// The chromatic corner whose hue is nearest to `hue` (red 0°, yellow 60°, … magenta 300°):
    /// the label CCE reports for a desired hue.
    pub fn for_hue(hue: f64) -> Corner {
        const WHEEL: [(f64, Corner); 6] = [
            (0.0, Corner::Red),
            (60.0, Corner::Yellow),
            (120.0, Corner::Green),
            (180.0, Corner::Cyan),
            (240.0, Corner::Blue),
            (300.0, Corner::Magenta),
        ];
        WHEEL
            .iter()
            .min_by(|a, b| hue_distance(a.0, hue).total_cmp(&hue_distance(b.0, hue)))
            .map_or(Corner::Red, |w| w.1)
    }
}

/// Nearest corner of one 8-bit BGR pixel (channel ≥ 128 ⇔ nearer to 1).
#[inline]
pub fn nearest_corner(px: &Vec3b) -> Corner {
    let k = (usize::from(px[2] >= 128) << 2)
        | (usize::from(px[1] >= 128) << 1)
        | usize::from(px[0] >= 128);
    Corner::ALL[k]
}

/// Label image (`CV_8UC1`, value = corner discriminant) of a BGR 8-bit image.
pub fn segment(img: &Mat) -> Result<Mat, ColourError> {
    map_pixels(img, CV_8UC3, CV_8UC1, |px: &Vec3b| nearest_corner(px) as u8)
}

/// Binary mask (255) of the pixels of a label image equal to `corner`.
pub fn corner_mask(labels: &Mat, corner: Corner) -> Result<Mat, ColourError> {
    let c = corner as u8;
    map_pixels(
        labels,
        CV_8UC1,
        CV_8UC1,
        |v: &u8| if *v == c { 255u8 } else { 0 },
    )
}

/// Paint a label image with the corner colours (BGR 8-bit), for people to look at.
pub fn paint(labels: &Mat) -> Result<Mat, ColourError> {
    map_pixels(labels, CV_8UC1, CV_8UC3, |v: &u8| {
        let rgb = Corner::ALL[usize::from(*v & 7)].rgb();
        Vec3b::from([rgb[2], rgb[1], rgb[0]].map(|x| (x * 255.0) as u8))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounding_equals_the_brute_force_nearest_corner() {
        for i in 0..(1u32 << 15) {
            let px = Vec3b::from([
                (i & 31) as u8 * 8 + 3,
                (i >> 5 & 31) as u8 * 8 + 3,
                (i >> 10) as u8 * 8 + 3,
            ]);
            let rgb = [px[2], px[1], px[0]].map(|v| f64::from(v) / 255.0);
            let d2 = |c: Corner| (0..3).map(|k| (rgb[k] - c.rgb()[k]).powi(2)).sum::<f64>();
            let best = Corner::ALL
                .into_iter()
                .min_by(|a, b| d2(*a).total_cmp(&d2(*b)));
            assert_eq!(Some(nearest_corner(&px)), best, "{px:?}");
        }
    }

    #[test]
    fn hues_map_to_their_corner() {
        assert_eq!(Corner::for_hue(350.0), Corner::Red);
        assert_eq!(Corner::for_hue(100.0), Corner::Green);
        assert_eq!(Corner::for_hue(250.0), Corner::Blue);
        assert_eq!(Corner::Yellow.rgb(), [1.0, 1.0, 0.0]);
    }
}
