//! Your photo in the world (docs/simulator.md): a `pursuit serve`-equivalent station
//! (built-in simulator, no persons folder) places the person of an uploaded photo into the
//! simulated world, with look-alikes; armed in standby it acquires that person — never a
//! look-alike — and keeps them in frame. Scored against the simulator's ground truth with the
//! missions' scorer. A new photo replaces the person; a refused photo places no one.
//!
//! Needs the CCP photos: `$PURSUIT_SHARED/data/persons/ccp/photos` (the Makefile exports
//! PURSUIT_SHARED; in a worktree `export PURSUIT_SHARED=/work/shared`).

use std::path::PathBuf;
use std::sync::Arc;

use pursuit_drone::sim::{TruthRecord, WorldControl};
use pursuit_gcs::http::{multipart, upload};
use pursuit_gcs::station::{start_recorded, TestStation};
use pursuit_server::mission::runner::sample_of;
use pursuit_server::mission::score::{self, Sample, ScoreContext, ScoringConfig};
use pursuit_server::pursuit::PursuitConfig;

/// Simulated seconds per wall second: the loop processes enough frames on a loaded machine;
/// everything asserted is counted on the simulated clock.
const SCALE: f64 = 0.3;
/// The CCP photo placed (the station accepts it; see docs/simulator.md for the sweep).
const PHOTO: &str = "0024";
/// A second accepted photo, for the replacement.
const OTHER: &str = "0003";

fn photo(id: &str) -> Vec<u8> {
    let shared = std::env::var_os("PURSUIT_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared")));
    let path = shared.join(format!("data/persons/ccp/photos/{id}.jpg"));
    std::fs::read(&path).unwrap_or_else(|e| {
        panic!(
            "cannot read {} ({e}): this test needs the CCP photos; set PURSUIT_SHARED to the \
             shared folder that holds data/persons/ccp (e.g. export PURSUIT_SHARED=/work/shared)",
            path.display()
        )
    })
}

async fn post_photo(st: &TestStation, jpeg: &[u8]) -> pursuit_gcs::http::Response {
    let (content_type, body) = multipart("photo", "me.jpg", "image/jpeg", jpeg);
    let (n, v) = TestStation::bearer();
    let headers = [(n, v.as_str()), ("Content-Type", content_type.as_str())];
    upload(st.addr, "POST", "/api/target", &headers, &body)
        .await
        .expect("upload request")
}

fn world(st: &TestStation) -> WorldControl {
    st.running()
        .sim_handle()
        .expect("the station runs the built-in simulator")
        .world_control()
}

/// The truth of the next frame rendered from now on.
async fn next_truth(st: &TestStation) -> Arc<TruthRecord> {
    let sim = st.running().sim_handle().expect("simulator");
    let mut rx = sim.truth_stream();
    loop {
        match tokio::time::timeout(std::time::Duration::from_secs(30), rx.recv()).await {
            Ok(Ok(r)) => return r,
            Ok(Err(tokio::sync::broadcast::error::RecvError::Lagged(_))) => continue,
            other => panic!("no truth record: {other:?}"),
        }
    }
}

/// A box centre inside a truth box.
fn centre_in(r: opencv::core::Rect, b: Option<[f64; 4]>) -> bool {
    let (cx, cy) = (
        f64::from(r.x) + f64::from(r.width) / 2.0,
        f64::from(r.y) + f64::from(r.height) / 2.0,
    );
    b.is_some_and(|[x, y, w, h]| cx >= x && cx <= x + w && cy >= y && cy <= y + h)
}

/// What one pursuit of a placed photo gave.
#[derive(Debug)]
struct Outcome {
    /// Simulated seconds from arming to the first true acquisition.
    acquired_s: Option<f64>,
    /// Acquisitions whose box centre lay in a look-alike's box.
    lookalike_hits: u32,
    /// The missions' score of the `pursue_s` seconds from the first acquisition.
    score: Option<score::Score>,
    /// Frames scored in that window.
    frames: usize,
    /// Simulated time covered by the window, s.
    covered_s: f64,
}

/// Upload `id`, take off, arm standby; follow for `pursue_s` simulated seconds after the
/// first true acquisition (or give up `give_up_s` after arming). `None`: the station refused
/// the photo (422).
async fn pursue(id: &str, pursue_s: f64, give_up_s: f64, scale: f64) -> Option<Outcome> {
    let (st, mut records) = start_recorded(|c| c.sim.time_scale = scale).await;
    let resp = post_photo(&st, &photo(id)).await;
    if resp.status == 422 {
        st.stop().await;
        return None;
    }
    assert_eq!(
        resp.status,
        200,
        "{id}: {}",
        String::from_utf8_lossy(&resp.body)
    );
    assert_eq!(resp.json()["placed_in_sim"], true);
    let placed = world(&st).placed().await.expect("placed names");
    assert_eq!(
        placed.len(),
        3,
        "the person and two look-alikes: {placed:?}"
    );

    let sim = st.running().sim_handle().expect("simulator");
    let takeoff = st.send_json("POST", "/api/flight/takeoff", "{}").await;
    assert!(takeoff.status < 300, "take-off: {}", takeoff.status);
    let arm = st
        .send_json(
            "POST",
            "/api/autopilot",
            r#"{"armed": true, "mode": "standby"}"#,
        )
        .await;
    assert_eq!(arm.status, 202, "{}", String::from_utf8_lossy(&arm.body));
    let armed_s = sim.clock().now();
    let origin = {
        let d = &sim.scenario().drone;
        [d.x, d.y, d.z]
    };
    let (mut samples, mut lookalike_hits) = (Vec::<Sample>::new(), 0u32);
    let mut first_true: Option<f64> = None;
    loop {
        let now = sim.clock().now();
        let done = match first_true {
            Some(f) => now > f + pursue_s + 1.0,
            None => now - armed_s > give_up_s,
        };
        if done {
            break;
        }
        let Ok(Some(r)) =
            tokio::time::timeout(std::time::Duration::from_secs(5), records.recv()).await
        else {
            continue;
        };
        let Some(t) = sim.truth_for(r.frame_number) else {
            continue;
        };
        if let Some(b) = r.locked_on {
            let target = t.truth.target().expect("a placed target");
            if first_true.is_none() && centre_in(b, target.full_box) {
                first_true = Some(t.time_s);
            }
            lookalike_hits += t
                .truth
                .people
                .iter()
                .filter(|p| p.name.contains("look-alike") && centre_in(b, p.full_box))
                .count() as u32;
        }
        samples.push(sample_of(&r, &t, origin));
    }
    st.stop().await;
    let Some(first) = first_true else {
        return Some(Outcome {
            acquired_s: None,
            lookalike_hits,
            score: None,
            frames: 0,
            covered_s: 0.0,
        });
    };
    let window: Vec<Sample> = samples
        .into_iter()
        .filter(|s| s.time_s >= first && s.time_s <= first + pursue_s)
        .collect();
    let pursuit = PursuitConfig::default();
    let ctx = ScoreContext {
        cfg: ScoringConfig::default(),
        fence: pursuit.flight.failsafe,
        focal_px: pursuit.flight.control.focal_px,
        frame_h: 360.0,
    };
    Some(Outcome {
        acquired_s: Some(first - armed_s),
        lookalike_hits,
        score: Some(score::score(&window, &ctx)),
        frames: window.len(),
        covered_s: window.last().map_or(0.0, |l| l.time_s - first),
    })
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_uploaded_person_is_acquired_and_followed_never_a_lookalike() {
    let o = pursue(PHOTO, 60.0, 30.0, SCALE)
        .await
        .expect("the station accepts the photo");
    eprintln!("{o:?}");
    let acquired_s = o.acquired_s.expect("the placed person was acquired");
    assert!(
        acquired_s <= 10.0,
        "acquired {acquired_s:.1} s after arming"
    );
    assert!(o.frames >= 100, "{} frames scored", o.frames);
    assert!(o.covered_s >= 59.0, "the run ended before 60 s of pursuit");
    assert_eq!(o.lookalike_hits, 0, "a look-alike was acquired");
    let s = o.score.expect("scored");
    assert_eq!(s.false_acquisitions, 0, "{s:?}");
    assert!(
        s.in_frame_ratio >= 0.95,
        "in_frame_ratio {}",
        s.in_frame_ratio
    );
}

/// The sweep of docs/simulator.md: `PURSUIT_SWEEP_PHOTOS=0001,0002,...` (CCP ids),
/// `PURSUIT_SWEEP_SECONDS` (default 60), `PURSUIT_SWEEP_SCALE` (simulated seconds per wall
/// second, default 0.3). Prints one JSON line per photo; asserts nothing
/// beyond each run completing (it measures).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "a measurement over many photos (minutes each): run on demand"]
async fn sweep_placed_photos() {
    let ids =
        std::env::var("PURSUIT_SWEEP_PHOTOS").expect("set PURSUIT_SWEEP_PHOTOS=0001,0002,...");
    let secs: f64 = std::env::var("PURSUIT_SWEEP_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(60.0);
    let scale: f64 = std::env::var("PURSUIT_SWEEP_SCALE")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(SCALE);
    for id in ids.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let Some(o) = pursue(id, secs, 30.0, scale).await else {
            println!("{}", serde_json::json!({ "photo": id, "refused": true }));
            continue;
        };
        let s = o.score.as_ref();
        println!(
            "{}",
            serde_json::json!({
                "photo": id,
                "acquired_s": o.acquired_s,
                "lookalike_acquisitions": o.lookalike_hits,
                "false_acquisitions": s.map(|s| s.false_acquisitions),
                "in_frame_ratio": s.map(|s| s.in_frame_ratio),
                "lock_ratio": s.map(|s| s.lock_ratio),
                "frames": o.frames,
                "covered_s": o.covered_s,
            })
        );
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_new_photo_replaces_the_person_and_a_refused_one_places_no_one() {
    let (st, _records) = start_recorded(|c| c.sim.time_scale = SCALE).await;
    let before = next_truth(&st).await;
    let own = before.truth.people.len();
    let own_target = before.truth.target().map(|t| t.name.clone());

    // A photo without a person is refused and places no one.
    let blank = image::RgbImage::from_pixel(320, 480, image::Rgb([180, 190, 200]));
    let mut jpeg = Vec::new();
    image::DynamicImage::ImageRgb8(blank)
        .write_to(
            &mut std::io::Cursor::new(&mut jpeg),
            image::ImageFormat::Jpeg,
        )
        .expect("encode");
    let resp = post_photo(&st, &jpeg).await;
    assert_eq!(resp.status, 422, "{}", String::from_utf8_lossy(&resp.body));
    assert!(world(&st).placed().await.expect("names").is_empty());

    let first = post_photo(&st, &photo(PHOTO)).await;
    assert_eq!(first.status, 200);
    assert_eq!(first.json()["placed_in_sim"], true);
    let names = world(&st).placed().await.expect("names");
    assert_eq!(names[0], "photo 1");
    let t = next_truth(&st).await;
    assert_eq!(t.truth.people.len(), own + 3);
    assert_eq!(t.truth.target().map(|p| p.name.as_str()), Some("photo 1"));

    let second = post_photo(&st, &photo(OTHER)).await;
    assert_eq!(second.status, 200);
    let t = next_truth(&st).await;
    assert_eq!(
        t.truth.people.len(),
        own + 3,
        "the old person left the world"
    );
    assert_eq!(t.truth.target().map(|p| p.name.as_str()), Some("photo 2"));
    assert!(t
        .truth
        .people
        .iter()
        .all(|p| !p.name.starts_with("photo 1")));

    // Refused again: the placed people of photo 2 stay.
    assert_eq!(post_photo(&st, &jpeg).await.status, 422);
    let names = world(&st).placed().await.expect("names");
    assert!(names.iter().all(|n| n.starts_with("photo 2")), "{names:?}");

    let del = st.send_json("DELETE", "/api/target", "{}").await;
    assert_eq!(del.status, 200);
    assert!(world(&st).placed().await.expect("names").is_empty());
    let t = next_truth(&st).await;
    assert_eq!(t.truth.people.len(), own);
    assert_eq!(t.truth.target().map(|p| p.name.clone()), own_target);
    st.stop().await;
}
