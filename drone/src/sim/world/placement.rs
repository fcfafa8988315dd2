//! People placed into a running world from a photo (drone.md §3 "can add a person
//! from any photo a user gives"): the photo's person cut out by the station's segmentation
//! refined with GrabCut, walking a [`wander_path`] from a stand in view of the drone start,
//! and look-alikes made from the same photo with the upper garment's hue rotated
//! (`super::lookalike`), so acquisition has to tell them apart.

use super::cutout::refined_mask;
use super::error::WorldError;
use super::lookalike::{garment_mask, mirrored, rotate_hue, ROTATIONS_DEG};
use super::scenario::{PersonSpec, Role, Scenario};
use super::wander::{wander_path, WanderStart};
use opencv::core::{Mat, Rect};
use opencv::prelude::*;

/// Height the photo's person is given (m): the autopilot's default target height, so the
/// pursuit's distance estimate starts right (drone.md §4.1).
pub const TARGET_HEIGHT_M: f64 = 1.75;
/// Look-alike heights (m): clearly different from the target's and from each other.
const LOOKALIKE_HEIGHTS_M: [f64; 3] = [1.62, 1.88, 1.68];
/// Where the look-alikes start (ahead, right of the drone start, m): in view, beside and
/// behind the target's stand, never on it.
const LOOKALIKE_STARTS: [(f64, f64); 3] = [(4.5, -1.9), (5.0, 2.0), (6.0, -3.4)];
/// Most look-alikes per photo.
pub const MAX_LOOKALIKES: usize = ROTATIONS_DEG.len();

/// What the station knows of the photo's person (photo pixels; all optional).
#[derive(Debug, Default)]
pub struct Segmentation {
    /// Person mask (non-zero = person), e.g. GHD's segmentation.
    pub person: Option<Mat>,
    /// The upper garment's mask (non-zero = garment), e.g. GHD's graph-cut garment.
    pub garment: Option<Mat>,
    /// The upper-body box.
    pub upper_body: Option<Rect>,
    /// The face box, e.g. the face GHD found.
    pub face: Option<Rect>,
}

/// How to place a photo's person.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaceOptions {
    /// Look-alikes to add (at most [`MAX_LOOKALIKES`]).
    pub lookalikes: usize,
    /// Seed of the paths.
    pub seed: u64,
    /// Number of this placement (names the people, so a replacement is visible in the truth).
    pub serial: u64,
}

/// One person ready to enter a world.
#[derive(Debug)]
pub struct PlacedPerson {
    /// Name, role, height and path.
    pub spec: PersonSpec,
    /// Colour image (BGR).
    pub bgr: Mat,
    /// Cut-out mask of `bgr` (255 = person).
    pub mask: Mat,
    /// The photo the person came from (what a user uploads for them).
    pub photo: Mat,
}

/// The photo's person as the target and `opts.lookalikes` look-alikes, with their paths in
/// `scenario`. Fails (placing no one) when the photo holds no person to cut out.
pub fn place_photo(
    scenario: &Scenario,
    photo: &Mat,
    seg: &Segmentation,
    opts: &PlaceOptions,
) -> Result<Vec<PlacedPerson>, WorldError> {
    let mask = refined_mask(photo, seg.person.as_ref(), seg.face, seg.garment.as_ref())?;
    if opencv::core::count_non_zero(&mask)? == 0 {
        return Err(WorldError::Photo {
            path: "<uploaded photo>".into(),
            reason: "no person to cut out".into(),
        });
    }
    let seed = opts.seed ^ opts.serial.rotate_left(24);
    let mut target = PersonSpec::walking(
        &format!("photo {}", opts.serial),
        Role::Target,
        wander_path(scenario, WanderStart::default(), seed),
    );
    target.height_m = TARGET_HEIGHT_M;
    target.loop_path = true;
    let mut out = vec![PlacedPerson {
        spec: target,
        bgr: photo.try_clone()?,
        mask: mask.try_clone()?,
        photo: photo.try_clone()?,
    }];
    let garment = garment_mask(&mask, seg.upper_body, seg.garment.as_ref())?;
    let looks = ROTATIONS_DEG
        .iter()
        .zip(LOOKALIKE_STARTS)
        .zip(LOOKALIKE_HEIGHTS_M)
        .take(opts.lookalikes);
    for (i, ((&degrees, (ahead, right)), height_m)) in looks.enumerate() {
        let recoloured = rotate_hue(photo, &garment, degrees)?;
        let (bgr, m) = if i % 2 == 0 {
            (mirrored(&recoloured)?, mirrored(&mask)?)
        } else {
            (recoloured, mask.try_clone()?)
        };
        let start = WanderStart {
            ahead_m: ahead,
            right_m: right,
            stand_s: 2.0,
        };
        let mut spec = PersonSpec::walking(
            &format!("photo {} look-alike {}", opts.serial, i + 1),
            Role::Distractor,
            wander_path(scenario, start, seed.wrapping_add(1 + i as u64)),
        );
        spec.height_m = height_m;
        spec.loop_path = true;
        out.push(PlacedPerson {
            spec,
            photo: bgr.try_clone()?,
            bgr,
            mask: m,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::world::World;
    use opencv::core::{Scalar, CV_8UC1, CV_8UC3};
    use opencv::imgproc;

    /// A full-body "photo": a figure (red top, blue legs, skin head) on a light backdrop,
    /// and a blocky seed mask like GHD's.
    fn photo() -> (Mat, Mat) {
        let mut img = Mat::new_rows_cols_with_default(
            400,
            240,
            CV_8UC3,
            Scalar::new(215.0, 220.0, 225.0, 0.0),
        )
        .unwrap();
        let fill = |m: &mut Mat, r: Rect, c: Scalar| {
            imgproc::rectangle(m, r, c, -1, imgproc::LINE_8, 0).unwrap()
        };
        fill(
            &mut img,
            Rect::new(100, 20, 40, 50),
            Scalar::new(120.0, 160.0, 210.0, 0.0),
        );
        fill(
            &mut img,
            Rect::new(80, 70, 80, 130),
            Scalar::new(40.0, 40.0, 200.0, 0.0),
        );
        fill(
            &mut img,
            Rect::new(85, 200, 70, 180),
            Scalar::new(120.0, 60.0, 30.0, 0.0),
        );
        let mut seed =
            Mat::new_rows_cols_with_default(400, 240, CV_8UC1, Scalar::all(0.0)).unwrap();
        fill(&mut seed, Rect::new(85, 30, 70, 330), Scalar::all(255.0));
        (img, seed)
    }

    fn opts(lookalikes: usize, serial: u64) -> PlaceOptions {
        PlaceOptions {
            lookalikes,
            seed: 7,
            serial,
        }
    }

    #[test]
    fn the_cut_out_follows_the_figure_and_the_target_is_scaled_to_its_height() {
        let s = Scenario::default_scene();
        let (img, seed) = photo();
        let seg = Segmentation {
            person: Some(seed),
            ..Segmentation::default()
        };
        let people = place_photo(&s, &img, &seg, &opts(0, 1)).unwrap();
        assert_eq!(people.len(), 1);
        let r = imgproc::bounding_rect(&people[0].mask).unwrap();
        assert!(
            (r.y - 20).abs() <= 6 && (r.y + r.height - 380).abs() <= 8,
            "{r:?}"
        );
        assert!((r.x - 80).abs() <= 6 && (r.width - 80).abs() <= 12, "{r:?}");
        // In the world: the stand is 3.5 m ahead, so a 1.75 m person is ≈ 560 · 1.75 / 3.5 px.
        let mut w = World::new(&s, None).unwrap();
        w.place(people).unwrap();
        let pose = s.hover_pose();
        let mut out = Mat::default();
        w.render_front(0.5, &pose, &mut out).unwrap();
        let truth = w.truth(0.5, &pose);
        let t = truth.target().unwrap();
        assert_eq!(t.name, "photo 1");
        let h = t.full_box.unwrap()[3];
        let expect = 560.0 * TARGET_HEIGHT_M / 3.5;
        assert!(
            (h - expect).abs() < 0.05 * expect,
            "height {h} px, expected ≈ {expect}"
        );
        assert!(t.visible_fraction > 0.9, "{t:?}");
    }

    #[test]
    fn lookalikes_differ_in_garment_height_and_path_and_replacing_removes_the_old() {
        let s = Scenario::default_scene();
        let (img, seed) = photo();
        let seg = Segmentation {
            person: Some(seed),
            upper_body: Some(Rect::new(80, 70, 80, 130)),
            ..Segmentation::default()
        };
        let people = place_photo(&s, &img, &seg, &opts(3, 1)).unwrap();
        assert_eq!(people.len(), 4);
        let heights: Vec<f64> = people.iter().map(|p| p.spec.height_m).collect();
        for (i, a) in heights.iter().enumerate() {
            for b in &heights[i + 1..] {
                assert!((a - b).abs() > 0.05, "{heights:?}");
            }
        }
        assert!(people[1..].iter().all(|p| p.spec.role == Role::Distractor));
        assert!(people[1..]
            .iter()
            .all(|p| p.spec.path != people[0].spec.path));
        let mut w = World::new(&s, None).unwrap();
        let own = s.people.len();
        w.place(people).unwrap();
        let again = place_photo(&s, &img, &seg, &opts(2, 2)).unwrap();
        w.place(again).unwrap();
        let truth = w.truth(1.0, &s.hover_pose());
        assert_eq!(truth.people.len(), own + 3);
        assert_eq!(truth.target().unwrap().name, "photo 2");
        assert!(truth.people.iter().all(|p| !p.name.starts_with("photo 1")));
        // The scenario's own target walks on as a distractor, and is the target again after.
        assert_eq!(
            truth
                .people
                .iter()
                .filter(|p| p.role == Role::Target)
                .count(),
            1
        );
        w.clear_placed().unwrap();
        let truth = w.truth(1.0, &s.hover_pose());
        assert_eq!(truth.people.len(), own);
        assert_eq!(truth.target().unwrap().name, "target");
    }

    #[test]
    fn a_bad_placement_changes_nothing() {
        let s = Scenario::default_scene();
        let (img, seed) = photo();
        let seg = Segmentation {
            person: Some(seed),
            ..Segmentation::default()
        };
        let mut people = place_photo(&s, &img, &seg, &opts(0, 1)).unwrap();
        people[0].spec.path[0].x = 500.0; // outside the 40 m world
        let mut w = World::new(&s, None).unwrap();
        assert!(w.place(people).is_err());
        assert!(w.placed_names().is_empty());
        assert_eq!(
            w.truth(1.0, &s.hover_pose()).target().unwrap().name,
            "target"
        );
    }
}
