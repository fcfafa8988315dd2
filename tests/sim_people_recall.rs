//! People the detector can see (issue 20, docs/simulator.md): without a persons folder the
//! default world's own people are generated figures; GHD — the station's live-frame variant —
//! must propose them as persons. Recall = share of (frame, visible person) pairs with a GHD
//! candidate whose person-box centre lies in that person's true box. Rendered offline with
//! the simulator's world (a pure function of scenario, time and pose), so no clock is involved.

use opencv::core::Mat;
use pursuit_drone::sim::world::{CameraPose, FrameTruth, PersonTruth, Scenario, World};
use pursuit_server::pursuit::PursuitConfig;
use pursuit_vision::acquire::to_rect;
use pursuit_vision::ghd::Ghd;

/// Counts (hits, visible) of `who` (or every person) in one frame.
fn judge(ghd: &Ghd, frame: &Mat, truth: &FrameTruth, who: Option<usize>) -> (u32, u32) {
    let det = ghd.detect_candidates(frame).expect("GHD runs");
    let boxes: Vec<_> = det
        .candidates
        .iter()
        .map(|c| to_rect(&c.parts.person))
        .collect();
    let seen = |p: &PersonTruth| {
        p.full_box.is_some_and(|[x, y, w, h]| {
            boxes.iter().any(|r| {
                let (cx, cy) = (
                    f64::from(r.x) + f64::from(r.width) / 2.0,
                    f64::from(r.y) + f64::from(r.height) / 2.0,
                );
                cx >= x && cx <= x + w && cy >= y && cy <= y + h
            })
        })
    };
    let mut n = (0, 0);
    for p in truth
        .people
        .iter()
        .filter(|p| who.is_none_or(|i| p.index == i))
        .filter(|p| p.present && p.visible_fraction >= 0.9)
    {
        n.1 += 1;
        n.0 += u32::from(seen(p));
    }
    n
}

/// The generated people, each seen from 3.5 m (where the placed target stands), over 20 s.
#[test]
fn ghd_proposes_the_generated_people_of_the_default_world() {
    let s = Scenario::default_scene();
    let mut world = World::new(&s, None).expect("world");
    let ghd = Ghd::new(PursuitConfig::default().ghd).expect("GHD");
    let (mut hits, mut visible) = (0, 0);
    let mut frame = Mat::default();
    for (i, _) in s.people.iter().enumerate() {
        for k in 0..10 {
            let t = 2.0 * f64::from(k);
            let truth0 = world.truth(t, &s.hover_pose());
            let [px, py, _] = truth0.people[i].position_m;
            let pose = CameraPose::level(px - 3.5, py, 1.0, 0.0);
            world.render_front(t, &pose, &mut frame).expect("render");
            let truth = world.truth(t, &pose);
            let (h, v) = judge(&ghd, &frame, &truth, Some(i));
            hits += h;
            visible += v;
        }
    }
    let recall = f64::from(hits) / f64::from(visible.max(1));
    eprintln!(
        "GHD candidate recall, default world without photos, 3.5 m: {hits}/{visible} = {recall:.2}"
    );
    assert!(visible >= 15, "only {visible} visible person-frames");
    assert!(recall >= 0.6, "recall {recall:.2} ({hits}/{visible})");
}
