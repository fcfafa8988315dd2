//! The core on constructed frames: a textured square is "the person"; a fixed-squares
//! acquirer stands in for GHD's person finding and runs the real TTT detection test
//! (`acquire::score_squares`) against the photo template.

use crate::pursuit::acquirer::whole_photo_target;
use crate::pursuit::ghd_worker::{self, Purpose};
use opencv::core::{Scalar, Vec3b, CV_8UC3};
use pursuit_drone::autopilot::Phase;
use pursuit_drone::command::{AutopilotMode, FlightAction};
use pursuit_drone::failsafe::Alert;
use pursuit_drone::manual::Key;
use pursuit_vision::acquire::AcquireConfig;
use pursuit_vision::acquire::{score_squares, SquareScore};

use super::*;

const SIDE: i32 = 48;

/// Proposes the same candidate squares on every frame; k = 1.5 (upper body 1.5 × side).
struct Squares(Vec<Rect>);

impl Acquirer for Squares {
    fn photo_target(&self, photo: &Mat, _: &AcquireConfig) -> Result<PhotoTarget, AcquireError> {
        whole_photo_target(photo)
    }
    fn acquire(
        &self,
        frame: &Mat,
        target: &PhotoTarget,
        cfg: &AcquireConfig,
    ) -> Result<Acquisition, AcquireError> {
        scored(frame, &self.0, target, cfg)
    }
}

/// The squares as candidates (k = 1.5), the best passing one acquired (the last among equals).
fn scored(
    frame: &Mat,
    squares: &[Rect],
    target: &PhotoTarget,
    cfg: &AcquireConfig,
) -> Result<Acquisition, AcquireError> {
    let scores = score_squares(frame, squares, &target.template, cfg)?;
    let candidates: Vec<ScoredCandidate> = scores
        .into_iter()
        .enumerate()
        .map(|(id, score): (usize, SquareScore)| ScoredCandidate {
            id,
            person: score.square,
            upper_body: Rect::new(0, 0, SIDE, SIDE * 3 / 2),
            probability: 0.9,
            score,
        })
        .collect();
    let target = candidates
        .iter()
        .filter(|c| c.score.passes)
        .max_by(|a, b| a.score.p.total_cmp(&b.score.p))
        .map(|c| c.id);
    Ok(Acquisition { candidates, target })
}

fn texture(side: i32, seed: u32) -> Mat {
    let mut m = Mat::new_rows_cols_with_default(side, side, CV_8UC3, Scalar::all(0.0)).unwrap();
    let mut s = seed.wrapping_mul(2_654_435_761).max(1);
    for y in 0..side {
        for x in 0..side {
            s ^= s << 13;
            s ^= s >> 17;
            s ^= s << 5;
            let block = ((x / 6) * 7 + (y / 6) * 13) as u32 ^ (s >> 24);
            *m.at_2d_mut::<Vec3b>(y, x).unwrap() = Vec3b::from([
                (block.wrapping_mul(37) % 256) as u8,
                ((block >> 2).wrapping_mul(91) % 256) as u8,
                (seed.wrapping_mul(53).wrapping_add(block) % 256) as u8,
            ]);
        }
    }
    m
}

fn frame_with(patches: &[(&Mat, i32, i32)]) -> Mat {
    let mut f = Mat::new_rows_cols_with_default(360, 640, CV_8UC3, Scalar::all(90.0)).unwrap();
    for (p, x, y) in patches {
        let mut dst = Mat::roi_mut(&mut f, Rect::new(*x, *y, p.cols(), p.rows())).unwrap();
        p.copy_to(&mut dst).unwrap();
    }
    f
}

fn flying(t_ms: u64) -> FlightInputs {
    FlightInputs {
        t_ms,
        alt_m: 1.5,
        battery_pct: 90,
        navdata_age_ms: Some(5),
        flying: true,
        ..FlightInputs::default()
    }
}

fn core(squares: Vec<Rect>, every: u32) -> PursuitCore<Squares> {
    let cfg = PursuitConfig {
        acquire_every_frames: every,
        reacquire_after_lost_frames: 3,
        acquire_async: false,
        ..PursuitConfig::default()
    };
    PursuitCore::with_acquirer(cfg, Squares(squares)).unwrap()
}

#[test]
fn without_a_target_nothing_is_searched_and_the_pilot_hovers() {
    let mut c = core(vec![Rect::new(100, 100, SIDE, SIDE)], 1);
    let f = frame_with(&[]);
    for i in 0..3 {
        let s = c.on_frame(&f, &flying(i * 33));
        assert_eq!(s.order, Order::Hover);
        assert!(!s.acquired_this_frame && s.tracked.is_none());
        let a = crate::pursuit::annotate::draw(&f, &s).expect("annotated");
        assert_eq!((a.cols(), a.rows()), (640, 360));
    }
    assert_eq!(c.frames(), 3);
}

#[test]
fn acquisition_runs_every_n_frames_while_nothing_is_locked() {
    let target = texture(SIDE, 7);
    let mut c = core(vec![Rect::new(100, 100, SIDE, SIDE)], 4);
    c.set_target(&target).unwrap();
    let f = frame_with(&[(&texture(SIDE, 99), 100, 100)]);
    let ran: Vec<u64> = (1..=9)
        .filter(|&i| c.on_frame(&f, &flying(i * 33)).acquired_this_frame)
        .collect();
    assert_eq!(ran, vec![1, 5, 9]);
    assert!(!c.locked());
    assert_eq!(c.candidates().len(), 1);
    assert!(!c.candidates()[0].score.passes);
}

#[test]
fn the_acquired_square_is_tracked_as_it_moves_and_acquisition_stops() {
    let target = texture(SIDE, 7);
    let mut c = core(vec![Rect::new(200, 150, SIDE, SIDE)], 1);
    c.set_target(&target).unwrap();
    let first = c.on_frame(&frame_with(&[(&target, 200, 150)]), &flying(0));
    assert!(first.acquired_this_frame);
    assert_eq!(
        first.tracked.map(|t| t.bbox),
        Some(Rect::new(200, 150, SIDE, SIDE))
    );
    let est = first.tick.target.expect("distance estimate once acquired");
    assert!(est.distance_m > 0.0);
    for i in 1..=20 {
        let x = 200 + 4 * i;
        let s = c.on_frame(&frame_with(&[(&target, x, 150)]), &flying(33 * i as u64));
        assert!(
            !s.acquired_this_frame,
            "frame {i}: acquisition ran while locked"
        );
        let t = s.tracked.expect("tracked");
        assert!(t.found, "frame {i}: lost");
        assert!(
            (t.bbox.x - x).abs() <= 4,
            "frame {i}: box at {} not {x}",
            t.bbox.x
        );
        assert!(s.tick.target.is_some());
    }
}

/// Frames 1..=8 after an acquisition on frame 0 with a refresh every 4 tracked frames:
/// which of them re-locked, and the tracked boxes.
fn refreshed(squares: Vec<Rect>, patches: &[(&Mat, i32, i32)]) -> (Vec<u64>, Vec<Rect>) {
    let target = texture(SIDE, 7);
    let mut c = core(squares, 1);
    c.cfg.refresh_every_frames = Some(4);
    c.cfg.refresh_async = false;
    c.set_target(&target).unwrap();
    let first = frame_with(&[(&target, 200, 150)]);
    assert!(c.on_frame(&first, &flying(0)).locked_on.is_some());
    let f = frame_with(patches);
    let steps: Vec<Step> = (1..=8).map(|i| c.on_frame(&f, &flying(i * 33))).collect();
    assert!(steps.iter().all(|s| !s.acquired_this_frame));
    let relocked = (1..=8).filter(|&i| steps[i as usize - 1].locked_on.is_some());
    let boxes = steps.iter().map(|s| s.tracked.expect("tracked").bbox);
    (relocked.collect(), boxes.collect())
}

#[test]
fn a_tracked_target_is_reverified_every_n_frames_and_relocked_on_its_match() {
    let target = texture(SIDE, 7);
    let (relocked, boxes) = refreshed(
        vec![Rect::new(200, 150, SIDE, SIDE)],
        &[(&target, 200, 150)],
    );
    assert_eq!(relocked, vec![4, 8]);
    assert!(boxes.iter().all(|b| *b == Rect::new(200, 150, SIDE, SIDE)));
}

/// The target at (200, 150) and another person at (400, 200), both proposed on every frame,
/// the people shown for 2 frames while tracking, `setup` applied to the config: the core (the
/// target set) and the frame.
fn two_people(setup: impl FnOnce(&mut PursuitConfig)) -> (PursuitCore<Squares>, Mat) {
    let (target, other) = (texture(SIDE, 7), texture(SIDE, 42));
    let squares = vec![
        Rect::new(200, 150, SIDE, SIDE),
        Rect::new(400, 200, SIDE, SIDE),
    ];
    let mut c = core(squares, 1);
    c.cfg.candidates_while_tracking_frames = 2;
    setup(&mut c.cfg);
    c.set_target(&target).unwrap();
    let f = frame_with(&[(&target, 200, 150), (&other, 400, 200)]);
    (c, f)
}

#[test]
fn while_tracking_each_refresh_shows_its_people_briefly_and_a_tap_on_one_switches_the_track() {
    let (mut c, f) = two_people(|cfg| {
        cfg.refresh_every_frames = Some(4);
        cfg.refresh_async = false;
    });
    let first = c.on_frame(&f, &flying(0));
    assert!(first.locked_on.is_some() && first.candidates.len() == 2);
    let shown: Vec<usize> = (1..=8)
        .map(|i| c.on_frame(&f, &flying(i * 33)).candidates.len())
        .collect();
    // The acquisition's people for 2 frames, gone on the 3rd; each refresh (frames 4 and 8)
    // brings them back for the frame it lands on and 2 more.
    assert_eq!(shown, vec![2, 2, 0, 2, 2, 2, 0, 2]);
    assert!(c.locked());
    // Frame 8's refresh is no longer shown by frame 11, but its people stay selectable (the
    // page keeps their boxes a while): the other person is tapped while the target is
    // tracked, and the track moves to them.
    let later: Vec<usize> = (9..=11)
        .map(|i| c.on_frame(&f, &flying(i * 33)).candidates.len())
        .collect();
    assert_eq!(later, vec![2, 2, 0]);
    let tapped = c.on_command(&Command::SelectCandidate { candidate: 1 }, 400);
    assert!(matches!(tapped, Ok(None)), "{tapped:?}");
    let s = c.on_frame(&f, &flying(430));
    let t = s.tracked.expect("tracked");
    assert!(t.found);
    assert_eq!(t.bbox, Rect::new(400, 200, SIDE, SIDE));
}

#[test]
fn a_match_away_from_the_track_never_takes_it_over() {
    let target = texture(SIDE, 7);
    // The other copy, beside the track, is the acquirer's pick (equal scores, the last
    // wins): no re-lock.
    let (relocked, boxes) = refreshed(
        vec![
            Rect::new(200, 150, SIDE, SIDE),
            Rect::new(290, 150, SIDE, SIDE),
        ],
        &[(&target, 200, 150), (&target, 290, 150)],
    );
    assert!(relocked.is_empty(), "re-locked on {relocked:?}");
    assert!(boxes
        .iter()
        .all(|b| (b.x - 200).abs() <= 4 && (b.y - 150).abs() <= 4));
}

#[test]
fn an_asynchronous_refresh_lands_later_and_follows_the_track_since_its_frame() {
    let target = texture(SIDE, 7);
    // The acquirer always matches the square at (200, 150); the person then walks right.
    let mut c = core(vec![Rect::new(200, 150, SIDE, SIDE)], 1);
    c.cfg.refresh_every_frames = Some(2);
    c.set_target(&target).unwrap();
    assert!(c.cfg.refresh_async, "asynchronous by default");
    let at = |x: i32| frame_with(&[(&target, x, 150)]);
    assert!(c.on_frame(&at(200), &flying(0)).locked_on.is_some());
    // Frame 1 is tracked; frame 2 starts the refresh on the thread and goes on unchanged.
    assert!(c.on_frame(&at(200), &flying(33)).locked_on.is_none());
    let started = c.on_frame(&at(200), &flying(66));
    assert!(
        started.locked_on.is_none(),
        "the refresh does not hold the frame"
    );
    c.settle();
    // On the next frame the person stands 8 px further right; the result of frame 2
    // re-seeds on its match moved by the track's motion since then.
    let landed = c.on_frame(&at(208), &flying(99));
    let seed = landed.locked_on.expect("the finished refresh re-locks");
    let tracked = landed.tracked.expect("tracked").bbox;
    assert_eq!(seed, tracked);
    assert!((seed.x - 208).abs() <= 2 && seed.y == 150, "{seed:?}");
    // A result made for another lock (the lock was made again since its frame) is dropped.
    let f = at(208);
    let then = Rect::new(208, 150, SIDE, SIDE);
    let job = c
        .job(&f, Purpose::Refresh { tracked: then })
        .unwrap()
        .expect("a target is set");
    let mut stale = ghd_worker::run(c.acquirer.as_ref(), job);
    assert!(stale.found.as_ref().is_ok_and(|a| a.acquired().is_some()));
    stale.lock -= 1;
    c.worker.as_mut().expect("the GHD thread runs").hand(stale);
    let next = c.on_frame(&f, &flying(132));
    assert!(next.tracked.is_some_and(|t| t.found));
    assert!(
        next.locked_on.is_none(),
        "the stale result re-seeded the lock"
    );
}

#[test]
fn an_asynchronous_acquisition_locks_on_in_its_frame_and_tracks_into_the_current_one() {
    let target = texture(SIDE, 7);
    let mut c = core(vec![Rect::new(200, 150, SIDE, SIDE)], 1);
    c.cfg.acquire_async = true;
    c.set_target(&target).unwrap();
    let at = |x: i32| frame_with(&[(&target, x, 150)]);
    let first = c.on_frame(&at(200), &flying(0));
    assert!(!first.acquired_this_frame && first.locked_on.is_none());
    assert!(c.worker_busy(), "GHD runs on its thread");
    // A new target drops the running acquisition: its result changes nothing.
    c.set_target(&target).unwrap();
    c.settle();
    let stale = c.on_frame(&at(200), &flying(33));
    assert!(!stale.acquired_this_frame && stale.locked_on.is_none() && !c.locked());
    // The next one runs on frame 2; by frame 3 the person walked 6 px on: the lock is made
    // in the acquisition's frame and tracked into this one.
    c.on_frame(&at(200), &flying(66));
    c.settle();
    let landed = c.on_frame(&at(206), &flying(99));
    assert!(landed.acquired_this_frame);
    assert_eq!(landed.candidates.len(), 1);
    let m = landed.locked_on.expect("locked on");
    assert!((m.x - 206).abs() <= 2 && m.y == 150, "{m:?}");
    assert_eq!(landed.tracked.map(|t| t.bbox), Some(m));
}

#[test]
fn k_is_clamped_to_its_range_and_a_bad_range_is_refused() {
    // The test acquirer's upper body is 1.5 × the square: clamped to 1.25, D follows.
    let target = texture(SIDE, 7);
    let mut c = core(vec![Rect::new(200, 150, SIDE, SIDE)], 1);
    c.set_target(&target).unwrap();
    let s = c.on_frame(&frame_with(&[(&target, 200, 150)]), &flying(0));
    assert_eq!(c.lock_k(), 1.25);
    let est = s.tick.target.expect("estimate");
    let d = |k: f64| 560.0 * 0.276_393 * 1.75 / (k * f64::from(SIDE));
    assert!(
        (est.distance_m - d(1.25)).abs() < 0.05,
        "{} vs {}",
        est.distance_m,
        d(1.25)
    );
    for bad in [[1.3, 1.2], [0.0, 1.0], [f64::NAN, 1.0]] {
        let cfg = PursuitConfig {
            k_range: bad,
            ..PursuitConfig::default()
        };
        let err = PursuitCore::with_acquirer(cfg, Squares(vec![])).err();
        assert!(
            matches!(err, Some(CoreError::Config(_))),
            "{bad:?}: {err:?}"
        );
    }
}

#[test]
fn a_bad_detector_setting_stops_the_station_before_it_starts() {
    // Either detector: the photo's and the live frames'. The pyramid step must shrink.
    let mut photo = PursuitConfig::default();
    let mut frames = PursuitConfig::default();
    for (cfg, which) in [(&mut photo.photo_ghd, "photo"), (&mut frames.ghd, "frames")] {
        let cnn = cfg.face.cnn.as_mut().expect("the station's GHD uses MTCNN");
        cnn.scale_factor = 1.0;
        assert!(cfg.validate().is_err(), "{which}");
    }
    for cfg in [photo, frames] {
        let err = PursuitCore::new(cfg).err();
        assert!(
            matches!(&err, Some(CoreError::Ghd(GhdError::Config(m))) if m.contains("scale_factor")),
            "{err:?}"
        );
    }
}

#[test]
fn a_vanished_target_is_lost_then_searched_for_again() {
    let target = texture(SIDE, 7);
    let mut c = core(vec![Rect::new(200, 150, SIDE, SIDE)], 1);
    c.set_target(&target).unwrap();
    c.on_frame(&frame_with(&[(&target, 200, 150)]), &flying(0));
    let empty = frame_with(&[]);
    let steps: Vec<Step> = (1..=5)
        .map(|i| c.on_frame(&empty, &flying(i * 33)))
        .collect();
    for s in &steps {
        assert!(!s.tracked.expect("still locked").found);
        assert!(s.tick.target.is_none(), "a lost target must not be chased");
    }
    let searched: Vec<bool> = steps.iter().map(|s| s.acquired_this_frame).collect();
    assert_eq!(searched, vec![false, false, true, true, true]);
    let back = c.on_frame(&frame_with(&[(&target, 200, 150)]), &flying(200));
    assert!(back.tracked.expect("tracked").found);
}

#[test]
fn a_found_box_below_chase_min_p_is_not_chased_and_acquisition_searches_again() {
    let target = texture(SIDE, 7);
    let mut c = core(vec![Rect::new(200, 150, SIDE, SIDE)], 1);
    c.cfg.chase_min_p = Some(1.01); // above any P: every tracker output is a guess
    c.set_target(&target).unwrap();
    let f = frame_with(&[(&target, 200, 150)]);
    assert!(
        c.on_frame(&f, &flying(0)).tick.target.is_some(),
        "the acquisition itself is seen"
    );
    let steps: Vec<Step> = (1..=3).map(|i| c.on_frame(&f, &flying(i * 33))).collect();
    for s in &steps[..2] {
        assert!(
            s.tracked.expect("still tracking").found,
            "the tracker follows it"
        );
        assert!(s.tick.target.is_none(), "but the pilot does not chase it");
        assert!(!s.acquired_this_frame);
    }
    // After `reacquire_after_lost_frames` (3) untrusted frames acquisition runs again and
    // re-acquires through the full test (GHD square + template), which is chased.
    assert!(steps[2].acquired_this_frame && steps[2].locked_on.is_some());
    assert!(steps[2].tick.target.is_some());
}

#[test]
fn the_people_shown_expire_on_frames_whose_box_the_pilot_does_not_trust_too() {
    let (mut c, f) = two_people(|cfg| {
        cfg.chase_min_p = Some(1.01); // above any P: every tracked box is untrusted
        cfg.reacquire_after_lost_frames = 10; // no search again within these frames
        cfg.refresh_every_frames = None;
    });
    assert_eq!(c.on_frame(&f, &flying(0)).candidates.len(), 2);
    let steps: Vec<Step> = (1..=4).map(|i| c.on_frame(&f, &flying(i * 33))).collect();
    assert!(steps
        .iter()
        .all(|s| s.tracked.is_some_and(|t| t.found) && s.tick.target.is_none()));
    let shown: Vec<usize> = steps.iter().map(|s| s.candidates.len()).collect();
    assert_eq!(
        shown,
        vec![2, 2, 0, 0],
        "shown as long as on trusted frames"
    );
    // Still selectable as the recent acquisition.
    let tapped = c.on_command(&Command::SelectCandidate { candidate: 1 }, 200);
    assert!(matches!(tapped, Ok(None)), "{tapped:?}");
}

#[test]
fn a_candidate_is_selected_by_id_and_unknown_ids_change_nothing() {
    let target = texture(SIDE, 7);
    let squares = vec![
        Rect::new(50, 50, SIDE, SIDE),
        Rect::new(400, 200, SIDE, SIDE),
    ];
    let mut c = core(squares, 100);
    c.set_target(&target).unwrap();
    let other = texture(SIDE, 42);
    let f = frame_with(&[(&texture(SIDE, 99), 50, 50), (&other, 400, 200)]);
    let s = c.on_frame(&f, &flying(0));
    assert!(s.acquired_this_frame && !c.locked());
    assert_eq!(s.candidates.len(), 2);
    let err = c.on_command(&Command::SelectCandidate { candidate: 9 }, 10);
    assert!(matches!(err, Err(CoreError::NoSuchCandidate(9))));
    assert!(!c.locked());
    assert!(matches!(
        c.on_command(&Command::SelectCandidate { candidate: 1 }, 20),
        Ok(None)
    ));
    assert!(c.locked());
    let s = c.on_frame(&f, &flying(33));
    let t = s.tracked.expect("tracked");
    assert!(t.found);
    assert_eq!(t.bbox, Rect::new(400, 200, SIDE, SIDE));
}

#[test]
fn manual_keys_disarm_and_land_now_wins_within_a_tick() {
    let mut c = core(vec![], 1);
    let f = frame_with(&[]);
    let arm = Command::Autopilot {
        armed: true,
        mode: Some(AutopilotMode::Standby),
    };
    c.on_commands(vec![arm], 0);
    c.on_frame(&f, &flying(0));
    assert_ne!(c.pilot().autopilot().phase, Phase::Disarmed);
    c.on_commands(
        vec![Command::Key {
            key: Key::W,
            down: true,
        }],
        10,
    );
    assert_eq!(c.pilot().autopilot().phase, Phase::Disarmed);
    let land = Command::Flight {
        action: FlightAction::LandNow,
    };
    let up = Command::Flight {
        action: FlightAction::Takeoff,
    };
    c.on_commands(vec![land, up], 20);
    assert_eq!(c.on_frame(&f, &flying(33)).order, Order::Land);
}

#[test]
fn a_stale_navdata_sample_makes_the_order_a_hover() {
    let mut c = core(vec![], 1);
    let f = frame_with(&[]);
    c.on_commands(
        vec![Command::Key {
            key: Key::W,
            down: true,
        }],
        0,
    );
    let fresh = c.on_frame(&f, &flying(10));
    assert!(matches!(fresh.order, Order::Move(_)), "{:?}", fresh.order);
    c.on_commands(
        vec![Command::Key {
            key: Key::W,
            down: true,
        }],
        20,
    );
    let stale = FlightInputs {
        navdata_age_ms: Some(5_000),
        ..flying(30)
    };
    let s = c.on_frame(&f, &stale);
    assert_eq!(s.order, Order::Hover);
    assert!(!s.tick.alerts.is_empty());
}

#[test]
fn the_station_finds_the_photo_and_the_frames_with_their_own_detectors() {
    let cfg = PursuitConfig::default();
    assert_eq!(cfg.photo_ghd.name, "ghd-cut-cnn");
    assert_eq!(cfg.ghd.name, "ghd-cut-cnn-frames");
    // Live frames: MTCNN over the whole frame, not only around the head candidates.
    assert!(!cfg.ghd.face.for_frames().around_heads);
    assert!(StationGhd::new(&cfg).is_ok());
    // The station's MTCNN detectors load no cascade: a missing one does not matter.
    let mut cfg = PursuitConfig::default();
    cfg.photo_ghd.face.cascade_dir = "/nonexistent/cascades".into();
    cfg.ghd.face.cascade_dir = "/nonexistent/cascades".into();
    assert!(StationGhd::new(&cfg).is_ok());
    // Each detector is built from its own config: a missing cascade of a
    // cascade variant in either is named.
    for photo in [true, false] {
        let mut cfg = PursuitConfig::default();
        let broken = if photo {
            &mut cfg.photo_ghd
        } else {
            &mut cfg.ghd
        };
        *broken = pursuit_vision::ghd::GhdConfig::cut_faces();
        broken.face.cascade_dir = "/nonexistent/cascades".into();
        match StationGhd::new(&cfg) {
            Err(GhdError::CascadeMissing { path }) => {
                assert!(path.starts_with("/nonexistent/cascades"), "{path:?}")
            }
            other => panic!("photo {photo}: expected CascadeMissing, got {other:?}"),
        }
        // And a missing MTCNN network (the station's faces) is named too.
        let mut cfg = PursuitConfig::default();
        let broken = if photo {
            &mut cfg.photo_ghd
        } else {
            &mut cfg.ghd
        };
        if let Some(cnn) = broken.face.cnn.as_mut() {
            cnn.model_dir = "/nonexistent/mtcnn".into();
        }
        match StationGhd::new(&cfg) {
            Err(GhdError::ModelMissing { path }) => {
                assert!(path.starts_with("/nonexistent/mtcnn"), "{path:?}")
            }
            other => panic!("photo {photo}: expected ModelMissing, got {other:?}"),
        }
    }
}

/// A landed drone's inputs at `t_ms` with navdata `age_ms` old.
fn landed(t_ms: u64, age_ms: u64) -> FlightInputs {
    FlightInputs {
        navdata_age_ms: Some(age_ms),
        flying: false,
        alt_m: 0.0,
        ..flying(t_ms)
    }
}

#[test]
fn a_take_off_asked_on_stale_navdata_waits_for_fresh_navdata() {
    let mut c = core(vec![], 1);
    let f = frame_with(&[]);
    let up = Command::flight(FlightAction::Takeoff);
    c.on_commands(vec![up], 0);
    for t in [10, 500, 1900] {
        let s = c.on_frame(&f, &landed(t, 400));
        assert_eq!(s.order, Order::Hover, "at {t} ms");
        assert!(s
            .tick
            .alerts
            .iter()
            .any(|a| matches!(a, Alert::NavdataStale { .. })));
    }
    assert_eq!(c.on_frame(&f, &landed(1950, 5)).order, Order::Takeoff);
    assert_eq!(c.on_frame(&f, &landed(2000, 5)).order, Order::Hover, "once");
}

#[test]
fn a_take_off_is_refused_once_navdata_stays_stale_or_is_lost() {
    let f = frame_with(&[]);
    let up = || vec![Command::flight(FlightAction::Takeoff)];
    let mut c = core(vec![], 1);
    c.on_commands(up(), 0);
    c.on_frame(&f, &landed(10, 400));
    assert_eq!(c.on_frame(&f, &landed(2010, 400)).order, Order::Hover);
    assert_eq!(
        c.on_frame(&f, &landed(2050, 5)).order,
        Order::Hover,
        "given up"
    );
    c.on_commands(up(), 2060);
    assert_eq!(
        c.on_frame(&f, &landed(2070, 5)).order,
        Order::Takeoff,
        "asked again"
    );

    let mut lost = core(vec![], 1);
    lost.on_commands(up(), 0);
    let s = lost.on_frame(&f, &landed(10, 3_000));
    assert!(s.tick.alerts.contains(&Alert::NavdataLost));
    assert_eq!(lost.on_frame(&f, &landed(50, 5)).order, Order::Hover);
}

#[test]
fn a_land_while_a_take_off_waits_cancels_it() {
    let mut c = core(vec![], 1);
    let f = frame_with(&[]);
    c.on_commands(vec![Command::flight(FlightAction::Takeoff)], 0);
    c.on_frame(&f, &landed(10, 400));
    c.on_commands(vec![Command::flight(FlightAction::Land)], 20);
    assert_eq!(c.on_frame(&f, &landed(30, 5)).order, Order::Land);
    assert_eq!(c.on_frame(&f, &landed(60, 5)).order, Order::Hover);
}
