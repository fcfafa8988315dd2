//! Link ↔ simulator over loopback with OS-assigned ports (issue 3, "Must
//! show"). Every wait is bounded in simulated time; assertions are on states,
//! counts and order, never on rates.

mod link_sim_support;

use link_sim_support::*;
use opencv::prelude::*;
use pursuit_drone::link::{Link, LinkCommand};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn takeoff_forward_hover_land() {
    let sim = start_sim().await;
    let link = Link::connect(link_config(&sim)).await.unwrap();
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
    let link = Link::connect(link_config(&sim)).await.unwrap();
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
        let link = Link::connect(link_config(&sim)).await.unwrap();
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
    let link = Link::connect(link_config(&sim)).await.unwrap();
    let mut rx = link.frames();
    let mut numbers = Vec::new();
    while numbers.len() < 60 {
        within(&sim, 20.0, rx.changed()).await.unwrap();
        let Some(frame) = rx.borrow_and_update().clone() else {
            continue;
        };
        assert_eq!((frame.bgr.cols(), frame.bgr.rows()), (640, 360));
        assert!(!is_blank(&frame.bgr), "frame {} is blank", frame.number);
        numbers.push(frame.number);
    }
    assert!(numbers.windows(2).all(|w| w[0] < w[1]), "{numbers:?}");
    let h = link.health();
    assert!(h.frames_decoded >= 60 && h.video_connected);
    assert_eq!(h.malformed, 0);
    link.shutdown().await;
    sim.shutdown().await;
}
