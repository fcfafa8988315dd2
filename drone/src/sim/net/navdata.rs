//! UDP 5554: wake-ups in, navdata out from the same port (drone.md §1.2), with the
//! navdata faults of issue 4 item 8: a stall sends nothing (no sequence number is used),
//! a loss builds the packet and drops it (its sequence number becomes a gap, as a lost
//! datagram would), latency and jitter delay each packet on the simulated clock.

use crate::sim::shared::Shared;
use std::net::SocketAddr;
use std::sync::Arc;
use tokio::net::UdpSocket;

/// A wake-up is "any small datagram"; larger ones are counted and ignored.
const MAX_WAKEUP: usize = 64;

/// Serve navdata until shutdown: bootstrap/demo at ~15 Hz, full at ~200 Hz,
/// timed on the simulated clock.
pub async fn serve(socket: UdpSocket, shared: Arc<Shared>) {
    let socket = Arc::new(socket);
    let mut buf = [0u8; 2048];
    let stop = super::stopped(shared.shutdown.subscribe());
    tokio::pin!(stop);
    let mut next = shared.clock.now();
    loop {
        tokio::select! {
            _ = &mut stop => return,
            r = socket.recv_from(&mut buf) => {
                if let Ok((n, from)) = r {
                    wake(&shared, n, from);
                }
            }
            _ = shared.clock.sleep_until(next) => {
                send_packet(&socket, &shared).await;
                let now = shared.clock.now();
                next += shared.drone().mode.period_s();
                if next < now - 0.5 {
                    next = now; // far behind (machine stalled): don't burst
                }
            }
        }
    }
}

fn wake(shared: &Shared, len: usize, from: SocketAddr) {
    if len == 0 || len > MAX_WAKEUP {
        shared.drone().counters.bad_wakeups += 1;
        return;
    }
    shared.subscribers().wake(from, shared.clock.now());
}

async fn send_packet(socket: &Arc<UdpSocket>, shared: &Arc<Shared>) {
    let now = shared.clock.now();
    let targets = shared.subscribers().live(now);
    if targets.is_empty() {
        return;
    }
    let (packet, delay) = {
        let mut d = shared.drone();
        if d.faults.state().navdata_stall {
            return;
        }
        let packet = d.navdata_packet(now);
        if d.faults.drop_navdata() {
            d.counters.navdata_dropped += 1;
            return;
        }
        (packet, d.faults.navdata_delay_s())
    };
    if delay <= 0.0 {
        return deliver(socket, &packet, &targets).await;
    }
    let (socket, shared) = (socket.clone(), shared.clone());
    tokio::spawn(async move {
        shared.clock.sleep_until(now + delay).await;
        deliver(&socket, &packet, &targets).await;
    });
}

async fn deliver(socket: &UdpSocket, packet: &[u8], targets: &[SocketAddr]) {
    for to in targets {
        // A vanished client is not an error for the drone.
        let _ = socket.send_to(packet, to).await;
    }
}
