//! Ground truth of the running simulator (issue 4 item 5, evaluation.md `--truth-port`):
//! one [`TruthRecord`] per video frame sent, keyed by its PaVE `frame_number`, kept in a
//! bounded ring for look-ups ([`super::SimHandle::truth_for`]) and broadcast to
//! subscribers ([`super::SimHandle::truth_stream`]). A record is published before its
//! frame goes on the wire, so whoever receives frame N can already look its truth up.

use super::world::FrameTruth;
use serde::Serialize;
use std::collections::VecDeque;
use std::sync::{Arc, Mutex};
use tokio::sync::broadcast;

/// Frames remembered for `TruthLog::get`: 20 s of video at 30 fps (brief: "~600").
pub const TRUTH_RING: usize = 600;
/// Records a slow stream subscriber may fall behind before it skips (≈ 8 s of video).
const STREAM_CAPACITY: usize = 256;

/// The truth of one frame as it was rendered and sent.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TruthRecord {
    /// PaVE frame number of the frame.
    pub frame_number: u32,
    /// Simulated time the frame was rendered at, s.
    pub time_s: f64,
    /// People boxes, visible fractions and 3D poses of drone and people, for exactly the
    /// time and camera pose the frame was rendered with.
    pub truth: FrameTruth,
}

/// Ring and broadcast of truth records.
#[derive(Debug)]
pub struct TruthLog {
    ring: Mutex<VecDeque<Arc<TruthRecord>>>,
    tx: broadcast::Sender<Arc<TruthRecord>>,
}

impl Default for TruthLog {
    fn default() -> Self {
        TruthLog {
            ring: Mutex::new(VecDeque::with_capacity(TRUTH_RING)),
            tx: broadcast::channel(STREAM_CAPACITY).0,
        }
    }
}

impl TruthLog {
    /// Remember and broadcast one record.
    pub fn publish(&self, record: TruthRecord) {
        let record = Arc::new(record);
        {
            let mut ring = self.ring.lock().unwrap_or_else(|p| p.into_inner());
            if ring.len() >= TRUTH_RING {
                ring.pop_front();
            }
            ring.push_back(record.clone());
        }
        let _ = self.tx.send(record); // no subscriber is fine
    }

    /// The record of frame `frame_number`, if it is among the last [`TRUTH_RING`].
    pub fn get(&self, frame_number: u32) -> Option<Arc<TruthRecord>> {
        let ring = self.ring.lock().unwrap_or_else(|p| p.into_inner());
        ring.iter()
            .rev()
            .find(|r| r.frame_number == frame_number)
            .cloned()
    }

    /// A receiver of every record published from now on.
    pub fn subscribe(&self) -> broadcast::Receiver<Arc<TruthRecord>> {
        self.tx.subscribe()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::world::CameraPose;

    fn record(n: u32) -> TruthRecord {
        TruthRecord {
            frame_number: n,
            time_s: f64::from(n) / 30.0,
            truth: FrameTruth {
                t_s: f64::from(n) / 30.0,
                width: 640,
                height: 360,
                drone: CameraPose::default(),
                people: Vec::new(),
            },
        }
    }

    #[test]
    fn ring_keeps_the_last_frames_and_stream_sees_new_ones() {
        let log = TruthLog::default();
        let mut rx = log.subscribe();
        for n in 1..=(TRUTH_RING as u32 + 10) {
            log.publish(record(n));
        }
        assert!(log.get(10).is_none());
        assert_eq!(log.get(11).unwrap().frame_number, 11);
        assert_eq!(
            log.get(TRUTH_RING as u32 + 10).unwrap().time_s,
            (TRUTH_RING as f64 + 10.0) / 30.0
        );
        assert!(log.get(100_000).is_none());
        // The stream lagged (capacity 256): it reports the gap, then continues in order.
        assert!(matches!(
            rx.try_recv(),
            Err(broadcast::error::TryRecvError::Lagged(_))
        ));
        let a = rx.try_recv().unwrap().frame_number;
        assert_eq!(rx.try_recv().unwrap().frame_number, a + 1);
    }
}
