//! Failsafes and arbitration through the whole loop against the in-process simulator over
//! real loopback sockets (issue 9 "Failsafes in the simulator", "Arbitration"; drone.md
//! §4.7): a navdata stall makes the next order a hover; low battery flies home and lands;
//! the geofence holds; land-now beats a take-off sent with it.
//!
//! What the simulator received is read from its true state (`SimHandle::snapshot`), what the
//! loop decided from its per-frame records. The simulated clock runs at half speed and the
//! loop on the same clock; guards are timeouts, never assertions.

use std::sync::Arc;
use std::time::Duration;

use pursuit_drone::autopilot::Order;
use pursuit_drone::command::{Command, FlightAction};
use pursuit_drone::link::Link;
use pursuit_drone::manual::Key;
use pursuit_drone::sim::flight::Phase;
use pursuit_drone::sim::world::scenario::Fault;
use pursuit_drone::sim::{self, SimConfig, SimHandle, SimPorts, SimSnapshot};
use pursuit_server::pursuit::record::FrameRecord;
use pursuit_server::pursuit::status::PursuitStatus;
use pursuit_server::pursuit::task::{PursuitTask, TaskConfig};
use pursuit_server::pursuit::{PursuitConfig, PursuitCore};
use tokio::sync::{mpsc, watch};

const SCALE: f64 = 0.5;
/// Wall-time guard of every wait.
const GUARD: Duration = Duration::from_secs(60);

struct Rig {
    sim: SimHandle,
    task: PursuitTask,
    commands: mpsc::Sender<Command>,
    status: watch::Receiver<Arc<PursuitStatus>>,
    records: mpsc::UnboundedReceiver<FrameRecord>,
}

impl Rig {
    async fn start() -> Rig {
        let sim = sim::spawn(SimConfig {
            ports: SimPorts::ANY,
            time_scale: SCALE,
            ..SimConfig::default()
        })
        .await
        .expect("simulator");
        let link = Link::connect(sim.link_config()).await.expect("link");
        let core = PursuitCore::new(PursuitConfig::default()).expect("core");
        let cfg = TaskConfig {
            time_scale: SCALE,
            ..TaskConfig::default()
        };
        let (tx, records) = mpsc::unbounded_channel();
        let (task, ch) = PursuitTask::spawn_recorded(link, core, cfg, 64, Some(tx));
        Rig {
            sim,
            task,
            commands: ch.commands,
            status: ch.status,
            records,
        }
    }

    async fn send(&self, cmd: Command) {
        self.commands.send(cmd).await.expect("loop running");
    }

    /// Polls the simulator's true state until `f` holds.
    async fn until_sim(&self, what: &str, f: impl Fn(&SimSnapshot) -> bool) -> SimSnapshot {
        let poll = async {
            loop {
                let s = self.sim.snapshot();
                if f(&s) {
                    return s;
                }
                tokio::time::sleep(Duration::from_millis(20)).await;
            }
        };
        tokio::time::timeout(GUARD, poll)
            .await
            .unwrap_or_else(|_| panic!("simulator never reached: {what}"))
    }

    /// Frame records until `f` holds for one (that one included).
    async fn records_until(
        &mut self,
        what: &str,
        f: impl Fn(&FrameRecord) -> bool,
    ) -> Vec<FrameRecord> {
        let mut out = Vec::new();
        let collect = async {
            while let Some(r) = self.records.recv().await {
                let done = f(&r);
                out.push(r);
                if done {
                    return;
                }
            }
            panic!("the loop stopped");
        };
        tokio::time::timeout(GUARD, collect)
            .await
            .unwrap_or_else(|_| panic!("never saw a frame with: {what}"));
        out
    }

    /// Takes off and waits until the simulated drone flies. The pilot refuses a take-off
    /// without fresh navdata (drone.md §4.7), so it is repeated until the drone climbs.
    async fn take_off(&self) {
        let climbing = |s: &SimSnapshot| matches!(s.phase, Phase::TakingOff | Phase::Airborne);
        let attempt = async {
            while !climbing(&self.sim.snapshot()) {
                self.send(Command::Flight {
                    action: FlightAction::Takeoff,
                })
                .await;
                tokio::time::sleep(Duration::from_millis(500)).await;
            }
        };
        tokio::time::timeout(GUARD, attempt)
            .await
            .expect("the drone never took off");
        self.until_sim("airborne", |s| s.phase == Phase::Airborne)
            .await;
    }

    /// The simulated time now, s.
    fn sim_time(&self) -> f64 {
        self.sim.clock().now()
    }

    async fn stop(self) {
        self.sim.shutdown().await;
        self.task.shutdown().await;
    }
}

fn is_move(r: &FrameRecord) -> bool {
    matches!(r.order, Order::Move(_))
}

/// Holds `key` down (refreshed faster than the 500 ms dead-man) until dropped.
fn hold(commands: mpsc::Sender<Command>, key: Key) -> tokio::task::JoinHandle<()> {
    tokio::spawn(async move {
        loop {
            if commands
                .send(Command::Key { key, down: true })
                .await
                .is_err()
            {
                return;
            }
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
    })
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_navdata_stall_makes_the_next_order_a_hover() {
    let mut rig = Rig::start().await;
    rig.take_off().await;
    let keys = hold(rig.commands.clone(), Key::W);
    rig.records_until("a move order", is_move).await;
    rig.sim
        .inject(Fault::NavdataStall, Some(3.0))
        .expect("valid fault");
    let before = rig
        .records_until("the first order that is not the key's move", |r| {
            !is_move(r)
        })
        .await;
    let first = before.last().expect("a record").clone();
    assert_eq!(first.order, Order::Hover, "the first order after the stall");
    // While navdata stays stalled every order is a hover, whatever the held key asks.
    let during = rig
        .records_until("2 s of the stall", |r| r.t_ms >= first.t_ms + 2000)
        .await;
    assert!(during.len() > 3, "{} frames", during.len());
    assert!(
        during.iter().all(|r| r.order == Order::Hover),
        "{:?}",
        during.iter().map(|r| r.order).collect::<Vec<_>>()
    );
    let status = rig.status.borrow().clone();
    assert!(
        status.alerts.iter().any(|a| a.contains("navdata")),
        "{:?}",
        status.alerts
    );
    // Navdata back: the held key moves the drone again.
    rig.records_until("a move after the stall", is_move).await;
    keys.abort();
    rig.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn low_battery_flies_home_and_lands() {
    let mut rig = Rig::start().await;
    rig.take_off().await;
    rig.send(Command::Goto { x: 2.0, y: 0.0 }).await;
    rig.until_sim("2 m north", |s| s.body.x > 1.6).await;
    rig.sim
        .inject(Fault::Battery { pct: 14.0 }, None)
        .expect("valid fault");
    let home = rig
        .records_until("the landing order", |r| r.order == Order::Land)
        .await;
    // Flying home first (moves), then land.
    assert!(home.iter().any(is_move), "no move home before landing");
    let landed = rig.until_sim("landed", |s| s.phase == Phase::Landed).await;
    let off = (landed.body.x.powi(2) + landed.body.y.powi(2)).sqrt();
    assert!(off < 1.0, "landed {off:.2} m from home");
    rig.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_goto_outside_the_fence_stops_at_the_fence() {
    let mut rig = Rig::start().await;
    rig.take_off().await;
    let fence = PursuitConfig::default()
        .flight
        .failsafe
        .fence_half_side_m
        .expect("the default fence");
    rig.send(Command::Goto {
        x: fence + 4.0,
        y: 0.0,
    })
    .await;
    let t0 = rig.sim_time();
    let mut furthest: f64 = 0.0;
    let mut fenced = false;
    // Fly for 12 simulated seconds: long enough to reach the fence at the 0.75 m/s cap.
    while rig.sim_time() < t0 + 12.0 {
        let records = rig.records_until("a frame", |_| true).await;
        fenced |= rig
            .status
            .borrow()
            .alerts
            .iter()
            .any(|a| a.contains("geofence"));
        furthest = furthest.max(rig.sim.snapshot().body.x);
        assert!(!records.is_empty());
    }
    assert!(fenced, "the geofence never acted");
    assert!(
        furthest > fence - 2.0,
        "never approached the fence: {furthest:.2} m"
    );
    assert!(
        furthest <= fence + 0.3,
        "crossed the fence: {furthest:.2} m"
    );
    rig.stop().await;
}

// Single-threaded runtime: the loop's forwarder cannot run between the three `try_send`s,
// so they reach the loop as one batch (the loop itself runs on its own OS thread).
#[tokio::test(flavor = "current_thread")]
async fn land_now_beats_a_take_off_sent_with_it() {
    let mut rig = Rig::start().await;
    rig.take_off().await;
    let keys = hold(rig.commands.clone(), Key::W);
    rig.records_until("a move order", is_move).await;
    keys.abort();
    // One batch: a key, land now, take off — the loop drains them in one tick.
    for cmd in [
        Command::Key {
            key: Key::D,
            down: true,
        },
        Command::Flight {
            action: FlightAction::LandNow,
        },
        Command::Flight {
            action: FlightAction::Takeoff,
        },
    ] {
        rig.commands.try_send(cmd).expect("queue has room");
    }
    let after = rig
        .records_until("a land order", |r| r.order == Order::Land)
        .await;
    assert!(
        after.iter().all(|r| r.order != Order::Takeoff),
        "{:?}",
        after.iter().map(|r| r.order).collect::<Vec<_>>()
    );
    let landed = rig.until_sim("landed", |s| s.phase == Phase::Landed).await;
    // And it stays down: nothing re-takes off in the next 2 simulated seconds.
    let t = landed.time;
    let later = rig
        .records_until("2 s later", |r| {
            r.t_ms >= after.last().map_or(0, |l| l.t_ms) + 2000
        })
        .await;
    assert!(later.iter().all(|r| r.order != Order::Takeoff));
    let snap = rig.sim.snapshot();
    assert!(snap.time >= t);
    assert_eq!(snap.phase, Phase::Landed);
    rig.stop().await;
}
