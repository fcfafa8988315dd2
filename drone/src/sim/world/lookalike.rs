//! Look-alikes of a placed person: the same photo with the upper garment's hue
//! rotated, so the human detector proposes them like the target but the template test of
//! vision.md §4 (intensity NCC plus the colour back projection) must reject them.
//!
//! Why a rotation and not a new colour: everything else of the person (face, trousers,
//! silhouette, height class) stays, so only the upper-body template tells them apart, which
//! is exactly what acquisition is meant to test. An achromatic garment (grey, black, white)
//! has no hue to rotate: it is given the rotated hue at a moderate chroma instead, and its
//! brightness is shifted too, because the template test weighs intensity (NCC on grey) far
//! more than colour (T₁ = 0.25, vision.md §3.1), so a pure colour change of a grey garment
//! would leave its grey image, and so the test, nearly unchanged.
//!
//! A pixel counts as achromatic when its saturation is low *or* its chroma (max − min of
//! its channels) is: a hue rotation moves no channel by more than the chroma, so a dark
//! garment of a faint hue, a navy or a charcoal coat, would come out of it within a few
//! levels of itself. HSV's saturation alone misses those, since it is the chroma relative
//! to the brightness: a navy of RGB (35, 38, 48) has saturation 70 but chroma 13.

use super::body;
use super::error::WorldError;
use opencv::core::{self, Mat, Rect, Scalar, Vec3b, CV_8UC1};
use opencv::imgproc;
use opencv::prelude::*;

/// Saturation (0–255) below which a garment pixel counts as achromatic.
const GREY_SATURATION: u8 = 60;
/// Chroma (max − min of the channels, 0–255) below which a garment pixel counts as
/// achromatic whatever its saturation (module doc): 32, an eighth of the range, is the
/// width of one bin of the station's colour test (8 a channel, vision.md §4.1), so a
/// rotation of a pixel below it would move no channel by a bin's width.
const GREY_CHROMA: u16 = 32;
/// Saturation given to achromatic garment pixels.
const TINT_SATURATION: u8 = 150;

/// The hue rotations of the look-alikes, degrees: far apart from the original (≥ 90°) and
/// from each other, so no two people share a garment colour.
pub const ROTATIONS_DEG: [f64; 3] = [180.0, 100.0, 260.0];

/// The upper garment's pixels: the person mask inside the upper-body box (GHD's, in photo
/// pixels) or, without one, inside the body model's upper-body band of the mask's bounding
/// box (drone.md §4.0). `garment`, when given (the graph-cut garment of GHD), is used as is.
pub fn garment_mask(
    person: &Mat,
    upper: Option<Rect>,
    garment: Option<&Mat>,
) -> Result<Mat, WorldError> {
    if let Some(g) = garment {
        if core::count_non_zero(g)? > 0 && g.size()? == person.size()? {
            let mut out = Mat::default();
            core::bitwise_and(g, person, &mut out, &core::no_array())?;
            if core::count_non_zero(&out)? > 0 {
                return Ok(out);
            }
        }
    }
    let bounds = Rect::new(0, 0, person.cols(), person.rows());
    let band = match upper {
        Some(r) if (r & bounds).area() > 0 => r & bounds,
        _ => {
            let b = imgproc::bounding_rect(person)?;
            let (top, bottom) = body::upper_band_from_top();
            let h = f64::from(b.height);
            let y0 = b.y + (top * h).round() as i32;
            let y1 = b.y + (bottom * h).round() as i32;
            Rect::new(b.x, y0, b.width, (y1 - y0).max(1)) & bounds
        }
    };
    let mut out = Mat::new_size_with_default(person.size()?, CV_8UC1, Scalar::all(0.0))?;
    let src = person.roi(band)?;
    let mut dst = out.roi_mut(band)?;
    src.copy_to(&mut dst)?;
    Ok(out)
}

/// `photo` with the hue of the pixels under `garment` rotated by `degrees` (achromatic ones
/// tinted with the rotated hue and brightened or darkened, see the module doc).
pub fn rotate_hue(photo: &Mat, garment: &Mat, degrees: f64) -> Result<Mat, WorldError> {
    let mut hsv = Mat::default();
    imgproc::cvt_color_def(photo, &mut hsv, imgproc::COLOR_BGR2HSV_FULL)?;
    let shift = ((degrees.rem_euclid(360.0) / 360.0) * 256.0).round() as i32;
    // The hue a grey garment gets: the rotation read as an absolute hue.
    let tint = shift.rem_euclid(256) as u8;
    for y in 0..hsv.rows() {
        for x in 0..hsv.cols() {
            if *garment.at_2d::<u8>(y, x)? == 0 {
                continue;
            }
            let px = hsv.at_2d_mut::<Vec3b>(y, x)?;
            let [h, s, v] = px.0;
            let chroma = u16::from(s) * u16::from(v) / 255;
            *px = if s < GREY_SATURATION || chroma < GREY_CHROMA {
                let v2 = if v > 128 { v / 2 + 10 } else { v / 2 + 120 };
                Vec3b::from([tint, TINT_SATURATION, v2])
            } else {
                Vec3b::from([((i32::from(h) + shift).rem_euclid(256)) as u8, s, v])
            };
        }
    }
    let mut rotated = Mat::default();
    imgproc::cvt_color_def(&hsv, &mut rotated, imgproc::COLOR_HSV2BGR_FULL)?;
    // Only the garment changes: the HSV round trip would move other pixels by rounding.
    let mut out = photo.try_clone()?;
    rotated.copy_to_masked(&mut out, garment)?;
    Ok(out)
}

/// The mirror image (left–right) of an image or mask.
pub fn mirrored(m: &Mat) -> Result<Mat, WorldError> {
    let mut out = Mat::default();
    core::flip(m, &mut out, 1)?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use opencv::core::CV_8UC3;

    fn figure() -> (Mat, Mat) {
        let mut img = Mat::new_rows_cols_with_default(
            200,
            100,
            CV_8UC3,
            Scalar::new(200.0, 200.0, 200.0, 0.0),
        )
        .unwrap();
        let mut mask =
            Mat::new_rows_cols_with_default(200, 100, CV_8UC1, Scalar::all(0.0)).unwrap();
        let body = Rect::new(30, 10, 40, 180);
        imgproc::rectangle(
            &mut img,
            body,
            Scalar::new(30.0, 30.0, 200.0, 0.0),
            -1,
            imgproc::LINE_8,
            0,
        )
        .unwrap();
        imgproc::rectangle(&mut mask, body, Scalar::all(255.0), -1, imgproc::LINE_8, 0).unwrap();
        (img, mask)
    }

    fn hue_at(m: &Mat, y: i32, x: i32) -> i32 {
        let mut hsv = Mat::default();
        imgproc::cvt_color_def(m, &mut hsv, imgproc::COLOR_BGR2HSV_FULL).unwrap();
        i32::from(hsv.at_2d::<Vec3b>(y, x).unwrap().0[0])
    }

    #[test]
    fn the_body_model_band_is_the_garment_without_ghd() {
        let (_, mask) = figure();
        let g = garment_mask(&mask, None, None).unwrap();
        let r = imgproc::bounding_rect(&g).unwrap();
        // Band 0.171–0.447 of the 180-px person from its top at row 10.
        assert_eq!((r.x, r.width), (30, 40));
        assert!(
            (r.y - 41).abs() <= 1 && (r.y + r.height - 90).abs() <= 1,
            "{r:?}"
        );
    }

    #[test]
    fn rotation_moves_the_garment_hue_and_nothing_else() {
        let (img, mask) = figure();
        let g = garment_mask(&mask, Some(Rect::new(0, 50, 100, 40)), None).unwrap();
        let out = rotate_hue(&img, &g, 180.0).unwrap();
        let (before, after) = (hue_at(&img, 60, 50), hue_at(&out, 60, 50));
        let d = (after - before).rem_euclid(256);
        assert!((d - 128).abs() <= 2, "hue {before} → {after}");
        // Outside the garment: unchanged (head row 20, legs row 150, background).
        for (y, x) in [(20, 50), (150, 50), (60, 5)] {
            assert_eq!(
                img.at_2d::<Vec3b>(y, x).unwrap(),
                out.at_2d::<Vec3b>(y, x).unwrap()
            );
        }
    }

    /// [`figure`] with its garment rows (50–90) painted `colour`, and the garment's mask.
    fn painted(colour: Scalar) -> (Mat, Mat) {
        let (mut img, mask) = figure();
        let rows = Rect::new(30, 50, 40, 40);
        imgproc::rectangle(&mut img, rows, colour, -1, imgproc::LINE_8, 0).unwrap();
        let g = garment_mask(&mask, Some(Rect::new(0, 50, 100, 40)), None).unwrap();
        (img, g)
    }

    /// A garment pixel of `img` after rotating the garment `g` by `deg`.
    fn rotated_pixel(img: &Mat, g: &Mat, deg: f64) -> [u8; 3] {
        let out = rotate_hue(img, g, deg).unwrap();
        out.at_2d::<Vec3b>(60, 50).unwrap().0
    }

    /// Its brightest channel and its chroma (brightest − dimmest).
    fn max_and_chroma(p: [u8; 3]) -> (u8, u8) {
        let (mx, mn) = (*p.iter().max().unwrap(), *p.iter().min().unwrap());
        (mx, mx - mn)
    }

    #[test]
    fn a_grey_garment_is_tinted_and_its_brightness_moves() {
        let (img, g) = painted(Scalar::all(60.0));
        let p = rotated_pixel(&img, &g, 100.0);
        let (mx, chroma) = max_and_chroma(p);
        assert!(chroma > 60, "not tinted: {p:?}");
        assert!(mx > 120, "dark grey not brightened: {p:?}");
    }

    #[test]
    fn a_dark_garment_of_faint_hue_is_tinted_and_brightened_like_a_grey_one() {
        // A navy coat (BGR; val photo 0090's): saturation 70, so chromatic by saturation
        // alone, but chroma 13: a plain rotation would move no channel by more than 13.
        let (img, g) = painted(Scalar::new(48.0, 38.0, 35.0, 0.0));
        for deg in ROTATIONS_DEG {
            let p = rotated_pixel(&img, &g, deg);
            let (mx, chroma) = max_and_chroma(p);
            assert!(mx > 120 && chroma > 60, "{deg}°: {p:?} stays a dark navy");
        }
        // A dark garment of a strong hue keeps its brightness: only its hue turns.
        let (img, g) = painted(Scalar::new(20.0, 20.0, 90.0, 0.0));
        let p = rotated_pixel(&img, &g, 180.0);
        assert!(
            p.iter().all(|&c| c <= 92),
            "a dark red was brightened: {p:?}"
        );
        assert!(p[0] > 80 && p[2] < 30, "not turned to cyan-blue: {p:?}");
    }

    /// A textured garment patch: stripes of two shades of `base` (BGR) with pixel noise.
    fn garment(base: [f64; 3], side: i32) -> Mat {
        let mut m = Mat::new_rows_cols_with_default(side, side, CV_8UC3, Scalar::all(0.0)).unwrap();
        let mut n: u32 = 12345;
        for y in 0..side {
            for x in 0..side {
                n = n.wrapping_mul(1_103_515_245).wrapping_add(12_345);
                let k = if (x / 6 + y / 9) % 2 == 0 { 1.0 } else { 0.6 };
                let e = f64::from((n >> 16) % 21) - 10.0;
                let px: [u8; 3] =
                    std::array::from_fn(|c| (base[c] * k + e).clamp(0.0, 255.0) as u8);
                *m.at_2d_mut::<Vec3b>(y, x).unwrap() = Vec3b::from(px);
            }
        }
        m
    }

    #[test]
    fn the_template_test_rejects_every_rotation() {
        use pursuit_vision::acquire::{score_squares, AcquireConfig};
        for base in [
            [40.0, 40.0, 200.0],
            [60.0, 60.0, 60.0],
            [200.0, 120.0, 40.0],
            [225.0, 225.0, 225.0],
        ] {
            let patch = garment(base, 48);
            let all = Mat::new_rows_cols_with_default(48, 48, CV_8UC1, Scalar::all(255.0)).unwrap();
            for deg in ROTATIONS_DEG {
                let rotated = rotate_hue(&patch, &all, deg).unwrap();
                let mut frame =
                    Mat::new_rows_cols_with_default(360, 640, CV_8UC3, Scalar::all(110.0)).unwrap();
                let (a, b) = (Rect::new(100, 100, 48, 48), Rect::new(400, 100, 48, 48));
                patch.copy_to(&mut frame.roi_mut(a).unwrap()).unwrap();
                rotated.copy_to(&mut frame.roi_mut(b).unwrap()).unwrap();
                let s = score_squares(&frame, &[a, b], &patch, &AcquireConfig::default()).unwrap();
                assert!(s[0].passes, "{base:?}: the original fails: {:?}", s[0]);
                assert!(!s[1].passes, "{base:?} rotated {deg}°: passes: {:?}", s[1]);
            }
        }
    }

    #[test]
    fn mirroring_flips_left_and_right() {
        let (img, _) = figure();
        let mut m = img.clone();
        *m.at_2d_mut::<Vec3b>(0, 0).unwrap() = Vec3b::from([1, 2, 3]);
        let f = mirrored(&m).unwrap();
        assert_eq!(f.at_2d::<Vec3b>(0, 99).unwrap().0, [1, 2, 3]);
    }
}
