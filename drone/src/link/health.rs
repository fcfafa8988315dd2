//! Link health (drone.md §2: navdata age, video age, packet loss, fps) and the
//! counters behind it, updated lock-free or under short locks by the tasks.

use serde::Serialize;
use std::collections::VecDeque;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Window over which the video frame rate is measured.
const FPS_WINDOW: Duration = Duration::from_secs(1);

/// A snapshot of the link's health (INTERFACES.md).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct LinkHealth {
    /// Time since the last valid navdata packet, ms (`None` = never).
    pub navdata_age_ms: Option<u64>,
    /// Time since the last decoded video frame, ms (`None` = never).
    pub video_age_ms: Option<u64>,
    /// Decoded frames per second over the last second.
    pub video_fps: f64,
    /// Navdata packets missing from the sequence numbers seen, %.
    pub navdata_loss_pct: f64,
    /// Navdata packets received and accepted.
    pub navdata_received: u64,
    /// Frames decoded.
    pub frames_decoded: u64,
    /// Frames not shown (before an IDR, decode errors, decoder too slow).
    pub frames_dropped: u64,
    /// Malformed input counted and dropped: navdata datagrams, PaVE garbage.
    pub malformed: u64,
    /// Video reconnections after the first connection.
    pub video_reconnects: u64,
    /// Whether the video TCP connection is up.
    pub video_connected: bool,
    /// Video is stalled: frames came before, but none for longer than the link's video
    /// timeout (`video_timeout_ms`, drone.md §1.3: 1 s), the limit after which it
    /// reconnects.
    pub video_stalled: bool,
    /// Stalls seen: times a connection that had given frames went silent for the video
    /// timeout.
    pub video_stalls: u64,
}

/// Loss bookkeeping from navdata sequence numbers.
#[derive(Debug, Default)]
struct Loss {
    first: Option<u32>,
    last: u32,
    received: u64,
}

/// Counters shared by the link's tasks.
#[derive(Debug, Default)]
pub struct Stats {
    navdata_at: Mutex<Option<Instant>>,
    video_at: Mutex<VecDeque<Instant>>,
    loss: Mutex<Loss>,
    /// Frames decoded.
    pub frames_decoded: AtomicU64,
    /// Frames dropped.
    pub frames_dropped: AtomicU64,
    /// Malformed input.
    pub malformed: AtomicU64,
    /// Video reconnects.
    pub video_reconnects: AtomicU64,
    /// 1 while the video connection is up.
    pub video_connected: AtomicU64,
    /// Video stalls.
    pub video_stalls: AtomicU64,
}

impl Stats {
    /// A navdata packet with `sequence` was accepted at `now`.
    pub fn navdata(&self, sequence: u32, now: Instant) {
        *lock(&self.navdata_at) = Some(now);
        let mut l = lock(&self.loss);
        if l.first.is_none() || sequence < l.last {
            *l = Loss {
                first: Some(sequence),
                last: sequence,
                received: 0,
            };
        }
        l.last = sequence;
        l.received += 1;
    }

    /// Last sequence number accepted.
    pub fn last_sequence(&self) -> Option<u32> {
        let l = lock(&self.loss);
        l.first.map(|_| l.last)
    }

    /// When the last navdata came.
    pub fn navdata_time(&self) -> Option<Instant> {
        *lock(&self.navdata_at)
    }

    /// A frame was decoded at `now`.
    pub fn frame(&self, now: Instant) {
        self.frames_decoded.fetch_add(1, Ordering::Relaxed);
        let mut q = lock(&self.video_at);
        q.push_back(now);
        while q
            .front()
            .is_some_and(|t| now.duration_since(*t) > FPS_WINDOW)
        {
            q.pop_front();
        }
    }

    /// Count one malformed input.
    pub fn malformed(&self) {
        self.malformed.fetch_add(1, Ordering::Relaxed);
    }

    /// The health snapshot at `now`; video older than `video_stale` is a stall.
    pub fn health(&self, now: Instant, video_stale: Duration) -> LinkHealth {
        let age =
            |t: Option<Instant>| t.map(|t| now.saturating_duration_since(t).as_millis() as u64);
        let (video_age_ms, video_fps) = {
            let q = lock(&self.video_at);
            let recent = q
                .iter()
                .filter(|t| now.saturating_duration_since(**t) <= FPS_WINDOW)
                .count();
            (
                age(q.back().copied()),
                recent as f64 / FPS_WINDOW.as_secs_f64(),
            )
        };
        let (navdata_loss_pct, navdata_received) = {
            let l = lock(&self.loss);
            let expected = l.first.map_or(0, |f| u64::from(l.last.wrapping_sub(f)) + 1);
            let loss = if expected == 0 {
                0.0
            } else {
                100.0 * (1.0 - l.received as f64 / expected as f64).max(0.0)
            };
            (loss, l.received)
        };
        LinkHealth {
            navdata_age_ms: age(self.navdata_time()),
            video_age_ms,
            video_fps,
            navdata_loss_pct,
            navdata_received,
            frames_decoded: self.frames_decoded.load(Ordering::Relaxed),
            frames_dropped: self.frames_dropped.load(Ordering::Relaxed),
            malformed: self.malformed.load(Ordering::Relaxed),
            video_reconnects: self.video_reconnects.load(Ordering::Relaxed),
            video_connected: self.video_connected.load(Ordering::Relaxed) == 1,
            video_stalled: video_age_ms.is_some_and(|a| u128::from(a) > video_stale.as_millis()),
            video_stalls: self.video_stalls.load(Ordering::Relaxed),
        }
    }
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn loss_from_sequence_gaps() {
        let s = Stats::default();
        let t = Instant::now();
        for seq in [10, 11, 13, 14, 19] {
            s.navdata(seq, t);
        }
        let h = s.health(t, Duration::from_secs(1));
        assert_eq!(h.navdata_received, 5);
        assert!((h.navdata_loss_pct - 50.0).abs() < 1e-9);
        assert_eq!(h.navdata_age_ms, Some(0));
        assert_eq!(h.video_age_ms, None);
    }

    #[test]
    fn fps_counts_the_last_second() {
        let s = Stats::default();
        let t = Instant::now();
        for i in 0..45 {
            s.frame(t + Duration::from_millis(i * 33));
        }
        let end = t + Duration::from_millis(44 * 33);
        let h = s.health(end, Duration::from_secs(1));
        assert!((29.0..=32.0).contains(&h.video_fps), "{}", h.video_fps);
        assert_eq!(h.frames_decoded, 45);
        assert!(!h.video_stalled);
        let later = s.health(end + Duration::from_millis(1001), Duration::from_secs(1));
        assert!(later.video_stalled && later.video_fps == 0.0);
    }
}
