//! Link ↔ simulator over loopback with OS-assigned ports (issue 3, "Must
//! show"). Every wait is bounded in simulated time; assertions are on states,
//! counts and order, never on rates.

mod link_sim_support;

use link_sim_support::*;
use opencv::core::{Mat, Rect, Size};
use opencv::prelude::*;
use pursuit_drone::link::{Frame, Link, LinkCommand};
use pursuit_drone::sim::render::Renderer;
use pursuit_drone::sim::world::Scenario;
use pursuit_drone::sim::TruthRecord;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn takeoff_forward_hover_land() {
    let sim = start_sim().await;
    let link = Link::connect(sim.link_config()).await.unwrap();
    let nav = wait_navdata(&sim, &link, 10.0, |n| {
        n.demo().is_some() && n.state.navdata_demo()
    })
    .await;
    assert!(!nav.state.navdata_bootstrap());
    link.send(LinkCommand::Takeoff);
    let nav = wait_navdata(&sim, &link, 10.0, |n| major(n) == Some(4)).await;
    let alt = nav.demo().unwrap().altitude_mm;
    assert!((800..=1200).contains(&alt), "hover altitude {alt} mm");
    assert!(nav.state.flying());

    let x0 = sim.snapshot().body.x;
    link.send(LinkCommand::Move {
        roll: 0.0,
        pitch: -0.5,
        gaz: 0.0,
        yaw: 0.0,
    });
    let nav = wait_navdata(&sim, &link, 10.0, |n| {
        n.demo().is_some_and(|d| d.vx > 300.0)
    })
    .await;
    assert_eq!(major(&nav), Some(3));
    assert!(nav.demo().unwrap().vy.abs() < 100.0);
    wait_sim(&sim, 1.0).await;
    let moved = sim.snapshot().body.x - x0;
    assert!(moved > 0.3, "moved {moved} m north");

    link.send(LinkCommand::Hover);
    wait_navdata(&sim, &link, 10.0, |n| major(n) == Some(4)).await;
    link.send(LinkCommand::Land);
    let nav = wait_navdata(&sim, &link, 15.0, |n| major(n) == Some(2)).await;
    assert!(!nav.state.flying());
    assert_eq!(nav.demo().unwrap().altitude_mm, 0);
    link.shutdown().await;
    sim.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn emergency_toggles_on_and_off() {
    let sim = start_sim().await;
    let link = Link::connect(sim.link_config()).await.unwrap();
    link.send(LinkCommand::Takeoff);
    wait_navdata(&sim, &link, 10.0, |n| major(n) == Some(4)).await;
    link.send(LinkCommand::Emergency);
    wait_navdata(&sim, &link, 5.0, |n| n.state.emergency()).await;
    let nav = wait_navdata(&sim, &link, 5.0, |n| major(n) == Some(2)).await;
    assert!(nav.state.emergency() && !nav.state.flying());
    link.send(LinkCommand::Emergency);
    let nav = wait_navdata(&sim, &link, 5.0, |n| !n.state.emergency()).await;
    assert_eq!(major(&nav), Some(2), "still landed after the reset");
    link.shutdown().await;
    sim.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn navdata_sequence_strictly_increases_across_link_reconnects() {
    let sim = start_sim().await;
    let mut all = Vec::new();
    for _ in 0..3 {
        let link = Link::connect(sim.link_config()).await.unwrap();
        let mut rx = link.navdata();
        while all.len() % 10 != 0 || all.is_empty() || rx.borrow().is_none() {
            within(&sim, 10.0, rx.changed()).await.unwrap();
            if let Some(n) = rx.borrow_and_update().as_ref() {
                all.push(n.sequence);
            }
        }
        link.shutdown().await;
    }
    assert!(all.len() >= 30);
    assert!(all.windows(2).all(|w| w[0] < w[1]), "{all:?}");
    sim.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sixty_decoded_frames_of_the_scene() {
    let sim = start_sim().await;
    let link = Link::connect(sim.link_config()).await.unwrap();
    let mut rx = link.frames();
    let mut frames = Vec::new();
    while frames.len() < 60 {
        within(&sim, 20.0, rx.changed()).await.unwrap();
        let Some(frame) = rx.borrow_and_update().clone() else {
            continue;
        };
        assert_eq!((frame.bgr.cols(), frame.bgr.rows()), (640, 360));
        assert!(!is_blank(&frame.bgr), "frame {} is blank", frame.number);
        let truth = sim.truth_for(frame.number).expect("truth of a sent frame");
        frames.push((frame, truth));
    }
    let numbers: Vec<u32> = frames.iter().map(|(f, _)| f.number).collect();
    assert!(numbers.windows(2).all(|w| w[0] < w[1]), "{numbers:?}");
    let h = link.health();
    assert!(h.frames_decoded >= 60 && h.video_connected);
    assert_eq!(h.malformed, 0);
    link.shutdown().await;
    sim.shutdown().await;
    person_where_the_truth_says(&frames);
}

/// The default scene has its target walking in view: in the decoded frames the pixels
/// inside the target's true visible box are the person the renderer drew there (the
/// renderer is a pure function of scenario, time and pose, so the frame is rendered
/// again from the truth record and compared), and they stand out from the same box
/// shifted sideways by its width.
fn person_where_the_truth_says(frames: &[(std::sync::Arc<Frame>, std::sync::Arc<TruthRecord>)]) {
    let mut renderer = Renderer::new(&Scenario::default_scene(), None).unwrap();
    let mut checked = 0;
    for (frame, rec) in frames {
        let Some(target) = rec.truth.target() else {
            continue;
        };
        let Some([x, y, w, h]) = target.visible_box.filter(|b| b[2] * b[3] >= 200.0) else {
            continue;
        };
        let rect = Rect::new(x as i32, y as i32, w as i32, h as i32);
        let rendered = renderer
            .render(rec.time_s, &rec.truth.drone, 0)
            .unwrap()
            .clone();
        let same = mean_abs_diff(&frame.bgr, &rendered, rect, rect);
        let shift = if x > 320.0 { -rect.width } else { rect.width };
        let beside = Rect {
            x: rect.x + shift,
            ..rect
        };
        let moved = mean_abs_diff(&frame.bgr, &rendered, rect, beside);
        assert!(
            same < 12.0 && moved > 2.0 * same,
            "frame {}: decoded vs rendered in the target box {same:.1}, vs beside it {moved:.1}",
            frame.number
        );
        checked += 1;
    }
    assert!(
        checked >= 50,
        "target visible in only {checked} of 60 frames"
    );
}

/// Mean absolute difference per channel value between `a` in `ra` and `b` in `rb`
/// (both clipped to the frame, compared over their common size).
fn mean_abs_diff(a: &Mat, b: &Mat, ra: Rect, rb: Rect) -> f64 {
    let clip = |r: Rect| {
        let (x0, y0) = (r.x.max(0), r.y.max(0));
        let (x1, y1) = (
            (r.x + r.width).min(a.cols()),
            (r.y + r.height).min(a.rows()),
        );
        Rect::new(x0, y0, (x1 - x0).max(1), (y1 - y0).max(1))
    };
    let (ra, rb) = (clip(ra), clip(rb));
    let side = Size::new(ra.width.min(rb.width), ra.height.min(rb.height));
    let ra = Rect::from_point_size(ra.tl(), side);
    let rb = Rect::from_point_size(rb.tl(), side);
    let mut diff = Mat::default();
    opencv::core::absdiff(
        &Mat::roi(a, ra).unwrap(),
        &Mat::roi(b, rb).unwrap(),
        &mut diff,
    )
    .unwrap();
    let m = opencv::core::mean(&diff, &opencv::core::no_array()).unwrap();
    (m[0] + m[1] + m[2]) / 3.0
}
