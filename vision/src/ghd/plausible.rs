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

/// How far a person's body reaches from the face, in face widths `w` of
/// that face: the shoulders are φ² ≈ 2.6 head widths wide (vision.md §2.3),
/// so ±2 w about the axis holds them and the arms.
const BODY_HALF_WIDTH: f64 = 2.0;
/// The body starts half a face width below the chin (the neck) …
const BODY_FROM_CHIN: f64 = 0.5;
/// … and ends about eight face widths below it (a standing adult is ≈ 7.5
/// heads tall; an anthropometric estimate, not from the spec).
const BODY_TO_CHIN: f64 = 8.0;
/// A face more than this much larger than `a` would be nearer the camera,
/// another person in front, not a print on `a`'s clothes.
const MAX_SIZE_RATIO: f64 = 1.5;

/// Whether face `b` lies on the body of the person whose face is `a`: its
/// centre within `BODY_HALF_WIDTH` face widths of `a`'s axis, between
/// `BODY_FROM_CHIN` and `BODY_TO_CHIN` face widths below `a`'s chin, and
/// `b` at most `MAX_SIZE_RATIO` times as wide as `a` (the constants of this module).
pub fn on_the_body_of(b: &Region, a: &Region) -> bool {
    let (cx, cy) = (b.cx(), b.cy());
    (cx - a.cx()).abs() <= BODY_HALF_WIDTH * a.w
        && cy >= a.bottom() + BODY_FROM_CHIN * a.w
        && cy <= a.bottom() + BODY_TO_CHIN * a.w
        && b.w <= MAX_SIZE_RATIO * a.w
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
