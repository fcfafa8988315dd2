//! A minimal AR.Drone client on raw sockets (drone.md §1 to the letter), shared by the
//! raw-protocol and fault tests.

use super::{within, LOOPBACK};
use pursuit_drone::protocol::at::AtCommand;
use pursuit_drone::protocol::navdata::{self, Navdata};
use pursuit_drone::sim::SimHandle;
use std::net::SocketAddr;
use tokio::net::UdpSocket;

/// A minimal AR.Drone client on raw sockets.
pub struct RawClient {
    pub at: UdpSocket,
    pub nav: UdpSocket,
    pub sim_at: SocketAddr,
    seq: u32,
}

impl RawClient {
    pub async fn new(sim: &SimHandle) -> RawClient {
        let at = UdpSocket::bind((LOOPBACK, 0)).await.unwrap();
        let nav = UdpSocket::bind((LOOPBACK, 0)).await.unwrap();
        nav.send_to(&[1, 0, 0, 0], (sim.addr(), sim.ports().navdata))
            .await
            .unwrap();
        RawClient {
            at,
            nav,
            sim_at: SocketAddr::new(sim.addr(), sim.ports().at),
            seq: 0,
        }
    }

    pub async fn send(&mut self, cmds: &[AtCommand]) {
        let mut text = String::new();
        for c in cmds {
            self.seq += 1;
            text.push_str(&c.encode(self.seq));
        }
        self.at.send_to(text.as_bytes(), self.sim_at).await.unwrap();
    }

    pub async fn navdata(&self) -> Navdata {
        let mut buf = vec![0u8; 4096];
        loop {
            let (n, _) = self.nav.recv_from(&mut buf).await.unwrap();
            if let Ok(p) = navdata::parse(&buf[..n]) {
                return p;
            }
        }
    }

    /// Keep sending `cmds` every ~30 ms until a packet satisfies `pred`.
    pub async fn drive_until(
        &mut self,
        sim: &SimHandle,
        cmds: &[AtCommand],
        pred: impl Fn(&Navdata) -> bool,
    ) -> Navdata {
        within(sim, 15.0, async {
            loop {
                self.send(cmds).await;
                let p = tokio::time::timeout(std::time::Duration::from_millis(30), self.navdata())
                    .await;
                if let Ok(p) = p {
                    if pred(&p) {
                        return p;
                    }
                }
            }
        })
        .await
    }
}

/// `AT*CONFIG` of one key.
pub fn config(key: &str, value: &str) -> AtCommand {
    AtCommand::Config {
        key: key.into(),
        value: value.into(),
    }
}

/// `AT*REF` take-off.
pub const TAKEOFF: AtCommand = AtCommand::Ref {
    bits: AtCommand::REF_TAKEOFF,
};
