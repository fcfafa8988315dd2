//! Faults applied by the running simulator (issue 4 item 8, drone.md §3 "faults"): the
//! scenario's `[faults]` script (baseline + timed events) plus faults injected at run time
//! through [`super::SimHandle::inject`], evaluated on the simulated clock.
//!
//! Who applies what: the physics step reads wind, battery drain and battery-level events
//! ([`super::drone::SimDrone::advance`]); the navdata task drops, stalls and delays
//! packets; the AT task drops and delays datagrams; the video thread stalls and delays
//! frames. Every random decision comes from a seeded ChaCha stream per channel, so a run is
//! reproducible packet by packet. Each change of a fault is logged (tracing `info`, with
//! the simulated time) when it starts and when it ends, and kept in [`FaultControl::log`].

use super::world::scenario::{Fault, FaultEvent, FaultState, Faults};
use super::SimError;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

/// At most this many entries are kept in the fault log (the oldest are forgotten).
const LOG_CAPACITY: usize = 1000;

/// One line of the fault log: a fault started or ended at a simulated time.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FaultLogEntry {
    /// Simulated time, s.
    pub time_s: f64,
    /// Which quantity (`navdata_loss`, `at_loss`, `latency`, `video_stall`,
    /// `navdata_stall`, `wind`, `battery_drain`, `battery`).
    pub fault: &'static str,
    /// Started (true) or ended (false). A battery level set is a start only.
    pub started: bool,
    /// The value in force (started) or the value that ended.
    pub value: String,
}

/// The three independent random streams (one per channel, so the decisions of one do
/// not depend on how the tasks of the others interleave).
#[derive(Debug)]
struct Streams {
    navdata: ChaCha8Rng,
    at: ChaCha8Rng,
    video: ChaCha8Rng,
}

/// Scripted and injected faults, and the state they give at the latest update.
#[derive(Debug)]
pub struct FaultControl {
    script: Faults,
    injected: Vec<FaultEvent>,
    state: FaultState,
    last_t: Option<f64>,
    log: Vec<FaultLogEntry>,
    rng: Streams,
}

impl Default for FaultControl {
    fn default() -> Self {
        FaultControl::new(Faults::default(), 0)
    }
}

impl FaultControl {
    /// A controller for the scenario's `script`, random streams seeded from `seed`.
    pub fn new(script: Faults, seed: u64) -> Self {
        let stream = |n: u64| {
            let mut r = ChaCha8Rng::seed_from_u64(seed);
            r.set_stream(n);
            r
        };
        FaultControl {
            script,
            injected: Vec::new(),
            state: FaultState::default(),
            last_t: None,
            log: Vec::new(),
            rng: Streams {
                navdata: stream(1),
                at: stream(2),
                video: stream(3),
            },
        }
    }

    /// The fault state at the latest update.
    pub fn state(&self) -> &FaultState {
        &self.state
    }

    /// Everything logged so far (oldest first, at most the last 1000 entries).
    pub fn log(&self) -> &[FaultLogEntry] {
        &self.log
    }

    /// Start `fault` at simulated time `now`, for `duration_s` (`None` = until cleared).
    /// Returns the battery level to set at once for a `battery` fault. Invalid values are
    /// a [`SimError::Config`] naming the field, and change nothing.
    pub fn inject(
        &mut self,
        fault: Fault,
        now: f64,
        duration_s: Option<f64>,
    ) -> Result<Option<f64>, SimError> {
        if let Some(d) = duration_s.filter(|d| !(d.is_finite() && *d > 0.0)) {
            return Err(SimError::Config(format!(
                "fault duration must be a positive number of seconds, got {d}"
            )));
        }
        let event = FaultEvent {
            start_s: now.max(0.0),
            end_s: duration_s.map(|d| now.max(0.0) + d),
            fault,
        };
        let check = Faults {
            events: vec![event.clone()],
            ..Faults::default()
        };
        check
            .validate()
            .map_err(|e| SimError::Config(e.to_string()))?;
        self.injected.push(event);
        let set = match fault {
            Fault::Battery { pct } => {
                self.record(now, "battery", true, format!("set to {pct}%"));
                Some(pct)
            }
            _ => None,
        };
        self.update(now);
        Ok(set)
    }

    /// Clear every fault injected at run time (the scenario's script keeps running).
    pub fn clear(&mut self, now: f64) {
        self.injected.clear();
        self.update(now);
    }

    /// Evaluate the faults at simulated time `t` (never earlier than the last update),
    /// log what started or ended, and return the battery level a scripted `battery`
    /// event sets in (last update, `t`], if any.
    pub fn update(&mut self, t: f64) -> Option<f64> {
        let t = self.last_t.map_or(t, |p| t.max(p));
        let prev = self.last_t.replace(t);
        self.injected.retain(|e| e.end_s.is_none_or(|end| end > t));
        let mut next = self.script.at(t);
        for e in &self.injected {
            next.apply(e, t);
        }
        if next != self.state {
            let (old, new) = (describe(&self.state), describe(&next));
            for ((name, was), (_, now)) in old.into_iter().zip(new) {
                match (was, now) {
                    (w, n) if w == n => {}
                    (_, Some(v)) => self.record(t, name, true, v),
                    (Some(v), None) => self.record(t, name, false, v),
                    (None, None) => {}
                }
            }
            self.state = next;
        }
        let fired = self.script.events.iter().rev().find_map(|e| match e.fault {
            Fault::Battery { pct } if prev.is_none_or(|p| p < e.start_s) && e.start_s <= t => {
                Some(pct)
            }
            _ => None,
        });
        if let Some(pct) = fired {
            self.record(t, "battery", true, format!("set to {pct}%"));
        }
        fired
    }

    fn record(&mut self, time_s: f64, fault: &'static str, started: bool, value: String) {
        let what = if started { "started" } else { "ended" };
        tracing::info!(sim_time_s = time_s, fault, %value, "simulator fault {what}");
        if self.log.len() >= LOG_CAPACITY {
            self.log.remove(0);
        }
        self.log.push(FaultLogEntry {
            time_s,
            fault,
            started,
            value,
        });
    }

    /// Whether to drop the next navdata packet (seeded, `navdata_loss_pct`).
    pub fn drop_navdata(&mut self) -> bool {
        chance(&mut self.rng.navdata, self.state.navdata_loss_pct)
    }

    /// Whether to drop the AT datagram just received (seeded, `at_loss_pct`).
    pub fn drop_at(&mut self) -> bool {
        chance(&mut self.rng.at, self.state.at_loss_pct)
    }

    /// Added one-way delay of the next navdata packet, s.
    pub fn navdata_delay_s(&mut self) -> f64 {
        delay(&mut self.rng.navdata, &self.state)
    }

    /// Added one-way delay of the AT datagram just received, s.
    pub fn at_delay_s(&mut self) -> f64 {
        delay(&mut self.rng.at, &self.state)
    }

    /// Added one-way delay of the next video frame, s.
    pub fn video_delay_s(&mut self) -> f64 {
        delay(&mut self.rng.video, &self.state)
    }
}

/// True with probability `pct` %.
fn chance(rng: &mut ChaCha8Rng, pct: f64) -> bool {
    pct > 0.0 && rng.gen_bool((pct / 100.0).clamp(0.0, 1.0))
}

/// Latency ± uniform jitter, never negative (ms in the state, s out).
fn delay(rng: &mut ChaCha8Rng, s: &FaultState) -> f64 {
    let jitter = if s.jitter_ms > 0.0 {
        rng.gen_range(-s.jitter_ms..=s.jitter_ms)
    } else {
        0.0
    };
    ((s.latency_ms + jitter) / 1000.0).max(0.0)
}

/// Each loggable quantity of a state: its name and, when active, its value.
fn describe(s: &FaultState) -> [(&'static str, Option<String>); 7] {
    let pct = |v: f64| (v > 0.0).then(|| format!("{v}%"));
    let flag = |on: bool| on.then(|| "on".to_string());
    [
        ("navdata_loss", pct(s.navdata_loss_pct)),
        ("at_loss", pct(s.at_loss_pct)),
        (
            "latency",
            (s.latency_ms > 0.0 || s.jitter_ms > 0.0)
                .then(|| format!("{} ms ± {} ms", s.latency_ms, s.jitter_ms)),
        ),
        ("video_stall", flag(s.video_stall)),
        ("navdata_stall", flag(s.navdata_stall)),
        (
            "wind",
            (s.wind_mps > 0.0).then(|| format!("{} m/s from {}°", s.wind_mps, s.wind_from_deg)),
        ),
        (
            "battery_drain",
            s.battery_drain_pct_per_min.map(|r| format!("{r} %/min")),
        ),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn script(text: &str) -> Faults {
        toml::from_str(text).unwrap()
    }

    #[test]
    fn injected_fault_starts_now_ends_after_its_duration_and_is_logged() {
        let mut f = FaultControl::default();
        f.update(1.0);
        assert_eq!(f.inject(Fault::VideoStall, 1.0, Some(2.0)).unwrap(), None);
        assert!(f.state().video_stall);
        f.update(2.9);
        assert!(f.state().video_stall);
        f.update(3.0);
        assert!(!f.state().video_stall);
        let log: Vec<_> = f.log().iter().map(|e| (e.fault, e.started)).collect();
        assert_eq!(log, [("video_stall", true), ("video_stall", false)]);
        assert_eq!(f.log()[1].time_s, 3.0);
    }

    #[test]
    fn clear_ends_injected_faults_but_not_the_script() {
        let mut f = FaultControl::new(script("navdata_loss_pct = 10.0"), 1);
        f.update(0.0);
        f.inject(Fault::NavdataStall, 0.5, None).unwrap();
        f.inject(Fault::AtLoss { pct: 50.0 }, 0.5, None).unwrap();
        f.update(100.0);
        assert!(f.state().navdata_stall && f.state().at_loss_pct == 50.0);
        f.clear(101.0);
        assert!(!f.state().navdata_stall);
        assert_eq!(
            (f.state().at_loss_pct, f.state().navdata_loss_pct),
            (0.0, 10.0)
        );
    }

    #[test]
    fn scripted_battery_event_fires_once_when_its_time_comes() {
        let mut f = FaultControl::new(
            script("[[events]]\nstart_s = 5.0\nfault = { kind = \"battery\", pct = 15.0 }"),
            1,
        );
        assert_eq!(f.update(0.0), None);
        assert_eq!(f.update(4.995), None);
        assert_eq!(f.update(5.0), Some(15.0));
        assert_eq!(f.update(5.005), None);
        assert_eq!(f.state().battery_set_pct, Some(15.0));
    }

    #[test]
    fn bad_injections_are_typed_errors_and_change_nothing() {
        let mut f = FaultControl::default();
        for (fault, d) in [
            (Fault::NavdataLoss { pct: 130.0 }, None),
            (Fault::VideoStall, Some(-1.0)),
            (Fault::VideoStall, Some(f64::NAN)),
            (
                Fault::Latency {
                    ms: -5.0,
                    jitter_ms: 0.0,
                },
                Some(1.0),
            ),
        ] {
            assert!(matches!(f.inject(fault, 0.0, d), Err(SimError::Config(_))));
        }
        assert_eq!(*f.state(), FaultState::default());
        assert!(f.log().is_empty());
    }

    #[test]
    fn seeded_loss_is_reproducible_and_near_its_rate() {
        let run = |seed| {
            let mut f = FaultControl::new(script("navdata_loss_pct = 30.0"), seed);
            f.update(0.0);
            (0..4000).map(|_| f.drop_navdata()).collect::<Vec<_>>()
        };
        let a = run(7);
        assert_eq!(a, run(7));
        assert_ne!(a, run(8));
        let dropped = a.iter().filter(|d| **d).count();
        assert!((1080..=1320).contains(&dropped), "{dropped}");
    }

    #[test]
    fn delay_is_latency_plus_bounded_jitter() {
        let mut f = FaultControl::default();
        f.inject(
            Fault::Latency {
                ms: 100.0,
                jitter_ms: 20.0,
            },
            0.0,
            None,
        )
        .unwrap();
        let d: Vec<f64> = (0..200).map(|_| f.video_delay_s()).collect();
        assert!(d.iter().all(|d| (0.08..=0.12).contains(d)));
        assert!(d.iter().any(|d| *d < 0.095) && d.iter().any(|d| *d > 0.105));
    }
}
