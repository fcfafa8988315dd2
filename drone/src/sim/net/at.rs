//! UDP 5556: AT commands from any source port of any client (drone.md §1.1), with the
//! AT faults of issue 4 item 8: a loss drops the datagram before the drone sees it
//! (counted), latency and jitter deliver it later on the simulated clock (jitter can
//! reorder datagrams, which the sequence rules then reject, as on a real link).

use crate::sim::shared::Shared;
use std::net::SocketAddr;
use std::sync::Arc;
use tokio::net::UdpSocket;

/// Receive buffer: larger than the 1024-byte limit so that over-long
/// datagrams are seen whole and rejected (drone.md §1.1).
const RECV_BUF: usize = 4096;

/// Serve AT commands until shutdown.
pub async fn serve(socket: UdpSocket, shared: Arc<Shared>) {
    let mut buf = vec![0u8; RECV_BUF];
    let stop = super::stopped(shared.shutdown.subscribe());
    tokio::pin!(stop);
    loop {
        let (n, from) = tokio::select! {
            _ = &mut stop => return,
            r = socket.recv_from(&mut buf) => match r {
                Ok(v) => v,
                Err(_) => continue, // e.g. ICMP errors reported on the socket
            },
        };
        let delay = {
            let mut d = shared.drone();
            if d.faults.drop_at() {
                d.counters.at_dropped += 1;
                continue;
            }
            d.faults.at_delay_s()
        };
        if delay <= 0.0 {
            handle(&shared, &buf[..n], from);
            continue;
        }
        let (datagram, shared) = (buf[..n].to_vec(), shared.clone());
        let due = shared.clock.now() + delay;
        tokio::spawn(async move {
            shared.clock.sleep_until(due).await;
            handle(&shared, &datagram, from);
        });
    }
}

/// The drone receives one datagram now.
fn handle(shared: &Shared, datagram: &[u8], from: SocketAddr) {
    let now = shared.clock.now();
    let effects = shared.drone().handle_at(datagram, now);
    shared.subscribers().touch(from.ip(), now);
    if effects.send_config_dump {
        let dump = shared.drone().settings.dump();
        super::control::publish(shared, dump);
    }
}
