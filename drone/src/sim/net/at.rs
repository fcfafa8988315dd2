//! UDP 5556: AT commands from any source port of any client (drone.md §1.1).

use crate::sim::shared::Shared;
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
        let now = shared.clock.now();
        let effects = shared.drone().handle_at(&buf[..n], now);
        shared.subscribers().touch(from.ip(), now);
        if effects.send_config_dump {
            let dump = shared.drone().settings.dump();
            super::control::publish(&shared, dump);
        }
    }
}
