//! Plausibility of the cascade's faces (the `ghd-cut-skin` variant).
//!
//! Why: with [`super::GhdConfig::prefer_faces`] a single false face — on a
//! print, a bag, a knee, a brick wall — puts the person in the wrong place;
//! on CCP that was the cause of most wrong-person photos. Each test here is
//! a property every real face in a usable photo has; each is off in the
//! faithful configuration.

use opencv::core::Mat;
use opencv::prelude::*;

use super::face::{self, FaceConfig};
use super::geom::Region;
use super::{skin, GhdError};

/// The faces that pass the plausibility tests of `fc`
/// ([`FaceConfig::min_skin_share`], [`FaceConfig::min_room_below`],
/// [`FaceConfig::one_face_per_body`]).
pub fn plausible(
    bgr: &Mat,
    faces: Vec<face::Face>,
    fc: &FaceConfig,
) -> Result<Vec<face::Face>, GhdError> {
    let image_h = bgr.rows() as f64;
    let mut kept = Vec::with_capacity(faces.len());
    for f in faces {
        let r = &f.region;
        let room = fc
            .min_room_below
            .is_none_or(|k| r.bottom() + k * r.w <= image_h);
        let skin = match fc.min_skin_share {
            Some(min) if room => skin::skin_share(bgr, r)? >= min,
            _ => true,
        };
        if room && skin {
            kept.push(f);
        }
    }
    if fc.one_face_per_body {
        let all = kept.clone();
        kept.retain(|f| !all.iter().any(|a| on_the_body_of(&f.region, &a.region)));
    }
    Ok(kept)
}

/// Whether face `b` lies on the body of the person whose face is `a`: its
/// centre within ±2 face widths of `a`'s axis (shoulders φ² ≈ 2.6 head
/// widths wide, plus arms; vision.md §2.3), between half a face width and
/// eight face widths below `a`'s chin (a standing body is ≈ 7.5 heads), and
/// `b` not much larger than `a` (a larger face below would be nearer the
/// camera, not on `a`'s clothes).
pub fn on_the_body_of(b: &Region, a: &Region) -> bool {
    let (cx, cy) = (b.cx(), b.cy());
    (cx - a.cx()).abs() <= 2.0 * a.w
        && cy >= a.bottom() + 0.5 * a.w
        && cy <= a.bottom() + 8.0 * a.w
        && b.w <= 1.5 * a.w
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ghd::GhdConfig;
    use opencv::imgproc;

    #[test]
    fn plausible_faces_show_skin_and_have_room_for_a_chest() {
        use opencv::core::{Scalar, CV_8UC3};
        // Left half skin-coloured, right half blue cloth; 200 rows.
        let mut img =
            Mat::new_rows_cols_with_default(200, 200, CV_8UC3, Scalar::new(200.0, 80.0, 30.0, 0.0))
                .unwrap_or_default();
        let skin = opencv::core::Rect::new(0, 0, 100, 200);
        imgproc::rectangle(
            &mut img,
            skin,
            Scalar::new(150.0, 180.0, 230.0, 0.0),
            -1,
            imgproc::LINE_8,
            0,
        )
        .unwrap_or_default();
        let face = |x: f64, y: f64| face::Face {
            region: Region::new(x, y, 30.0, 30.0),
            confidence: 5.0,
        };
        let (on_skin, on_cloth, at_bottom) =
            (face(20.0, 20.0), face(130.0, 20.0), face(20.0, 150.0));
        let all = vec![on_skin, on_cloth, at_bottom];
        let fc = FaceConfig {
            one_face_per_body: false,
            ..GhdConfig::cut_skin().face
        };
        let kept = plausible(&img, all.clone(), &fc).unwrap_or_default();
        assert_eq!(kept, vec![on_skin]);
        // The faithful settings keep every face.
        let kept = plausible(&img, all.clone(), &FaceConfig::default()).unwrap_or_default();
        assert_eq!(kept, all);
    }

    #[test]
    fn a_face_on_the_body_of_a_higher_face_is_dropped() {
        let top = Region::new(100.0, 20.0, 40.0, 40.0);
        // On the chest, on the skirt, beside the shoulder: on the body.
        for (x, y) in [(100.0, 90.0), (110.0, 250.0), (30.0, 120.0)] {
            assert!(
                on_the_body_of(&Region::new(x, y, 40.0, 40.0), &top),
                "{x},{y}"
            );
        }
        // A neighbour at the same height, a face far below the feet, a much
        // larger (nearer) face and the top face itself are not.
        assert!(!on_the_body_of(&Region::new(200.0, 25.0, 40.0, 40.0), &top));
        assert!(!on_the_body_of(
            &Region::new(100.0, 400.0, 40.0, 40.0),
            &top
        ));
        assert!(!on_the_body_of(&Region::new(90.0, 100.0, 80.0, 80.0), &top));
        assert!(!on_the_body_of(&top, &top));
    }
}
