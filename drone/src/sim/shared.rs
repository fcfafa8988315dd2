//! State shared by the simulator's tasks and its render thread. Locks are
//! `std::sync::Mutex`es held only for short, non-async sections.

use super::clock::SimClock;
use super::drone::SimDrone;
use super::truth::TruthLog;
use std::net::{IpAddr, SocketAddr};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use tokio::sync::{broadcast, watch};

/// Navdata subscribers are forgotten after this long (simulated s) without a
/// wake-up or an AT command from their address.
const SUBSCRIBER_TTL_S: f64 = 10.0;
/// At most this many navdata destinations (one per client IP).
const MAX_SUBSCRIBERS: usize = 8;
/// Encoded frames a video client may be behind (≈ 2 s at 30 fps, room for a latency
/// fault) before it skips to the next IDR.
const VIDEO_QUEUE: usize = 64;

/// One encoded video frame as it goes on the wire (PaVE header + payload).
#[derive(Debug)]
pub struct VideoPacket {
    /// Header and payload bytes.
    pub bytes: Vec<u8>,
    /// Whether the frame is an IDR (a new client starts at one).
    pub is_idr: bool,
    /// Simulated time it may go on the wire (render time + latency fault; never
    /// earlier than the previous frame's, so TCP order holds).
    pub due_s: f64,
}

/// Where navdata goes: the last address that woke the drone, per client IP.
#[derive(Debug, Default)]
pub struct Subscribers {
    list: Vec<(SocketAddr, f64)>,
}

impl Subscribers {
    /// A wake-up from `addr` at `now`: add it, or move that IP to this port
    /// (a repeated wake-up resets nothing else, drone.md §1.2).
    pub fn wake(&mut self, addr: SocketAddr, now: f64) {
        if let Some(entry) = self.list.iter_mut().find(|(a, _)| a.ip() == addr.ip()) {
            *entry = (addr, now);
            return;
        }
        if self.list.len() >= MAX_SUBSCRIBERS {
            self.list.remove(0);
        }
        self.list.push((addr, now));
    }

    /// Any traffic from `ip` keeps its subscription alive.
    pub fn touch(&mut self, ip: IpAddr, now: f64) {
        for entry in self.list.iter_mut().filter(|(a, _)| a.ip() == ip) {
            entry.1 = now;
        }
    }

    /// Live destinations at `now` (expired ones are dropped).
    pub fn live(&mut self, now: f64) -> Vec<SocketAddr> {
        self.list.retain(|(_, seen)| now - seen <= SUBSCRIBER_TTL_S);
        self.list.iter().map(|(a, _)| *a).collect()
    }
}

/// Everything the tasks share.
pub struct Shared {
    /// The simulated clock.
    pub clock: SimClock,
    drone: Mutex<SimDrone>,
    subscribers: Mutex<Subscribers>,
    /// Config dumps to send on TCP 5559.
    pub dumps: broadcast::Sender<Arc<Vec<u8>>>,
    pending_dump: Mutex<Option<Arc<Vec<u8>>>>,
    /// Encoded video frames.
    pub video: broadcast::Sender<Arc<VideoPacket>>,
    /// Ground truth of the frames sent.
    pub truth: TruthLog,
    /// A new video client wants an IDR.
    pub idr_request: AtomicBool,
    /// Set once at shutdown.
    pub stop: AtomicBool,
    /// Shutdown signal for the async tasks.
    pub shutdown: watch::Sender<bool>,
}

impl Shared {
    /// Shared state around a freshly booted drone.
    pub fn new(clock: SimClock, drone: SimDrone) -> Arc<Self> {
        Arc::new(Shared {
            clock,
            drone: Mutex::new(drone),
            subscribers: Mutex::new(Subscribers::default()),
            dumps: broadcast::channel(4).0,
            pending_dump: Mutex::new(None),
            video: broadcast::channel(VIDEO_QUEUE).0,
            truth: TruthLog::default(),
            idr_request: AtomicBool::new(true),
            stop: AtomicBool::new(false),
            shutdown: watch::channel(false).0,
        })
    }

    /// The drone, advanced to the current simulated time.
    pub fn drone(&self) -> MutexGuard<'_, SimDrone> {
        let mut d = self.drone.lock().unwrap_or_else(|p| p.into_inner());
        d.advance(self.clock.now());
        d
    }

    /// The navdata subscribers.
    pub fn subscribers(&self) -> MutexGuard<'_, Subscribers> {
        self.subscribers.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// A config dump waiting for the next control client.
    pub fn pending_dump(&self) -> MutexGuard<'_, Option<Arc<Vec<u8>>>> {
        self.pending_dump.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Whether shutdown has begun.
    pub fn stopping(&self) -> bool {
        self.stop.load(Ordering::SeqCst)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn addr(s: &str) -> SocketAddr {
        s.parse().unwrap()
    }

    #[test]
    fn same_ip_moves_port_and_silent_ones_expire() {
        let mut s = Subscribers::default();
        s.wake(addr("127.0.0.1:4000"), 0.0);
        s.wake(addr("127.0.0.2:4000"), 0.0);
        s.wake(addr("127.0.0.1:5000"), 1.0);
        assert_eq!(
            s.live(1.0),
            vec![addr("127.0.0.1:5000"), addr("127.0.0.2:4000")]
        );
        s.touch("127.0.0.2".parse().unwrap(), 9.0);
        assert_eq!(s.live(12.0), vec![addr("127.0.0.2:4000")]);
    }
}
