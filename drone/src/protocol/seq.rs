//! Drone-side AT sequence-number rules (drone.md §1.1) as a small state machine:
//! act only on a number greater than the last accepted one; 1 resets the
//! counter; after a silence (2 s) the counter resets; a fresh session accepts
//! anything, 0 included (one real client starts at 0).
//!
//! Time is passed in by the caller as a [`Duration`] on any monotonic clock,
//! so the simulator can drive it with its simulated clock.
//!
//! ```
//! use std::time::Duration;
//! use pursuit_drone::protocol::at::SequenceGate;
//! let mut gate = SequenceGate::default();
//! let t = Duration::from_millis;
//! assert!(gate.accept(0, t(0)));      // fresh session accepts 0
//! assert!(gate.accept(5, t(30)));
//! assert!(!gate.accept(5, t(60)));    // not greater
//! assert!(gate.accept(1, t(90)));     // 1 resets
//! assert!(gate.accept(2, t(5000)));   // after silence anything goes
//! ```

use std::time::Duration;

use serde::{Deserialize, Serialize};

/// Tunables of the sequence rules.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SequenceConfig {
    /// Silence after which the counter resets, ms (drone.md §1.1: 2 s).
    pub reset_after_ms: u64,
}

impl Default for SequenceConfig {
    fn default() -> Self {
        SequenceConfig {
            reset_after_ms: 2000,
        }
    }
}

/// The drone's view of the client's sequence numbers.
#[derive(Debug, Clone, Default)]
pub struct SequenceGate {
    config: SequenceConfig,
    /// Last accepted number; `None` = fresh session.
    last: Option<u32>,
    /// When any command (accepted or not) last arrived.
    last_seen: Option<Duration>,
}

impl SequenceGate {
    /// A fresh gate with the given tunables.
    pub fn new(config: SequenceConfig) -> Self {
        SequenceGate {
            config,
            last: None,
            last_seen: None,
        }
    }

    /// Whether the drone acts on a command numbered `seq` arriving at `now`.
    /// Call once per command, in datagram order.
    pub fn accept(&mut self, seq: u32, now: Duration) -> bool {
        let silent = self.last_seen.is_some_and(|seen| {
            now.saturating_sub(seen) > Duration::from_millis(self.config.reset_after_ms)
        });
        if silent {
            self.last = None;
        }
        self.last_seen = Some(now);
        let ok = match self.last {
            None => true,
            Some(_) if seq == 1 => true,
            Some(last) => seq > last,
        };
        if ok {
            self.last = Some(seq);
        }
        ok
    }

    /// The last accepted number (`None` = fresh session).
    pub fn last_accepted(&self) -> Option<u32> {
        self.last
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ms(v: u64) -> Duration {
        Duration::from_millis(v)
    }

    #[test]
    fn only_greater_numbers_pass() {
        let mut g = SequenceGate::default();
        assert!(g.accept(10, ms(0)));
        assert!(!g.accept(10, ms(1)));
        assert!(!g.accept(9, ms(2)));
        assert!(g.accept(11, ms(3)));
        assert_eq!(g.last_accepted(), Some(11));
    }

    #[test]
    fn one_resets_the_counter() {
        let mut g = SequenceGate::default();
        assert!(g.accept(500, ms(0)));
        assert!(g.accept(1, ms(1)));
        assert!(g.accept(2, ms(2)));
    }

    #[test]
    fn fresh_session_accepts_zero_but_not_twice() {
        let mut g = SequenceGate::default();
        assert!(g.accept(0, ms(0)));
        assert!(!g.accept(0, ms(30)));
        assert!(g.accept(1, ms(60)));
    }

    #[test]
    fn silence_resets_but_rejected_commands_keep_it_alive() {
        let mut g = SequenceGate::default();
        assert!(g.accept(100, ms(0)));
        assert!(!g.accept(50, ms(1500)));
        assert!(!g.accept(60, ms(3000))); // 1.5 s since the last command: no reset
        assert!(g.accept(60, ms(5001))); // > 2 s of silence
        assert!(!g.accept(59, ms(5002)));
    }

    #[test]
    fn exactly_two_seconds_is_not_silence() {
        let mut g = SequenceGate::default();
        assert!(g.accept(100, ms(0)));
        assert!(!g.accept(50, ms(2000)));
    }
}
