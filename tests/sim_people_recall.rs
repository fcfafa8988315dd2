//! People the detector can see (docs/simulator.md): without a persons folder the
//! default world's own people are generated figures; GHD — the station's live-frame variant —
//! must propose them as persons. Recall = share of (frame, visible person) pairs with a GHD
//! candidate whose person-box centre lies in that person's true box. Rendered offline with
//! the simulator's world (a pure function of scenario, time and pose), so no clock is involved.

use opencv::core::Mat;
use pursuit_drone::sim::world::{given, CameraPose, FrameTruth, PersonTruth, Scenario, World};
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

/// Recall over every person of `s`, each seen from 3.5 m (where a placed target stands)
/// at ten instants over 20 s: (hits, visible person-frames).
fn recall(s: &Scenario) -> (u32, u32) {
    let mut world = World::new(s, None).expect("world");
    let ghd = Ghd::new(PursuitConfig::default().ghd).expect("GHD");
    let (mut hits, mut visible) = (0, 0);
    let mut frame = Mat::default();
    for i in 0..s.people.len() {
        for k in 0..10 {
            let t = 2.0 * f64::from(k);
            let [px, py, _] = world.truth(t, &s.hover_pose()).people[i].position_m;
            let pose = CameraPose::level(px - 3.5, py, 1.0, 0.0);
            world.render_front(t, &pose, &mut frame).expect("render");
            let truth = world.truth(t, &pose);
            let (h, v) = judge(&ghd, &frame, &truth, Some(i));
            hits += h;
            visible += v;
        }
    }
    (hits, visible)
}

/// With photos users gave kept (as the station keeps every placed photo), the default
/// world's own people are real photographed persons, and GHD proposes them.
#[test]
fn kept_photos_make_the_default_worlds_people_detectable() {
    let shared = std::env::var_os("PURSUIT_SHARED")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| {
            std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared"))
        });
    let ccp = shared.join("data/persons/ccp");
    let dir = tempfile::tempdir().expect("temp dir");
    for id in ["0003", "0024"] {
        let read = |p: std::path::PathBuf, flags| {
            let m = opencv::imgcodecs::imread(&p, flags).expect("imread");
            assert!(
                !opencv::prelude::MatTraitConst::empty(&m),
                "cannot read {}: this test needs the CCP photos; set PURSUIT_SHARED to the shared \
                 folder holding data/persons/ccp (export PURSUIT_SHARED=/work/shared)",
                p.display()
            );
            m
        };
        let photo = read(
            ccp.join(format!("photos/{id}.jpg")),
            opencv::imgcodecs::IMREAD_COLOR,
        );
        let mask = read(
            ccp.join(format!("masks/{id}.png")),
            opencv::imgcodecs::IMREAD_GRAYSCALE,
        );
        given::keep(dir.path(), id, &photo, &mask).expect("kept");
    }
    let mut s = Scenario::default_scene();
    assert_eq!(given::use_kept(&mut s, dir.path()), s.people.len());
    let (hits, visible) = recall(&s);
    let r = f64::from(hits) / f64::from(visible.max(1));
    eprintln!(
        "GHD candidate recall, default world with kept photos, 3.5 m: {hits}/{visible} = {r:.2}"
    );
    assert!(visible >= 15, "only {visible} visible person-frames");
    assert!(r >= 0.6, "recall {r:.2} ({hits}/{visible})");
}

/// The generated figures (no photos at all): measured, not asserted — GHD proposes none
/// of them (docs/simulator.md).
#[test]
#[ignore = "a measurement: GHD does not propose the generated figures"]
fn generated_people_recall() {
    let (hits, visible) = recall(&Scenario::default_scene());
    eprintln!(
        "GHD candidate recall, default world without photos, 3.5 m: {hits}/{visible} = {:.2}",
        f64::from(hits) / f64::from(visible.max(1))
    );
}
