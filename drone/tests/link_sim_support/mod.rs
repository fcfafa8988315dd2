//! Shared helpers of the link/simulator tests: start a simulator on loopback
//! with OS-assigned ports, and wait on the simulated clock.

#![allow(dead_code)] // each test binary uses a subset

use opencv::core::{Mat, Vector};
pub mod raw;

use pursuit_drone::link::Link;
use pursuit_drone::protocol::navdata::Navdata;
use pursuit_drone::sim::{self, SimConfig, SimHandle};
use std::future::Future;
use std::net::{IpAddr, Ipv4Addr};
use std::sync::Arc;

/// Loopback only (COMMON.md: tests talk only to 127.0.0.x).
pub const LOOPBACK: IpAddr = IpAddr::V4(Ipv4Addr::LOCALHOST);

/// A simulator on 127.0.0.1 with OS-assigned ports.
pub async fn start_sim() -> SimHandle {
    sim::spawn(SimConfig::default())
        .await
        .expect("simulator starts")
}

/// Run `fut` but give up after `sim_s` simulated seconds.
pub async fn within<F: Future>(sim: &SimHandle, sim_s: f64, fut: F) -> F::Output {
    let deadline = sim.clock().now() + sim_s;
    tokio::select! {
        out = fut => out,
        _ = sim.clock().sleep_until(deadline) => panic!("timed out after {sim_s} simulated s"),
    }
}

/// Let `sim_s` simulated seconds pass.
pub async fn wait_sim(sim: &SimHandle, sim_s: f64) {
    let t = sim.clock().now() + sim_s;
    sim.clock().sleep_until(t).await;
}

/// Wait for a navdata packet satisfying `pred`, at most `sim_s` simulated seconds.
pub async fn wait_navdata(
    sim: &SimHandle,
    link: &Link,
    sim_s: f64,
    pred: impl Fn(&Navdata) -> bool,
) -> Arc<Navdata> {
    let mut rx = link.navdata();
    within(sim, sim_s, async {
        loop {
            if let Some(n) = rx.borrow_and_update().clone() {
                if pred(&n) {
                    return n;
                }
            }
            if rx.changed().await.is_err() {
                panic!("link closed");
            }
        }
    })
    .await
}

/// Major control state of a packet's demo block.
pub fn major(n: &Navdata) -> Option<u16> {
    n.demo().map(|d| d.ctrl_state.major)
}

/// A frame is blank when every channel is (nearly) constant.
pub fn is_blank(bgr: &Mat) -> bool {
    let mut mean = Vector::<f64>::new();
    let mut dev = Vector::<f64>::new();
    opencv::core::mean_std_dev(bgr, &mut mean, &mut dev, &opencv::core::no_array()).unwrap();
    dev.iter().all(|d| d < 4.0)
}
