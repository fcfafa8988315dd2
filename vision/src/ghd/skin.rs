//! Skin-colour plausibility of a face box (the `ghd-cut-skin` variant).
//!
//! Why: the Haar cascade is tuned for precision, yet on street photos it
//! still fires on textures — prints, bags, knees, window grids — and
//! [`super::GhdConfig::prefer_faces`] then puts the person there. A real
//! face, even turned, tanned or behind sunglasses, shows skin on its cheeks
//! and chin. The test is the classic fixed YCrCb skin box (Chai & Ngan 1999:
//! 133 ≤ Cr ≤ 173, 77 ≤ Cb ≤ 127), training free like the rest of GHD.

use opencv::core::{self, Mat, Rect, Scalar};
use opencv::imgproc;
use opencv::prelude::*;

use super::geom::Region;
use super::GhdError;

/// Lower corner of the skin box in YCrCb (Y free).
const SKIN_LOW: [f64; 3] = [0.0, 133.0, 77.0];
/// Upper corner of the skin box in YCrCb.
const SKIN_HIGH: [f64; 3] = [255.0, 173.0, 127.0];

/// The inner part of a face box that holds cheeks, nose and mouth: the
/// middle 60 % of its width, from 30 % to 90 % of its height (the cascade's
/// box spans brow to chin; hair and background sit at its sides and top).
pub fn inner_face(face: &Region) -> Region {
    Region::new(
        face.x + 0.2 * face.w,
        face.y + 0.3 * face.h,
        0.6 * face.w,
        0.6 * face.h,
    )
}

/// Share of the pixels of `face`'s inner part ([`inner_face`]) in `bgr`
/// (8-bit BGR) that are skin-coloured; 0 when the box is off the image.
pub fn skin_share(bgr: &Mat, face: &Region) -> Result<f64, GhdError> {
    let (w, h) = (bgr.cols().max(0) as usize, bgr.rows().max(0) as usize);
    let (x0, y0, x1, y1) = inner_face(face).pixel_bounds(w, h);
    if x1 <= x0 || y1 <= y0 {
        return Ok(0.0);
    }
    let rect = Rect::new(x0 as i32, y0 as i32, (x1 - x0) as i32, (y1 - y0) as i32);
    let roi = Mat::roi(bgr, rect)?;
    let skin = skin_mask(&roi)?;
    let on = core::count_non_zero(&skin)?;
    Ok(f64::from(on) / (rect.width * rect.height) as f64)
}

/// The skin-coloured pixels of `bgr` inside `rect` as a continuous 0/255 mask
/// of `rect`'s size (`rect.width` bytes per row).
pub fn skin_in(bgr: &Mat, rect: Rect) -> Result<Mat, GhdError> {
    skin_mask(&Mat::roi(bgr, rect)?)
}

/// The skin mask of `bgr` (8-bit BGR): 255 where the colour is in the skin box.
fn skin_mask(bgr: &impl core::ToInputArray) -> Result<Mat, GhdError> {
    let mut ycc = Mat::default();
    imgproc::cvt_color_def(bgr, &mut ycc, imgproc::COLOR_BGR2YCrCb)?;
    let mut skin = Mat::default();
    let low = Scalar::new(SKIN_LOW[0], SKIN_LOW[1], SKIN_LOW[2], 0.0);
    let high = Scalar::new(SKIN_HIGH[0], SKIN_HIGH[1], SKIN_HIGH[2], 0.0);
    core::in_range(&ycc, &low, &high, &mut skin)?;
    Ok(skin)
}

#[cfg(test)]
mod tests {
    use super::*;
    use opencv::core::CV_8UC3;

    fn filled(bgr: [f64; 3]) -> Mat {
        Mat::new_rows_cols_with_default(40, 40, CV_8UC3, Scalar::new(bgr[0], bgr[1], bgr[2], 0.0))
            .unwrap_or_default()
    }

    #[test]
    fn a_skin_tone_is_skin_and_a_blue_shirt_is_not() {
        let face = Region::new(5.0, 5.0, 30.0, 30.0);
        // BGR of a light and of a dark skin tone, then a blue and a grey cloth.
        for tone in [[150.0, 180.0, 230.0], [60.0, 90.0, 140.0]] {
            let s = skin_share(&filled(tone), &face).unwrap_or(-1.0);
            assert!(s > 0.99, "{tone:?}: {s}");
        }
        for cloth in [[200.0, 80.0, 30.0], [128.0, 128.0, 128.0]] {
            let s = skin_share(&filled(cloth), &face).unwrap_or(-1.0);
            assert!(s < 0.01, "{cloth:?}: {s}");
        }
    }

    #[test]
    fn a_box_off_the_image_has_no_skin() {
        let off = Region::new(100.0, 100.0, 20.0, 20.0);
        assert_eq!(
            skin_share(&filled([150.0, 180.0, 230.0]), &off).unwrap_or(-1.0),
            0.0
        );
    }
}
