//! The simulated clock (drone.md §3 "Clock"): real time by default, scaled by
//! `time_scale`, or stepped by hand in-process for tests. Every timer of the
//! simulator (physics, navdata rate, watchdogs, video frame times) reads this
//! clock, so results do not depend on machine speed.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio::sync::Notify;

/// How simulated time advances.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ClockMode {
    /// Simulated seconds = wall seconds × scale (scale > 0).
    Scaled(f64),
    /// Time only moves when [`SimClock::advance`] is called (in-process stepping).
    Manual,
}

/// Shared simulated clock; cheap to clone.
#[derive(Debug, Clone)]
pub struct SimClock {
    inner: Arc<Inner>,
}

#[derive(Debug)]
struct Inner {
    mode: ClockMode,
    start: Instant,
    manual_ns: AtomicU64,
    advanced: Notify,
}

impl SimClock {
    /// A clock starting at simulated time 0 now.
    pub fn new(mode: ClockMode) -> Self {
        let mode = match mode {
            ClockMode::Scaled(s) if !(s.is_finite() && s > 0.0) => ClockMode::Scaled(1.0),
            m => m,
        };
        SimClock {
            inner: Arc::new(Inner {
                mode,
                start: Instant::now(),
                manual_ns: AtomicU64::new(0),
                advanced: Notify::new(),
            }),
        }
    }

    /// The clock's mode.
    pub fn mode(&self) -> ClockMode {
        self.inner.mode
    }

    /// Simulated time since start, in seconds.
    pub fn now(&self) -> f64 {
        match self.inner.mode {
            ClockMode::Scaled(s) => self.inner.start.elapsed().as_secs_f64() * s,
            ClockMode::Manual => self.inner.manual_ns.load(Ordering::SeqCst) as f64 * 1e-9,
        }
    }

    /// Move a manual clock forward by `dt` simulated seconds (no effect on a
    /// scaled clock) and wake everything waiting on it.
    pub fn advance(&self, dt: f64) {
        if self.inner.mode == ClockMode::Manual && dt > 0.0 {
            self.inner
                .manual_ns
                .fetch_add((dt * 1e9) as u64, Ordering::SeqCst);
            self.inner.advanced.notify_waiters();
        }
    }

    /// Sleep until simulated time `t` (returns at once if it has passed).
    pub async fn sleep_until(&self, t: f64) {
        loop {
            let notified = self.inner.advanced.notified();
            let left = t - self.now();
            if left <= 0.0 {
                return;
            }
            match self.inner.mode {
                ClockMode::Scaled(s) => tokio::time::sleep(Duration::from_secs_f64(left / s)).await,
                ClockMode::Manual => notified.await,
            }
        }
    }

    /// Blocking variant of [`SimClock::sleep_until`] for the render thread;
    /// a manual clock is polled every millisecond of wall time.
    pub fn sleep_until_blocking(&self, t: f64) {
        loop {
            let left = t - self.now();
            if left <= 0.0 {
                return;
            }
            let wall = match self.inner.mode {
                ClockMode::Scaled(s) => left / s,
                ClockMode::Manual => 0.001,
            };
            std::thread::sleep(Duration::from_secs_f64(wall.min(0.05)));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn manual_clock_moves_only_when_advanced() {
        let c = SimClock::new(ClockMode::Manual);
        assert_eq!(c.now(), 0.0);
        c.advance(0.5);
        c.advance(0.25);
        assert!((c.now() - 0.75).abs() < 1e-9);
    }

    #[test]
    fn bad_scale_falls_back_to_real_time() {
        assert_eq!(
            SimClock::new(ClockMode::Scaled(-3.0)).mode(),
            ClockMode::Scaled(1.0)
        );
        assert_eq!(
            SimClock::new(ClockMode::Scaled(f64::NAN)).mode(),
            ClockMode::Scaled(1.0)
        );
    }

    #[tokio::test]
    async fn manual_sleep_wakes_on_advance() {
        let c = SimClock::new(ClockMode::Manual);
        let c2 = c.clone();
        let waiter = tokio::spawn(async move { c2.sleep_until(1.0).await });
        tokio::task::yield_now().await;
        c.advance(0.4);
        assert!(!waiter.is_finished());
        c.advance(0.7);
        tokio::time::timeout(Duration::from_secs(5), waiter)
            .await
            .unwrap()
            .unwrap();
    }
}
