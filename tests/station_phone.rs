//! The phone-first UI (UI brief, gcs.md §2) in real headless Chromium (Playwright with
//! Debian's /usr/bin/chromium) against a station running the real simulator:
//!
//! * `phone_layout_tap_to_track_reload_and_refusal`: phone portrait, landscape and desktop
//!   have no horizontal overflow, touch targets ≥ 44 px on the phone sizes and no serious or
//!   critical axe-core violations (screenshots under target/ui-screenshots); with the
//!   simulator's photo-textured people and a target photo, tapping a person's box on the
//!   video selects them on the first try and the strip shows the lock; a reload restores the
//!   target panel; a refused text command keeps its text and shows a red error.
//! * `phone_sticks_camera_and_route_against_the_simulator`: the camera button and `X` switch
//!   the simulator's `video:video_channel` (alternating); the right stick held forward flies
//!   forward (truth vx > 0.3 m/s) and letting go hovers within 0.5 s of simulated time;
//!   waypoints tapped on the map are sent, drawn and flown by search mode (the true path
//!   passes within each waypoint's radius).
//!
//! The page and this test talk over the node process's stdin/stdout: the page announces a
//! step, the test checks the simulator and answers `go`. Waits are guards, never assertions.

use std::path::{Path, PathBuf};
use std::time::Duration;

use pursuit_drone::sim::SimSnapshot;
use pursuit_gcs::browser::Page;
use pursuit_gcs::station::{start_with, TestStation};

/// Wall-time guard of one wait on the simulator.
const GUARD: Duration = Duration::from_secs(150);

/// The two tests run one at a time: each flies a simulator at 30 frames/s and drives a
/// Chromium in real time. Run side by side on a 2-core machine, the tap-to-track test at times
/// saw no person box within its 90 s; alone, it passes.
static ONE_AT_A_TIME: tokio::sync::Mutex<()> = tokio::sync::Mutex::const_new(());

fn shared() -> PathBuf {
    std::env::var_os("PURSUIT_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared")))
}

/// Polls the simulator's truth until `f` holds.
async fn until_sim(st: &TestStation, what: &str, f: impl Fn(&SimSnapshot) -> bool) -> SimSnapshot {
    let poll = async {
        loop {
            let s = st.sim();
            if f(&s) {
                return s;
            }
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
    };
    tokio::time::timeout(GUARD, poll)
        .await
        .unwrap_or_else(|_| panic!("the simulator never showed: {what}"))
}

/// Forward speed in the body frame, m/s.
fn forward_mps(s: &SimSnapshot) -> f64 {
    let b = &s.body;
    b.vn * b.yaw.cos() + b.ve * b.yaw.sin()
}

/// A CCP photo of someone not in the default scene (its people are 0003 and 0010), so the
/// station does not lock on by itself before the tap. The tap-to-track test keeps the photo's
/// person out of the world (`sim.place_target = false`): placed, it is acquired on its own.
fn target_photo() -> PathBuf {
    let p = shared().join("data/persons/ccp/photos/0001.jpg");
    assert!(
        p.is_file(),
        "missing {}: set PURSUIT_SHARED to the shared data folder (see the Makefile)",
        p.display()
    );
    p
}

fn persons_dir() -> PathBuf {
    let d = shared().join("data/persons/ccp");
    assert!(
        d.is_dir(),
        "missing {}: set PURSUIT_SHARED to the shared data folder (see the Makefile)",
        d.display()
    );
    d
}

fn screenshot_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("target/ui-screenshots")
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn phone_layout_tap_to_track_reload_and_refusal() {
    let _alone = ONE_AT_A_TIME.lock().await;
    let persons = persons_dir();
    let st = start_with(|c| {
        c.sim.persons_dir = Some(persons);
        c.sim.place_target = false;
    })
    .await;
    let env = [
        ("STATION_PHOTO", target_photo().display().to_string()),
        ("SCREENSHOT_DIR", screenshot_dir().display().to_string()),
    ];
    let mut page = Page::spawn(&st, "phone_layout.mjs", &env);
    let seen = page.next().await;
    page.finish().await;
    st.stop().await;

    for name in ["phone", "landscape", "desktop"] {
        let p = &seen[name];
        assert!(
            p["overflow"].as_i64().is_some_and(|o| o <= 0),
            "{name}: horizontal overflow {}",
            p["overflow"]
        );
        let serious: Vec<_> = p["axe"]
            .as_array()
            .expect("axe result")
            .iter()
            .filter(|v| matches!(v["impact"].as_str(), Some("serious" | "critical")))
            .collect();
        assert!(serious.is_empty(), "{name}: axe violations {serious:?}");
        assert!(
            Path::new(p["shot"].as_str().expect("screenshot path")).is_file(),
            "{name}: screenshot written"
        );
        println!(
            "{name}: first video frame {} ms, first telemetry {} ms after navigation; \
             touch targets {} (min {} px); axe (all impacts) {}",
            p["marks"]["video"],
            p["marks"]["telemetry"],
            p["targets"]["count"],
            p["targets"]["min"],
            p["axe"]
        );
    }
    for name in ["phone", "landscape"] {
        let t = &seen[name]["targets"];
        assert!(
            t["small"].as_array().is_some_and(Vec::is_empty),
            "{name}: touch targets under 44 px: {}",
            t["small"]
        );
    }
    assert_eq!(seen["selectStatus"], 200, "the first tap selects");
    assert!(
        seen["lockText"]
            .as_str()
            .is_some_and(|t| t.starts_with("LOCKED")),
        "the strip shows the lock: {}",
        seen["lockText"]
    );
    assert!(
        seen["sourceAfterReload"]
            .as_str()
            .is_some_and(|s| !s.is_empty() && s != "–"),
        "the target panel is restored after a reload"
    );
    let refused = &seen["refused"];
    assert_eq!(refused["text"], "ACTD FLYAWAY", "the refused text stays");
    assert!(
        refused["error"]
            .as_str()
            .is_some_and(|e| e.contains("FLYAWAY")),
        "the error names the token: {}",
        refused["error"]
    );
    assert_ne!(
        refused["colour"], "rgb(13, 17, 23)",
        "the error is not body text colour"
    );
    assert!(
        refused["colour"]
            .as_str()
            .is_some_and(|c| c == "rgb(179, 38, 30)" || c == "rgb(248, 81, 73)"),
        "the error is red: {}",
        refused["colour"]
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn phone_sticks_camera_and_route_against_the_simulator() {
    let _alone = ONE_AT_A_TIME.lock().await;
    let st = start_with(|_| {}).await;
    let mut page = Page::spawn(&st, "phone_flight.mjs", &[]);

    for _ in 0..3 {
        let v = page.step("camera").await;
        let want = u8::try_from(v["channel"].as_u64().expect("channel")).expect("u8");
        until_sim(&st, &format!("video channel {want}"), |s| {
            s.video_channel == want
        })
        .await;
        page.go().await;
    }

    page.step("holding").await;
    let fast = until_sim(&st, "forward at > 0.3 m/s", |s| forward_mps(s) > 0.3).await;
    println!(
        "stick forward: truth {:.2} m/s at t = {:.2} s",
        forward_mps(&fast),
        fast.time
    );
    let before_release = st.sim().time;
    page.go().await;
    page.step("released").await;
    let hover = until_sim(&st, "hover after the release", |s| s.ctrl_state == (4, 0)).await;
    let delay = hover.time - before_release;
    println!("stick released: hovering {delay:.3} s (simulated) after the release was asked");
    assert!(
        delay <= 0.5,
        "hovers within 0.5 s of simulated time after the release (took {delay:.3} s)"
    );
    page.go().await;

    let v = page.step("search").await;
    assert_eq!(v["sendStatus"], 202, "route accepted");
    let route = v["waypoints"].as_array().expect("waypoints").clone();
    assert_eq!(route.len(), 3, "three waypoints sent: {}", v["drafted"]);
    assert!(
        v["magentaAfter"].as_u64() > v["magentaBefore"].as_u64(),
        "the route is drawn on the map"
    );
    let wps: Vec<(f64, f64, f64)> = route
        .iter()
        .map(|w| {
            let f = |k: &str| w[k].as_f64().expect("number");
            (f("x"), f("y"), f("r"))
        })
        .collect();
    let mut passed = [false; 3];
    let poll = async {
        while !passed.iter().all(|p| *p) {
            let s = st.sim();
            for (i, (x, y, r)) in wps.iter().enumerate() {
                if (s.body.x - x).hypot(s.body.y - y) <= *r {
                    passed[i] = true;
                }
            }
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
    };
    let flown = tokio::time::timeout(Duration::from_secs(240), poll)
        .await
        .is_ok();
    assert!(
        flown,
        "search did not pass every waypoint: {passed:?} of {wps:?}"
    );
    page.go().await;
    let end = page.next().await;
    assert_eq!(end["done"], true);
    page.finish().await;
    st.stop().await;
}
