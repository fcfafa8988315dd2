//! The pursuit loop on the simulator over real loopback sockets (issue 9 "Arbitration",
//! "Failsafes in the simulator"): frames flow through the core (its counter advances), a key
//! press while the autopilot is armed disarms it.
//! Counts and order only; the timeouts are guards, never assertions.

use std::sync::Arc;
use std::time::Duration;

use pursuit_drone::command::{AutopilotMode, Command};
use pursuit_drone::link::Link;
use pursuit_drone::manual::Key;
use pursuit_drone::sim::{self, SimConfig, SimPorts};
use pursuit_server::pursuit::status::PursuitStatus;
use pursuit_server::pursuit::task::{PursuitTask, TaskConfig};
use pursuit_server::pursuit::{PursuitConfig, PursuitCore};
use tokio::sync::watch;

async fn wait_status(
    rx: &mut watch::Receiver<Arc<PursuitStatus>>,
    what: &str,
    f: impl Fn(&PursuitStatus) -> bool,
) -> Arc<PursuitStatus> {
    let seen = tokio::time::timeout(Duration::from_secs(90), rx.wait_for(|s| f(s)))
        .await
        .unwrap_or_else(|_| panic!("never saw: {what}"));
    seen.expect("the loop is running").clone()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn frames_flow_and_a_key_disarms_the_armed_autopilot() {
    let sim = sim::spawn(SimConfig {
        ports: SimPorts::ANY,
        ..SimConfig::default()
    })
    .await
    .expect("simulator");
    let link = Link::connect(sim.link_config()).await.expect("link");
    let core = PursuitCore::new(PursuitConfig::default()).expect("core");
    let (task, mut ch) = PursuitTask::spawn(link, core, TaskConfig::default(), 64);
    let first = wait_status(&mut ch.status, "3 frames", |s| s.frames >= 3).await;
    let later = wait_status(&mut ch.status, "more frames", |s| s.frames > first.frames).await;
    assert!(later.frames > first.frames);
    assert!(ch
        .video
        .borrow()
        .as_ref()
        .is_some_and(|j| j.starts_with(&[0xFF, 0xD8])));

    let arm = Command::Autopilot {
        armed: true,
        mode: Some(AutopilotMode::Sentry),
    };
    ch.commands.send(arm).await.expect("send");
    wait_status(&mut ch.status, "armed", |s| s.armed).await;
    let key = Command::Key {
        key: Key::W,
        down: true,
    };
    ch.commands.send(key).await.expect("send");
    wait_status(&mut ch.status, "disarmed by the key", |s| !s.armed).await;

    sim.shutdown().await;
    task.shutdown().await;
}
