//! The running simulator's ground truth, faults and clock (issue 4 items 5, 8 and 4),
//! over real sockets on loopback. Everything is judged by counts, sequence numbers and
//! frame numbers on the simulated clock, never by rates.

mod link_sim_support;

use link_sim_support::raw::*;
use link_sim_support::*;
use pursuit_drone::link::Link;
use pursuit_drone::protocol::at::AtCommand;
use pursuit_drone::protocol::pave::{Deframer, PaveFrame};
use pursuit_drone::sim::{self, ClockMode, Fault, SimConfig, SimHandle};
use std::time::{Duration, Instant};
use tokio::io::AsyncReadExt;
use tokio::net::TcpStream;

async fn sim_at_scale(time_scale: f64) -> SimHandle {
    sim::spawn(SimConfig {
        time_scale,
        ..SimConfig::default()
    })
    .await
    .expect("simulator starts")
}

/// A raw video client: PaVE frames as they arrive on TCP 5555.
struct VideoClient {
    stream: TcpStream,
    deframer: Deframer,
}

impl VideoClient {
    async fn connect(sim: &SimHandle) -> VideoClient {
        VideoClient {
            stream: TcpStream::connect((sim.addr(), sim.ports().video))
                .await
                .unwrap(),
            deframer: Deframer::default(),
        }
    }

    async fn frame(&mut self) -> PaveFrame {
        let mut buf = vec![0u8; 64 * 1024];
        loop {
            if let Some(f) = self.deframer.next_frame() {
                return f.expect("clean PaVE stream");
            }
            let n = self.stream.read(&mut buf).await.unwrap();
            assert!(n > 0, "video closed");
            self.deframer.push(&buf[..n]);
        }
    }
}

#[tokio::test]
async fn truth_is_keyed_by_the_frame_number_and_streams_in_order() {
    let sim = start_sim().await;
    let mut stream = sim.truth_stream();
    let mut video = VideoClient::connect(&sim).await;
    let body = sim.snapshot().body; // landed: the pose every frame is rendered from
    let mut last = 0;
    for _ in 0..12 {
        let f = within(&sim, 10.0, video.frame()).await;
        let n = f.header.frame_number;
        let rec = sim.truth_for(n).expect("truth published before the frame");
        assert_eq!(rec.frame_number, n);
        assert_eq!((rec.time_s * 1000.0) as u32, f.header.timestamp_ms);
        assert_eq!(rec.truth.t_s, rec.time_s);
        let pose = rec.truth.drone;
        assert_eq!((pose.x, pose.y, pose.z), (body.x, body.y, body.z));
        assert_eq!(rec.truth.people.len(), sim.scenario().people.len());
        assert!(n > last);
        last = n;
    }
    let mut streamed = Vec::new();
    while let Ok(r) = stream.try_recv() {
        streamed.push(r.frame_number);
    }
    assert!(streamed.len() >= 12 && streamed.windows(2).all(|w| w[1] == w[0] + 1));
    assert!(sim.truth_for(last + 10_000).is_none());
    assert!(sim.target_photo().is_some());
    sim.shutdown().await;
}

#[tokio::test]
async fn thirty_percent_navdata_loss_leaves_seventy_percent_by_sequence_gaps() {
    let sim = sim_at_scale(4.0).await;
    sim.inject(Fault::NavdataLoss { pct: 30.0 }, None).unwrap();
    let mut c = RawClient::new(&sim).await;
    c.drive_until(&sim, &[config("general:navdata_demo", "FALSE")], |p| {
        !p.state.navdata_demo() && !p.state.navdata_bootstrap()
    })
    .await;
    let (mut first, mut last, mut received) = (None, 0u32, 0u32);
    while last.wrapping_sub(first.unwrap_or(last)) < 2400 {
        let p = within(&sim, 30.0, c.navdata()).await;
        if p.options.len() != 28 {
            continue; // full mode only
        }
        first.get_or_insert(p.sequence);
        last = p.sequence;
        received += 1;
        if received % 100 == 0 {
            c.send(&[AtCommand::Comwdg]).await; // keeps the subscription alive
        }
    }
    let expected = last - first.unwrap() + 1;
    let share = f64::from(received) / f64::from(expected);
    assert!((0.67..=0.73).contains(&share), "{received}/{expected}");
    assert!(sim.snapshot().counters.navdata_dropped >= u64::from(expected - received));
    sim.shutdown().await;
}

#[tokio::test]
async fn navdata_stall_sends_nothing_then_resumes_with_the_next_sequence() {
    let sim = start_sim().await;
    let c = RawClient::new(&sim).await;
    within(&sim, 5.0, c.navdata()).await;
    sim.inject(Fault::NavdataStall, Some(1.0)).unwrap();
    let before = sim.snapshot().navdata_sequence;
    wait_sim(&sim, 0.5).await;
    assert!(sim.snapshot().navdata_sequence <= before + 1); // at most one in flight
    let resumed = within(&sim, 5.0, async {
        loop {
            let p = c.navdata().await;
            if p.sequence > before + 1 {
                return p;
            }
        }
    })
    .await;
    assert!(
        resumed.sequence <= before + 3,
        "no burst of back-dated packets"
    );
    let log = sim.fault_log();
    assert!(log.iter().any(|e| e.fault == "navdata_stall" && e.started));
    assert!(log.iter().any(|e| e.fault == "navdata_stall" && !e.started));
    sim.shutdown().await;
}

#[tokio::test]
async fn two_second_video_stall_is_reported_by_the_link_and_recovers() {
    let sim = start_sim().await;
    let link = Link::connect(sim.link_config()).await.unwrap();
    let mut frames = link.frames();
    let before = within(&sim, 20.0, async {
        loop {
            frames.changed().await.unwrap();
            if let Some(f) = frames.borrow_and_update().clone() {
                if f.number >= 3 {
                    return f.number;
                }
            }
        }
    })
    .await;
    sim.inject(Fault::VideoStall, Some(2.0)).unwrap();
    within(&sim, 5.0, async {
        while !link.health().video_stalled {
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    })
    .await;
    let after = within(&sim, 15.0, async {
        loop {
            frames.changed().await.unwrap();
            if let Some(f) = frames.borrow_and_update().clone() {
                if f.number > before + 1 {
                    return f.number;
                }
            }
        }
    })
    .await;
    assert!(after > before);
    let h = link.health();
    assert!(!h.video_stalled && h.video_stalls >= 1, "{h:?}");
    let ends: Vec<_> = sim
        .fault_log()
        .into_iter()
        .filter(|e| e.fault == "video_stall")
        .map(|e| e.started)
        .collect();
    assert_eq!(ends, [true, false]);
    link.shutdown().await;
    sim.shutdown().await;
}

#[tokio::test]
async fn at_loss_drops_datagrams_before_the_drone_sees_them() {
    let sim = start_sim().await;
    sim.inject(Fault::AtLoss { pct: 50.0 }, None).unwrap();
    let mut c = RawClient::new(&sim).await;
    for _ in 0..200 {
        c.send(&[AtCommand::Comwdg]).await;
    }
    within(&sim, 10.0, async {
        loop {
            let k = sim.snapshot().counters;
            if k.accepted + k.at_dropped + k.out_of_sequence >= 200 {
                return;
            }
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
    })
    .await;
    let k = sim.snapshot().counters;
    assert_eq!(k.accepted + k.at_dropped, 200, "{k:?}");
    assert!((70..=130).contains(&k.at_dropped), "{k:?}");
    sim.clear_faults();
    c.send(&[AtCommand::Comwdg]).await;
    within(&sim, 5.0, async {
        while sim.snapshot().counters.accepted == k.accepted {
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
    })
    .await;
    assert_eq!(sim.snapshot().counters.at_dropped, k.at_dropped);
    sim.shutdown().await;
}

#[tokio::test]
async fn battery_fault_shows_in_navdata() {
    let sim = start_sim().await;
    let mut c = RawClient::new(&sim).await;
    c.drive_until(&sim, &[config("general:navdata_demo", "TRUE")], |p| {
        p.demo().is_some_and(|d| d.battery_pct > 90)
    })
    .await;
    sim.inject(Fault::Battery { pct: 15.0 }, None).unwrap();
    let low = c
        .drive_until(&sim, &[AtCommand::Comwdg], |p| {
            p.demo().is_some_and(|d| d.battery_pct <= 15)
        })
        .await;
    assert!(low.demo().unwrap().battery_pct >= 14);
    assert!(low.state.battery_low());
    assert!(sim.inject(Fault::Battery { pct: 150.0 }, None).is_err());
    assert!(sim.snapshot().battery_pct <= 15.0);
    sim.shutdown().await;
}

#[tokio::test]
async fn time_scale_of_config_and_scenario_multiply() {
    let dir = std::env::temp_dir().join(format!("sim_runtime_scale_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("half.toml");
    std::fs::write(&file, "name = \"half\"\ntime_scale = 0.5\n").unwrap();
    let started = Instant::now();
    let sim = sim::spawn(SimConfig {
        time_scale: 4.0,
        scenario: Some(file),
        ..SimConfig::default()
    })
    .await
    .unwrap();
    assert_eq!(sim.clock().mode(), ClockMode::Scaled(2.0));
    // Bracketed: the clock started after `started` and is read before `elapsed()`.
    let now = sim.clock().now();
    assert!(now <= 2.0 * started.elapsed().as_secs_f64());
    sim.shutdown().await;
    let _ = std::fs::remove_dir_all(dir);
}
