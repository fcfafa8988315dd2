//! Renderer behaviour: ground truth matches the pixels, metric
//! perspective, occlusion, determinism.

mod world_support;

use opencv::core::{self, Mat, Rect, Scalar};
use opencv::imgproc;
use opencv::prelude::*;
use pursuit_drone::sim::world::scenario::{OccluderKind, OccluderSpec, Role, Waypoint};
use pursuit_drone::sim::world::{CameraPose, Scenario, World};
use world_support::{clean, persons_dir, standing};

fn render(world: &mut World, t: f64, pose: &CameraPose) -> Mat {
    let mut out = Mat::default();
    world.render_front(t, pose, &mut out).unwrap();
    out
}

fn count_diff(a: &Mat, b: &Mat, mask: &Mat) -> i32 {
    let mut d = Mat::default();
    core::absdiff(a, b, &mut d).unwrap();
    let mut g = Mat::default();
    imgproc::cvt_color_def(&d, &mut g, imgproc::COLOR_BGR2GRAY).unwrap();
    let mut nz = Mat::default();
    imgproc::threshold(&g, &mut nz, 0.0, 255.0, imgproc::THRESH_BINARY).unwrap();
    let mut both = Mat::default();
    core::bitwise_and(&nz, mask, &mut both, &core::no_array()).unwrap();
    core::count_non_zero(&both).unwrap()
}

#[test]
fn ground_truth_box_matches_the_rendered_mask() {
    // The default scene (photos when present, generated people otherwise) with its noise,
    // walking motion and lighting on.
    let s = Scenario::default_scene();
    let dir = persons_dir();
    let mut world = World::new(&s, Some(dir.as_path())).unwrap();
    let pose = s.hover_pose();
    let target = s.target_index().unwrap();
    // The same scene with and without the target (and without shade, which would change
    // pixels around the person too).
    let mut s2 = s.clone();
    s2.lighting.regions.clear();
    let mut without = s2.clone();
    without.people.remove(target);
    let mut w_with = World::new(&s2, Some(dir.as_path())).unwrap();
    let mut w_without = World::new(&without, Some(dir.as_path())).unwrap();
    for t in [0.5, 3.0, 7.5] {
        let frame = render(&mut world, t, &pose);
        let truth = world.truth(t, &pose);
        let tt = &truth.people[target];
        let mask = world.person_mask(target).unwrap();
        let n = core::count_non_zero(&mask).unwrap();
        assert!(n > 500, "target should be well visible at t={t}: {n} px");
        let [x, y, w, h] = tt.visible_box.unwrap();
        let inside = core::count_non_zero(
            &mask
                .roi(Rect::new(x as i32, y as i32, w as i32, h as i32))
                .unwrap(),
        )
        .unwrap();
        assert!(
            f64::from(inside) >= 0.95 * f64::from(n),
            "{inside} of {n} inside"
        );
        let mb = imgproc::bounding_rect(&mask).unwrap();
        assert!(w * h <= 1.3 * f64::from(mb.width * mb.height));
        assert_eq!(tt.visible_px as i32, n);
        // The mask marks pixels that really show the person: removing the person changes them.
        let (a, b) = (
            render(&mut w_with, t, &pose),
            render(&mut w_without, t, &pose),
        );
        let m2 = w_with.person_mask(target).unwrap();
        let changed = count_diff(&a, &b, &m2);
        assert!(
            f64::from(changed) >= 0.95 * f64::from(core::count_non_zero(&m2).unwrap()),
            "t={t}: {changed}"
        );
        assert_eq!(frame.cols(), 640);
        assert_eq!(frame.rows(), 360);
        assert!(tt.visible_fraction > 0.9, "{}", tt.visible_fraction);
    }
}

#[test]
fn a_175_m_person_is_f_h_over_d_pixels_tall() {
    for generated in [true, false] {
        let dir = (!generated).then(persons_dir);
        for d in [4.0, 6.0, 8.0] {
            let mut s = clean("perspective");
            let mut p = standing("p", Role::Target, d, 0.0);
            p.photo = Some("0003".into());
            s.people.push(p);
            let mut world = World::new(&s, dir.as_deref()).unwrap();
            let pose = CameraPose::level(0.0, 0.0, 0.875, 0.0);
            render(&mut world, 1.0, &pose);
            let [_, _, _, h] = world.truth(1.0, &pose).people[0].visible_box.unwrap();
            let expected = 1.75 * 560.0 / d;
            assert!(
                (h - expected).abs() <= 0.03 * expected,
                "D={d} generated={generated}: {h} vs {expected}"
            );
        }
    }
}

#[test]
fn a_person_behind_a_pillar_is_hidden_and_the_pillar_is_drawn() {
    let mut s = clean("occlusion");
    let mut p = standing("walker", Role::Target, 9.0, -3.0);
    p.path.push(Waypoint::at(9.0, 3.0));
    p.speed_mps = 1.0;
    s.people.push(p);
    s.occluders.push(OccluderSpec {
        kind: OccluderKind::Pillar,
        x: 6.0,
        y: 0.0,
        size_m: [0.8, 0.8, 3.0],
        yaw_deg: 0.0,
        material: None,
    });
    let pose = CameraPose::level(0.0, 0.0, 1.0, 0.0);
    let mut world = World::new(&s, None).unwrap();
    let mut no_pillar = s.clone();
    no_pillar.occluders.clear();
    let mut bare = World::new(&no_pillar, None).unwrap();
    // At t = 3 s the walker is at y = 0, straight behind the pillar.
    let hidden = world.truth(3.0, &pose);
    assert!(hidden.people[0].present);
    assert_eq!(hidden.people[0].visible_fraction, 0.0);
    assert!(hidden.people[0].visible_box.is_none());
    assert!(hidden.people[0].full_box.is_some());
    let with = render(&mut world, 3.0, &pose);
    let without = render(&mut bare, 3.0, &pose);
    // The pillar occupies the image centre column (its full box lies there).
    let centre =
        Mat::new_rows_cols_with_default(360, 640, core::CV_8UC1, Scalar::all(0.0)).unwrap();
    let mut centre = centre;
    imgproc::rectangle(
        &mut centre,
        Rect::new(300, 150, 40, 40),
        Scalar::all(255.0),
        -1,
        imgproc::LINE_8,
        0,
    )
    .unwrap();
    assert!(
        count_diff(&with, &without, &centre) > 1500,
        "pillar must be drawn over the walker"
    );
    // Before and after, the walker is visible.
    for t in [0.5, 5.5] {
        let tr = world.truth(t, &pose);
        assert!(
            tr.people[0].visible_fraction > 0.9,
            "t={t}: {}",
            tr.people[0].visible_fraction
        );
    }
}

#[test]
fn same_inputs_give_byte_identical_frames() {
    let s = Scenario::default_scene();
    let mut a = World::new(&s, Some(persons_dir().as_path())).unwrap();
    let mut b = World::new(&s, Some(persons_dir().as_path())).unwrap();
    let mut pose = s.hover_pose();
    pose.yaw_deg = 7.0;
    pose.roll_deg = 2.0;
    let fa = render(&mut a, 12.34, &pose);
    render(&mut b, 3.0, &s.hover_pose());
    let fb = render(&mut b, 12.34, &pose);
    assert_eq!(fa.data_bytes().unwrap(), fb.data_bytes().unwrap());
    let fc = render(&mut b, 12.35, &pose);
    assert_ne!(fa.data_bytes().unwrap(), fc.data_bytes().unwrap());
    let (mut ga, mut gb) = (Mat::default(), Mat::default());
    a.render_bottom(4.0, &pose, &mut ga).unwrap();
    b.render_bottom(4.0, &pose, &mut gb).unwrap();
    assert_eq!((ga.cols(), ga.rows()), (320, 240));
    assert_eq!(ga.data_bytes().unwrap(), gb.data_bytes().unwrap());
    // A different seed changes the frame.
    let mut s2 = s.clone();
    s2.seed += 1;
    let fd = render(
        &mut World::new(&s2, Some(persons_dir().as_path())).unwrap(),
        12.34,
        &pose,
    );
    assert_ne!(fa.data_bytes().unwrap(), fd.data_bytes().unwrap());
}
