//! UDP 5554: wake-ups in, navdata out from the same port (drone.md §1.2).

use crate::sim::shared::Shared;
use std::sync::Arc;
use tokio::net::UdpSocket;

/// A wake-up is "any small datagram"; larger ones are counted and ignored.
const MAX_WAKEUP: usize = 64;

/// Serve navdata until shutdown: bootstrap/demo at ~15 Hz, full at ~200 Hz,
/// timed on the simulated clock.
pub async fn serve(socket: UdpSocket, shared: Arc<Shared>) {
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

fn wake(shared: &Shared, len: usize, from: std::net::SocketAddr) {
    if len == 0 || len > MAX_WAKEUP {
        shared.drone().counters.bad_wakeups += 1;
        return;
    }
    shared.subscribers().wake(from, shared.clock.now());
}

async fn send_packet(socket: &UdpSocket, shared: &Shared) {
    let now = shared.clock.now();
    let targets = shared.subscribers().live(now);
    if targets.is_empty() {
        return;
    }
    let packet = shared.drone().navdata_packet(now);
    for to in targets {
        // A vanished client is not an error for the drone.
        let _ = socket.send_to(&packet, to).await;
    }
}
