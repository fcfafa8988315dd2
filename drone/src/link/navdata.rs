//! Navdata reception (drone.md §1.2, §2): wake the drone up, parse every
//! datagram, publish the latest packet, feed the command state machine.

use super::Inner;
use crate::protocol::navdata::{self, Navdata};
use std::net::SocketAddr;
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio::net::UdpSocket;

/// The wake-up datagram real clients send (drone.md §1.2).
const WAKE_UP: [u8; 4] = [1, 0, 0, 0];
/// A packet numbered at or below the last one is stale, unless navdata was
/// silent this long (the drone rebooted and restarted at 1).
const RESTART_AFTER: Duration = Duration::from_secs(2);

/// Receive navdata until shutdown.
pub async fn run(socket: UdpSocket, drone: SocketAddr, inner: Arc<Inner>) {
    let rewake = Duration::from_millis(inner.cfg.navdata_rewake_ms.max(10));
    let mut buf = vec![0u8; 65536];
    let stop = super::stopped(&inner);
    tokio::pin!(stop);
    let _ = socket.send_to(&WAKE_UP, drone).await;
    loop {
        tokio::select! {
            _ = &mut stop => return,
            r = tokio::time::timeout(rewake, socket.recv_from(&mut buf)) => match r {
                Err(_) => { let _ = socket.send_to(&WAKE_UP, drone).await; }
                Ok(Ok((n, from))) if from.ip() == drone.ip() => accept(&inner, &buf[..n]),
                Ok(_) => {} // a datagram from elsewhere, or a socket error: ignore
            },
        }
    }
}

fn accept(inner: &Inner, datagram: &[u8]) {
    inner.taps.navdata(datagram);
    let packet = match navdata::parse(datagram) {
        Ok(p) => p,
        Err(_) => return inner.stats.malformed(),
    };
    let now = Instant::now();
    if is_stale(inner, &packet, now) {
        return;
    }
    inner.stats.navdata(packet.sequence, now);
    inner.commander().on_state(packet.state);
    inner.navdata.send_replace(Some(Arc::new(packet)));
}

fn is_stale(inner: &Inner, packet: &Navdata, now: Instant) -> bool {
    let recent = inner
        .stats
        .navdata_time()
        .is_some_and(|t| now.duration_since(t) < RESTART_AFTER);
    recent
        && inner
            .stats
            .last_sequence()
            .is_some_and(|last| packet.sequence <= last)
}
