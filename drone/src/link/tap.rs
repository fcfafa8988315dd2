//! Optional taps on the wire (gcs.md §4 blackbox): every navdata datagram received, every
//! AT datagram sent and every PaVE frame received, with the moment it was seen. A tap is a
//! `broadcast`: without subscribers nothing is copied, and a slow subscriber skips (it is
//! told how many it lagged), so a tap never changes or delays the link.

use crate::protocol::pave::PaveFrame;
use std::sync::Arc;
use std::time::Instant;
use tokio::sync::broadcast;

/// Datagrams a subscriber may fall behind before it skips.
const BACKLOG: usize = 256;

/// Raw bytes seen on the wire at `at`.
#[derive(Debug, Clone)]
pub struct Tapped {
    /// When the link received or sent them.
    pub at: Instant,
    /// The datagram.
    pub bytes: Arc<[u8]>,
}

/// A PaVE frame as received, before decoding.
#[derive(Debug, Clone)]
pub struct TappedFrame {
    /// When the de-framer produced it.
    pub at: Instant,
    /// The frame (header and H.264 payload as on the wire).
    pub frame: Arc<PaveFrame>,
}

/// The three taps.
pub(super) struct Taps {
    navdata: broadcast::Sender<Tapped>,
    at: broadcast::Sender<Tapped>,
    video: broadcast::Sender<TappedFrame>,
}

impl Default for Taps {
    fn default() -> Self {
        Self {
            navdata: broadcast::channel(BACKLOG).0,
            at: broadcast::channel(BACKLOG).0,
            video: broadcast::channel(BACKLOG).0,
        }
    }
}

/// Subscriptions to the taps ([`super::Link::taps`]).
pub struct TapReceivers {
    /// Navdata datagrams received.
    pub navdata: broadcast::Receiver<Tapped>,
    /// AT datagrams sent.
    pub at: broadcast::Receiver<Tapped>,
    /// PaVE frames received.
    pub video: broadcast::Receiver<TappedFrame>,
}

impl Taps {
    pub(super) fn subscribe(&self) -> TapReceivers {
        TapReceivers {
            navdata: self.navdata.subscribe(),
            at: self.at.subscribe(),
            video: self.video.subscribe(),
        }
    }

    pub(super) fn navdata(&self, bytes: &[u8]) {
        send_bytes(&self.navdata, bytes);
    }

    pub(super) fn at(&self, bytes: &[u8]) {
        send_bytes(&self.at, bytes);
    }

    pub(super) fn video(&self, frame: &PaveFrame) {
        if self.video.receiver_count() > 0 {
            let frame = Arc::new(frame.clone());
            let _ = self.video.send(TappedFrame {
                at: Instant::now(),
                frame,
            });
        }
    }
}

fn send_bytes(tx: &broadcast::Sender<Tapped>, bytes: &[u8]) {
    if tx.receiver_count() > 0 {
        let _ = tx.send(Tapped {
            at: Instant::now(),
            bytes: Arc::from(bytes),
        });
    }
}
