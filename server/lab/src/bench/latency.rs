//! Frame-to-PCMD latency in the simulator (issue 9 "Benchmark": the latency from a frame's
//! arrival to the PCMD it causes): from the moment the link has a decoded frame to the moment
//! the PCMD datagram carrying that frame's order arrives at the simulator's AT port.
//!
//! [`AtRelay`] sits in front of the simulator's AT port on loopback: the link sends its AT
//! datagrams to the relay, which stamps each one on arrival and forwards it unchanged (same
//! bytes, same sequence numbers) to the simulator. A frame's order is recognised by its
//! values: only frames whose order is a PCMD *different from the previous frame's* are timed,
//! and the first datagram after the frame carrying exactly those values (AT floats are sent
//! bit-exact) is the one it caused. An order replaced by the next frame's before the link's
//! 30 ms command tick sent it is counted as `unsent`, not timed.
//! Wall-clock time: this is the loop's own speed plus the link's command period.

use std::net::{Ipv4Addr, SocketAddr};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use pursuit_drone::autopilot::Order;
use pursuit_drone::protocol::at::{parse_datagram, AtCommand};
use serde::Serialize;
use tokio::net::UdpSocket;
use tokio::sync::watch;

use super::StageRow;
use pursuit_server::pursuit::record::FrameRecord;

/// Largest AT datagram forwarded (the protocol limit is 1024 bytes).
const MAX_DATAGRAM: usize = 4096;
/// A datagram may still carry an order this long after the next order replaced it (one link
/// command period, drone.md §1.1).
const COMMAND_PERIOD: Duration = Duration::from_millis(30);

/// The first arrival of a new PCMD value at the simulator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PcmdArrival {
    /// When the datagram reached the relay.
    pub at: Instant,
    /// roll, pitch, gaz, yaw.
    pub values: [f32; 4],
}

/// A stamping UDP relay in front of the simulator's AT port (loopback only).
pub struct AtRelay {
    port: u16,
    arrivals: Arc<Mutex<Vec<PcmdArrival>>>,
    stop: watch::Sender<bool>,
    task: tokio::task::JoinHandle<()>,
}

impl AtRelay {
    /// Binds 127.0.0.1 (OS-assigned port) and forwards to `sim` (the simulator's AT address).
    pub async fn spawn(sim: SocketAddr) -> std::io::Result<Self> {
        let inbound = UdpSocket::bind((Ipv4Addr::LOCALHOST, 0)).await?;
        let outbound = UdpSocket::bind((Ipv4Addr::LOCALHOST, 0)).await?;
        let port = inbound.local_addr()?.port();
        let arrivals = Arc::new(Mutex::new(Vec::new()));
        let (stop, stop_rx) = watch::channel(false);
        let task = tokio::spawn(relay(inbound, outbound, sim, arrivals.clone(), stop_rx));
        Ok(Self {
            port,
            arrivals,
            stop,
            task,
        })
    }

    /// The port the link should send AT commands to.
    pub fn port(&self) -> u16 {
        self.port
    }

    /// Stops the relay and returns every PCMD arrival, in time order.
    pub async fn shutdown(self) -> Vec<PcmdArrival> {
        self.stop.send_replace(true);
        if let Err(e) = self.task.await {
            tracing::warn!("AT relay failed: {e}");
        }
        let mut guard = self.arrivals.lock().unwrap_or_else(|p| p.into_inner());
        std::mem::take(&mut *guard)
    }
}

async fn relay(
    inbound: UdpSocket,
    outbound: UdpSocket,
    sim: SocketAddr,
    arrivals: Arc<Mutex<Vec<PcmdArrival>>>,
    mut stop: watch::Receiver<bool>,
) {
    let mut buf = vec![0u8; MAX_DATAGRAM];
    let mut last: Option<[f32; 4]> = None;
    loop {
        let n = tokio::select! {
            _ = stop.wait_for(|s| *s) => return,
            r = inbound.recv_from(&mut buf) => match r {
                Ok((n, _)) => n,
                Err(_) => continue,
            },
        };
        let at = Instant::now();
        let _ = outbound.send_to(&buf[..n], sim).await;
        let values = pcmd_values(&buf[..n]);
        if values != last {
            if let Some(values) = values {
                let mut a = arrivals.lock().unwrap_or_else(|p| p.into_inner());
                a.push(PcmdArrival { at, values });
            }
            last = values;
        }
    }
}

/// The progressive PCMD of a datagram (`None`: hover or no PCMD).
fn pcmd_values(datagram: &[u8]) -> Option<[f32; 4]> {
    let cmds = parse_datagram(datagram).ok()?;
    cmds.iter().rev().find_map(|(_, c)| match *c {
        AtCommand::Pcmd {
            flag,
            roll,
            pitch,
            gaz,
            yaw,
        } if flag & AtCommand::PCMD_PROGRESSIVE != 0 => Some([roll, pitch, gaz, yaw]),
        _ => None,
    })
}

/// The PCMD values the link sends for an order (clamped like the link's commander).
fn order_values(order: &Order) -> Option<[f32; 4]> {
    match order {
        Order::Move(p) => Some([p.roll, p.pitch, p.gaz, p.yaw].map(|v| {
            if v.is_finite() {
                v.clamp(-1.0, 1.0)
            } else {
                0.0
            }
        })),
        _ => None,
    }
}

/// The latency JSON (`pursuit bench latency`, the mission JSON's `latency`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LatencyReport {
    /// Frames the loop processed.
    pub frames: usize,
    /// Frames whose new PCMD was timed.
    pub samples: usize,
    /// New PCMD orders replaced before the link sent them.
    pub unsent: usize,
    /// Percentiles of frame → PCMD at the simulator, ms.
    pub latency: StageRow,
}

/// Times every frame whose order is a new PCMD (see the module doc).
pub fn measure(records: &[FrameRecord], arrivals: &[PcmdArrival]) -> LatencyReport {
    let mut samples = Vec::new();
    let mut unsent = 0;
    let mut previous: Option<[f32; 4]> = None;
    for (i, r) in records.iter().enumerate() {
        let values = order_values(&r.order);
        let new = values.is_some() && values != previous;
        previous = values;
        let Some(values) = values.filter(|_| new) else {
            continue;
        };
        let until = records.get(i + 1).map(|n| n.ordered + COMMAND_PERIOD);
        let from = arrivals.partition_point(|a| a.at < r.received);
        let hit = arrivals[from..]
            .iter()
            .take_while(|a| until.is_none_or(|u| a.at <= u))
            .find(|a| a.values == values);
        match hit {
            Some(a) => samples.push((a.at - r.received).as_secs_f64() * 1000.0),
            None => unsent += 1,
        }
    }
    LatencyReport {
        frames: records.len(),
        samples: samples.len(),
        unsent,
        latency: StageRow::from_samples("frame_to_pcmd", &samples),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pursuit_drone::autopilot::Phase;
    use pursuit_drone::control::Pcmd;

    fn record(t0: Instant, ms: u64, order: Order) -> FrameRecord {
        let at = t0 + Duration::from_millis(ms);
        FrameRecord {
            frame_number: ms as u32,
            received: at,
            ordered: at + Duration::from_millis(2),
            t_ms: ms,
            order,
            tracked: None,
            locked_on: None,
            distance_m: None,
            phase: Phase::Pursuing,
        }
    }

    fn mv(yaw: f32) -> Order {
        Order::Move(Pcmd {
            roll: 0.0,
            pitch: -0.1,
            gaz: 0.0,
            yaw,
        })
    }

    fn arrival(t0: Instant, ms: u64, yaw: f32) -> PcmdArrival {
        PcmdArrival {
            at: t0 + Duration::from_millis(ms),
            values: [0.0, -0.1, 0.0, yaw],
        }
    }

    #[test]
    fn new_orders_are_matched_to_their_first_datagram() {
        let t0 = Instant::now();
        let records = [
            record(t0, 0, mv(0.1)),
            record(t0, 33, mv(0.1)), // same order: not timed
            record(t0, 66, Order::Hover),
            record(t0, 100, mv(0.2)),
            record(t0, 110, mv(0.3)), // replaced before any datagram carried it
            record(t0, 200, mv(0.4)),
        ];
        let arrivals = [
            arrival(t0, 12, 0.1),
            arrival(t0, 125, 0.2),
            arrival(t0, 150, 0.5),
            arrival(t0, 230, 0.4),
        ];
        let r = measure(&records, &arrivals);
        assert_eq!((r.frames, r.samples, r.unsent), (6, 3, 1));
        // 12, 25 and 30 ms.
        assert!((r.latency.p50_ms - 25.0).abs() < 1e-6, "{:?}", r.latency);
        assert!(r.latency.p99_ms <= 30.0 + 1e-6);
    }

    #[test]
    fn datagrams_are_read_for_progressive_pcmds_only() {
        let cmds = [
            AtCommand::Ref { bits: 1 << 9 },
            AtCommand::Pcmd {
                flag: 1,
                roll: 0.25,
                pitch: -0.5,
                gaz: 0.0,
                yaw: 1.0,
            },
        ];
        let text: String = cmds
            .iter()
            .enumerate()
            .map(|(i, c)| c.encode(i as u32 + 1))
            .collect();
        assert_eq!(pcmd_values(text.as_bytes()), Some([0.25, -0.5, 0.0, 1.0]));
        let hover = AtCommand::Pcmd {
            flag: 0,
            roll: 0.0,
            pitch: 0.0,
            gaz: 0.0,
            yaw: 0.0,
        };
        assert_eq!(pcmd_values(hover.encode(3).as_bytes()), None);
        assert_eq!(pcmd_values(b"garbage"), None);
    }
}
