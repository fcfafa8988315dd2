//! `pursuit eval acquire` harness: the station's acquisition (vision.md §4) on every photo of
//! a persons folder, without the closed loop. Each photo goes through the station's own path —
//! GHD's photo target, the simulator's cut-out placing that person (and look-alikes with the
//! upper garment's hue rotated) into a scenario's world — and the world is rendered from a
//! still camera at the distances where a pursuit acquires, from several sides. Every frame
//! is acquired as the loop acquires it (live GHD, the template test), and judged against the
//! renderer's truth: did GHD propose the person, did the template test pass them, did it pass
//! someone else. Why offline: a scored mission flies one photo for minutes of simulated time
//! and says only whether it acquired; this asks the same question of a hundred photos in
//! minutes and says which half of the test failed, so a change can be chosen on the
//! development photos and checked on the validation ones (the detection split,
//! [`super::detect::in_validation`]).

use std::path::{Path, PathBuf};

use anyhow::Context;
use opencv::core::{Mat, Rect};
use opencv::imgcodecs;
use pursuit_drone::sim::world::scenario::Role;
use pursuit_drone::sim::world::{
    place_photo, CameraPose, FrameTruth, PlaceOptions, Scenario, World,
};
use pursuit_server::pursuit::acquirer::{Acquirer, StationGhd};
use pursuit_server::pursuit::PursuitConfig;
use pursuit_server::sim_place::segmentation;
use pursuit_vision::acquire::{to_rect, xywh, Acquisition, PhotoTarget, ScoredCandidate};
use serde::{Deserialize, Serialize};

use super::report::{progress, read_image};
use super::split::Split;

/// Look-alikes placed beside each photo's person (as the station places them).
const LOOKALIKES: usize = 2;
/// Seed of the placed people's paths.
const SEED: u64 = 7;
/// A person counts as in view when this share of their silhouette is rendered.
const VISIBLE: f64 = 0.9;

/// What to run: the views per photo and the detectors.
#[derive(Debug, Clone)]
pub struct AcquireOptions {
    /// The world the people are placed into.
    pub scenario: Scenario,
    /// Camera distances from the target (m).
    pub distances_m: Vec<f64>,
    /// Views per distance: instants 2 s apart, each from another side of the target.
    pub views: usize,
    /// The station's settings (photo and live GHD, the template test).
    pub station: PursuitConfig,
    /// Write every rendered view here as `PHOTO-dD-yY.png` (None: write nothing).
    pub views_dir: Option<PathBuf>,
}

/// One rendered view of one photo's person.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ViewResult {
    /// Camera distance from the target (m).
    pub distance_m: f64,
    /// Camera heading (degrees clockwise from north).
    pub yaw_deg: f64,
    /// Whether the target was in view (≥ 90 % of the silhouette rendered).
    pub visible: bool,
    /// The share of the target's silhouette rendered.
    pub visible_fraction: f64,
    /// Whether GHD proposed a person whose box centre lies on the target.
    pub proposed: bool,
    /// Whether the template test acquired the target.
    pub acquired: bool,
    /// Whether the template test acquired someone else (a look-alike or another person).
    pub false_acquisition: bool,
    /// The template test of the best candidate on the target (None: none proposed).
    pub target_test: Option<TestResult>,
    /// The template test of the candidate acquired, whoever it is (None: nobody acquired):
    /// with [`ViewResult::acquired_on`] it says why a false acquisition won.
    #[serde(default)]
    pub acquired_test: Option<TestResult>,
    /// Whose silhouette box holds the centre of the acquired window (the renderer's name
    /// of the person, the target's first; None: nobody's, or nobody acquired).
    #[serde(default)]
    pub acquired_on: Option<String>,
    /// The acquired window, frame pixels `[x, y, w, h]` (what the tracker would start on).
    #[serde(default)]
    pub acquired_window: Option<[i32; 4]>,
}

/// The template test of one candidate: P, its parts and P₂ (vision.md §3.1: passes when
/// P ≥ T₂ and min((P − P₂)/(1 − P), I, C) ≥ T₃).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TestResult {
    /// P = I(1 − γ) + γC.
    pub p: f64,
    /// I = (NCC + 1)/2.
    pub i: f64,
    /// C, the colour probability.
    pub c: f64,
    /// P₂, the best P elsewhere in the searched region.
    pub p2: f64,
    /// The colour overlap of the matched window with the template (vision.md §4.1).
    #[serde(default)]
    pub colour_overlap: f64,
    /// Whether the test passed.
    pub passes: bool,
    /// The candidate's template square, frame pixels `[x, y, w, h]`: with
    /// [`TestResult::upper_body`] it says how much of the garment the frame's cut kept.
    #[serde(default)]
    pub square: [i32; 4],
    /// The candidate's upper-body box, frame pixels `[x, y, w, h]`.
    #[serde(default)]
    pub upper_body: [i32; 4],
}

/// One photo's views.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PhotoResult {
    /// Photo id (file stem).
    pub photo: String,
    /// Why the photo gave no target (the station refuses it), if it did not.
    pub refused: Option<String>,
    /// The views rendered.
    pub views: Vec<ViewResult>,
    /// The photo's template square, photo pixels `[x, y, w, h]` (None: refused).
    #[serde(default)]
    pub square: Option<[i32; 4]>,
    /// The photo's upper-body box, photo pixels `[x, y, w, h]` (None: refused).
    #[serde(default)]
    pub upper_body: Option<[i32; 4]>,
}

impl PhotoResult {
    fn visible(&self) -> impl Iterator<Item = &ViewResult> {
        self.views.iter().filter(|v| v.visible)
    }

    /// Whether the target was acquired in at least one view.
    pub fn ever_acquired(&self) -> bool {
        self.visible().any(|v| v.acquired)
    }
}

/// The summary over all photos.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Photos tried.
    pub photos: usize,
    /// Photos the station refused (no person, too small).
    pub refused: usize,
    /// Views with the target in view.
    pub visible_views: usize,
    /// Share of those views where GHD proposed the target.
    pub proposed_rate: f64,
    /// Share of those views where the target was acquired.
    pub acquired_rate: f64,
    /// Share of the views where GHD proposed the target that the template test passed.
    pub passed_when_proposed: f64,
    /// Share of the photos (refused ones included) acquired in at least one view.
    pub photos_acquired: f64,
    /// Views in which someone other than the target was acquired (target: 0).
    pub false_acquisitions: usize,
}

/// The whole `pursuit eval acquire` output.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Report {
    /// The scenario the people were placed into.
    pub scenario: String,
    /// The split the photos were chosen by (`--split`; absent: every photo).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub split: Option<Split>,
    /// Per photo.
    pub results: Vec<PhotoResult>,
    /// Over all photos.
    pub summary: Summary,
}

/// The photos of a persons folder (`photos/*.jpg`, by id), those of `split` only.
pub fn photo_paths(dir: &Path, split: Option<Split>) -> anyhow::Result<Vec<PathBuf>> {
    let photos = dir.join("photos");
    let mut out: Vec<PathBuf> = std::fs::read_dir(&photos)
        .with_context(|| format!("cannot read {}", photos.display()))?
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "jpg"))
        .filter(|p| split.is_none_or(|s| s.keeps(super::detect::in_validation(&stem(p)))))
        .collect();
    out.sort();
    anyhow::ensure!(!out.is_empty(), "no photo under {}", photos.display());
    Ok(out)
}

fn stem(p: &Path) -> String {
    p.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// Whether the centre of `r` lies in the truth box `b` (`[x, y, w, h]`).
fn centre_in(r: Rect, b: Option<[f64; 4]>) -> bool {
    let (cx, cy) = (
        f64::from(r.x) + f64::from(r.width) / 2.0,
        f64::from(r.y) + f64::from(r.height) / 2.0,
    );
    b.is_some_and(|[x, y, w, h]| cx >= x && cx <= x + w && cy >= y && cy <= y + h)
}

impl From<&ScoredCandidate> for TestResult {
    fn from(c: &ScoredCandidate) -> Self {
        let s = c.score;
        Self {
            p: s.p,
            i: s.i,
            c: s.c,
            p2: s.p2,
            colour_overlap: s.colour_overlap,
            passes: s.passes,
            square: xywh(s.square),
            upper_body: xywh(c.upper_body),
        }
    }
}

/// What the template test chose in one view, judged against the renderer's truth.
#[derive(Debug, Clone, PartialEq)]
struct Verdict {
    proposed: bool,
    acquired: bool,
    /// Acquired someone else: a look-alike or another person.
    false_acquisition: bool,
    target_test: Option<TestResult>,
    acquired_test: Option<TestResult>,
    acquired_on: Option<String>,
    acquired_window: Option<[i32; 4]>,
}

/// Judge one acquisition against the frame's truth. GHD proposed the target when a
/// candidate's person box centre lies in the target's silhouette box; an acquisition is
/// judged by the window the template test matched (what the tracker starts on): on the
/// target when its centre lies in the target's box, false when it lies in another person's
/// box only.
fn judge(acq: &Acquisition, truth: &FrameTruth) -> Verdict {
    let target = truth.target();
    let on_target = |r: Rect| target.is_some_and(|t| centre_in(r, t.full_box));
    let on_other = |r: Rect| {
        truth
            .people
            .iter()
            .filter(|p| p.role != Role::Target && p.present)
            .any(|p| centre_in(r, p.full_box))
    };
    let best = acq
        .candidates
        .iter()
        .filter(|c| on_target(c.person))
        .max_by(|a, b| a.score.p.total_cmp(&b.score.p));
    let acquired = acq.acquired();
    let chosen = acquired.map(|c| c.score.matched);
    let on_whom = |r: Rect| {
        let mut present = truth.people.iter().filter(|p| p.present);
        let whom = target
            .filter(|t| centre_in(r, t.full_box))
            .or_else(|| present.find(|p| centre_in(r, p.full_box)));
        whom.map(|p| p.name.clone())
    };
    Verdict {
        proposed: best.is_some(),
        acquired: chosen.is_some_and(on_target),
        false_acquisition: chosen.is_some_and(|r| !on_target(r) && on_other(r)),
        target_test: best.map(TestResult::from),
        acquired_test: acquired.map(TestResult::from),
        acquired_on: chosen.and_then(on_whom),
        acquired_window: chosen.map(xywh),
    }
}

/// The camera `d` m from `at` (feet, map frame), looking at it along `yaw_deg`.
fn camera(at: [f64; 3], d: f64, yaw_deg: f64, altitude_m: f64) -> CameraPose {
    let (s, c) = yaw_deg.to_radians().sin_cos();
    CameraPose::level(at[0] - d * c, at[1] - d * s, altitude_m, yaw_deg)
}

/// Every view of one photo's person placed into a fresh world.
fn views_of(
    acquirer: &StationGhd,
    target: &PhotoTarget,
    (photo_id, photo): (&str, &Mat),
    opts: &AcquireOptions,
) -> anyhow::Result<Vec<ViewResult>> {
    // The scenario's own people stand where a placed person starts (in view of the drone
    // start) and would hide them; the look-alikes are the distractors here.
    let mut scenario = opts.scenario.clone();
    scenario.people.clear();
    let mut world = World::new(&scenario, None)?;
    let place = PlaceOptions {
        lookalikes: LOOKALIKES,
        seed: SEED,
        serial: 1,
    };
    world.place(place_photo(
        &scenario,
        photo,
        &segmentation(target),
        &place,
    )?)?;
    let altitude = scenario.hover_pose().z;
    let mut frame = Mat::default();
    let mut out = Vec::new();
    for &d in &opts.distances_m {
        for k in 0..opts.views {
            let t = 2.0 * k as f64;
            let yaw = 360.0 * k as f64 / opts.views as f64;
            let feet = world
                .truth(t, &scenario.hover_pose())
                .target()
                .map(|p| p.position_m)
                .context("the placed person is not in the truth")?;
            let pose = camera(feet, d, yaw, altitude);
            world.render_front(t, &pose, &mut frame)?;
            let truth = world.truth(t, &pose);
            let who = truth.target().context("no target in the truth")?;
            if let Some(dir) = &opts.views_dir {
                let name = format!("{photo_id}-d{d}-y{yaw:.0}.png");
                write_view(&dir.join(name), &frame)?;
            }
            let (visible, visible_fraction) = (
                who.present && who.visible_fraction >= VISIBLE,
                who.visible_fraction,
            );
            let acq = acquirer.acquire(&frame, target, &opts.station.acquire)?;
            let v = judge(&acq, &truth);
            out.push(ViewResult {
                distance_m: d,
                yaw_deg: yaw,
                visible,
                visible_fraction,
                proposed: v.proposed,
                acquired: v.acquired,
                false_acquisition: v.false_acquisition,
                target_test: v.target_test,
                acquired_test: v.acquired_test,
                acquired_on: v.acquired_on,
                acquired_window: v.acquired_window,
            });
        }
    }
    Ok(out)
}

fn write_view(path: &Path, frame: &Mat) -> anyhow::Result<()> {
    let name = path.to_str().context("non-UTF-8 path")?;
    anyhow::ensure!(
        imgcodecs::imwrite(name, frame, &opencv::core::Vector::new())?,
        "cannot write {}",
        path.display()
    );
    Ok(())
}

/// One photo: its target (or why the station refuses it) and its views.
fn evaluate_photo(
    acquirer: &StationGhd,
    path: &Path,
    opts: &AcquireOptions,
) -> anyhow::Result<PhotoResult> {
    let photo = read_image(path, imgcodecs::IMREAD_COLOR)?;
    let mut result = PhotoResult {
        photo: stem(path),
        refused: None,
        views: Vec::new(),
        square: None,
        upper_body: None,
    };
    match acquirer.photo_target(&photo, &opts.station.acquire) {
        Ok(target) => {
            result.views = views_of(acquirer, &target, (&result.photo, &photo), opts)?;
            result.square = Some(xywh(target.square));
            result.upper_body = Some(xywh(to_rect(&target.parts.upper_body)));
        }
        Err(e) => result.refused = Some(e.to_string()),
    }
    Ok(result)
}

fn share(n: usize, of: usize) -> f64 {
    if of == 0 {
        0.0
    } else {
        n as f64 / of as f64
    }
}

/// The summary of `results`.
pub fn summarise(results: &[PhotoResult]) -> Summary {
    let visible: Vec<&ViewResult> = results.iter().flat_map(|r| r.visible()).collect();
    let count = |f: fn(&ViewResult) -> bool| visible.iter().filter(|v| f(v)).count();
    let proposed = count(|v| v.proposed);
    Summary {
        photos: results.len(),
        refused: results.iter().filter(|r| r.refused.is_some()).count(),
        visible_views: visible.len(),
        proposed_rate: share(proposed, visible.len()),
        acquired_rate: share(count(|v| v.acquired), visible.len()),
        passed_when_proposed: share(count(|v| v.proposed && v.acquired), proposed),
        photos_acquired: share(
            results.iter().filter(|r| r.ever_acquired()).count(),
            results.len(),
        ),
        false_acquisitions: results
            .iter()
            .flat_map(|r| &r.views)
            .filter(|v| v.false_acquisition)
            .count(),
    }
}

/// Run the acquisition over `photos`.
pub fn evaluate(
    photos: &[PathBuf],
    opts: &AcquireOptions,
    split: Option<Split>,
) -> anyhow::Result<Report> {
    let acquirer = StationGhd::new(&opts.station)?;
    let bar = progress(photos.len() as u64, "acquire");
    let mut results = Vec::with_capacity(photos.len());
    for path in photos {
        results.push(
            evaluate_photo(&acquirer, path, opts)
                .with_context(|| format!("photo {}", path.display()))?,
        );
        bar.inc(1);
    }
    bar.finish_and_clear();
    Ok(Report {
        scenario: opts.scenario.name.clone(),
        split,
        summary: summarise(&results),
        results,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use pursuit_drone::sim::world::PersonTruth;
    use pursuit_vision::acquire::SquareScore;

    fn view(visible: bool, proposed: bool, acquired: bool, other: bool) -> ViewResult {
        ViewResult {
            distance_m: 3.0,
            yaw_deg: 0.0,
            visible,
            visible_fraction: if visible { 1.0 } else { 0.0 },
            proposed,
            acquired,
            false_acquisition: other,
            target_test: None,
            acquired_test: None,
            acquired_on: None,
            acquired_window: None,
        }
    }

    fn person(name: &str, role: Role, full_box: [f64; 4]) -> PersonTruth {
        PersonTruth {
            index: 0,
            name: name.into(),
            role,
            present: true,
            position_m: [0.0; 3],
            heading_deg: 0.0,
            speed_mps: 0.0,
            height_m: 1.75,
            distance_m: 3.0,
            depth_m: None,
            visible_px: 1,
            visible_fraction: 1.0,
            visible_box: Some(full_box),
            full_box: Some(full_box),
            upper_box: None,
        }
    }

    fn candidate(id: usize, person: Rect, matched: Rect, p: f64) -> ScoredCandidate {
        ScoredCandidate {
            id,
            person,
            upper_body: person,
            probability: 1.0,
            score: SquareScore {
                square: matched,
                matched,
                p,
                i: p,
                c: p,
                p2: 0.0,
                colour_overlap: 0.61,
                passes: true,
            },
        }
    }

    #[test]
    fn a_window_on_a_look_alike_is_a_false_acquisition_named_after_them() {
        // The target in front (x 240–380) half covers a look-alike behind (x 180–270).
        let truth = FrameTruth {
            t_s: 0.0,
            width: 640,
            height: 360,
            drone: CameraPose {
                x: 0.0,
                y: 0.0,
                z: 1.0,
                yaw_deg: 0.0,
                pitch_deg: 0.0,
                roll_deg: 0.0,
            },
            people: vec![
                person("photo 1", Role::Target, [240.0, 40.0, 140.0, 320.0]),
                person(
                    "photo 1 look-alike 1",
                    Role::Distractor,
                    [180.0, 60.0, 90.0, 240.0],
                ),
            ],
        };
        let on_target = candidate(
            0,
            Rect::new(250, 40, 120, 300),
            Rect::new(280, 150, 60, 60),
            0.86,
        );
        let behind = candidate(
            1,
            Rect::new(185, 60, 80, 230),
            Rect::new(190, 130, 40, 40),
            0.9,
        );
        let won_by = |target: usize| Acquisition {
            candidates: vec![on_target, behind],
            target: Some(target),
        };
        let v = judge(&won_by(1), &truth);
        assert!(v.proposed && !v.acquired && v.false_acquisition);
        assert_eq!(v.acquired_on.as_deref(), Some("photo 1 look-alike 1"));
        assert_eq!(v.acquired_test.map(|t| t.p), Some(0.9));
        assert_eq!(v.acquired_window, Some([190, 130, 40, 40]));
        let acquired = v.acquired_test.expect("an acquired test");
        assert_eq!(
            (acquired.square, acquired.upper_body),
            ([190, 130, 40, 40], [185, 60, 80, 230]),
            "the candidate's own square and upper body, not the target's"
        );
        assert_eq!(acquired.colour_overlap, 0.61);
        assert_eq!(v.target_test.map(|t| t.p), Some(0.86));
        // A window in both boxes is the target's.
        let mut both = won_by(1);
        both.candidates[1].score.matched = Rect::new(245, 150, 20, 20);
        let v = judge(&both, &truth);
        assert!(v.acquired && !v.false_acquisition);
        assert_eq!(v.acquired_on.as_deref(), Some("photo 1"));
        let v = judge(&won_by(0), &truth);
        assert!(v.acquired && v.acquired_on.as_deref() == Some("photo 1"));
    }

    #[test]
    fn the_summary_counts_visible_views_and_every_false_acquisition() {
        let results = vec![
            PhotoResult {
                photo: "0001".into(),
                refused: None,
                views: vec![
                    view(true, true, true, false),
                    view(true, true, false, false),
                    view(true, false, false, true),
                    view(false, false, false, true),
                ],
                square: Some([0, 0, 40, 40]),
                upper_body: Some([0, 0, 50, 60]),
            },
            PhotoResult {
                photo: "0002".into(),
                refused: Some("no person found in the photo".into()),
                views: Vec::new(),
                square: None,
                upper_body: None,
            },
        ];
        let s = summarise(&results);
        assert_eq!((s.photos, s.refused, s.visible_views), (2, 1, 3));
        assert!((s.proposed_rate - 2.0 / 3.0).abs() < 1e-12);
        assert!((s.acquired_rate - 1.0 / 3.0).abs() < 1e-12);
        assert!((s.passed_when_proposed - 0.5).abs() < 1e-12);
        assert!((s.photos_acquired - 0.5).abs() < 1e-12);
        assert_eq!(
            s.false_acquisitions, 2,
            "out of view too: someone else was locked"
        );
    }

    #[test]
    fn the_camera_stands_d_metres_before_the_target_looking_at_it() {
        let p = camera([10.0, 5.0, 0.0], 3.0, 90.0, 1.2);
        assert!(
            (p.x - 10.0).abs() < 1e-9 && (p.y - 2.0).abs() < 1e-9,
            "{p:?}"
        );
        assert_eq!((p.z, p.yaw_deg), (1.2, 90.0));
    }
}
