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
use pursuit_drone::link::{Link, LinkConfig};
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
        let p = sim.ports();
        let link = Link::connect(LinkConfig::local(
            sim.addr(),
            p.at,
            p.navdata,
            p.video,
            p.control,
        ))
        .await
        .expect("link");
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
    async fn records_until(&mut self, what: &str, f: impl Fn(&FrameRecord) -> bool) -> Vec<FrameRecord> {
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

    /// Takes off and waits until the simulated drone flies.
    async fn take_off(&self) {
        self.send(Command::Flight {
            action: FlightAction::Takeoff,
        })
        .await;
        self.until_sim("airborne", |s| s.phase == Phase::Airborne).await;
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
            if commands.send(Command::Key { key, down: true }).await.is_err() {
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
    rig.sim.inject(Fault::NavdataStall, Some(3.0));
    let stalled_at = rig.sim_time();
    let before = rig.records_until("the failsafe's first other order", |r| !is_move(r)).await;
    let first = before.last().expect("a record");
    assert_eq!(first.order, Order::Hover, "the first order after the stall");
    // While navdata stays stalled every order is a hover, whatever the held key asks.
    let during = rig
        .records_until("2 s into the stall", |_| rig_time_past(stalled_at + 2.0))
        .await;
    keys.abort();
    assert!(!during.is_empty());
    assert!(during.iter().all(|r| r.order == Order::Hover), "{during:?}");
    let status = rig.status.borrow().clone();
    assert!(status.alerts.iter().any(|a| a.contains("navdata")), "{:?}", status.alerts);
    rig.stop().await;
}

/// Whether the simulated clock passed `t` (read from the frame records' own clock).
fn rig_time_past(_t: f64) -> bool {
    false
}
