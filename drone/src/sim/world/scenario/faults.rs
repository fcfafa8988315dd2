//! The `[faults]` table (issue 4 item 8): link and vehicle faults scripted over time.
//!
//! The world helper only defines and validates it; the simulator core applies it. All
//! times are seconds of the simulated clock. Baseline values hold for the whole run; each
//! `[[faults.events]]` entry overrides its quantity between `start_s` and `end_s`
//! (open-ended when `end_s` is absent).
//!
//! ```toml
//! [faults]
//! navdata_loss_pct = 0.0
//! battery_pct = 80.0
//! [[faults.events]]
//! start_s = 10.0
//! end_s = 12.0
//! fault = { kind = "video_stall" }
//! [[faults.events]]
//! start_s = 20.0
//! fault = { kind = "navdata_loss", pct = 30.0 }
//! ```

use serde::{Deserialize, Serialize};

/// Baseline faults plus timed events.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Faults {
    /// Navdata packets dropped (%, seeded).
    pub navdata_loss_pct: f64,
    /// AT command datagrams dropped (%, seeded).
    pub at_loss_pct: f64,
    /// Added one-way latency (ms).
    pub latency_ms: f64,
    /// Uniform jitter added to the latency (± ms).
    pub jitter_ms: f64,
    /// Battery level at start (%).
    pub battery_pct: f64,
    /// Battery drain while flying (%/min); `None` = the simulator's ~12-minute model.
    pub battery_drain_pct_per_min: Option<f64>,
    /// Steady wind (m/s).
    pub wind_mps: f64,
    /// Direction the wind blows from (degrees clockwise from north).
    pub wind_from_deg: f64,
    /// Timed fault events.
    pub events: Vec<FaultEvent>,
}

impl Default for Faults {
    fn default() -> Self {
        Faults {
            navdata_loss_pct: 0.0,
            at_loss_pct: 0.0,
            latency_ms: 0.0,
            jitter_ms: 0.0,
            battery_pct: 100.0,
            battery_drain_pct_per_min: None,
            wind_mps: 0.0,
            wind_from_deg: 0.0,
            events: Vec::new(),
        }
    }
}

/// One fault active from `start_s` to `end_s`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultEvent {
    /// Start (s).
    pub start_s: f64,
    /// End (s); absent = until the end of the run.
    #[serde(default)]
    pub end_s: Option<f64>,
    /// What happens.
    pub fault: Fault,
}

/// The faults that can be scripted.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Fault {
    /// Drop this share of navdata packets.
    NavdataLoss {
        /// Loss (%).
        pct: f64,
    },
    /// Drop this share of AT datagrams.
    AtLoss {
        /// Loss (%).
        pct: f64,
    },
    /// Add latency and jitter.
    Latency {
        /// Added latency (ms).
        ms: f64,
        /// Jitter (± ms).
        #[serde(default)]
        jitter_ms: f64,
    },
    /// No video frames are sent.
    VideoStall,
    /// No navdata is sent.
    NavdataStall,
    /// Set the battery to a level (at `start_s`).
    Battery {
        /// Level (%).
        pct: f64,
    },
    /// Drain the battery at this rate while flying.
    BatteryDrain {
        /// Drain (%/min of flight).
        pct_per_min: f64,
    },
    /// Wind gust or change.
    Wind {
        /// Speed (m/s).
        mps: f64,
        /// Direction it blows from (degrees clockwise from north).
        from_deg: f64,
    },
}

/// The fault state at one instant (what the simulator core applies).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct FaultState {
    /// Navdata loss (%).
    pub navdata_loss_pct: f64,
    /// AT loss (%).
    pub at_loss_pct: f64,
    /// Added latency (ms).
    pub latency_ms: f64,
    /// Jitter (± ms).
    pub jitter_ms: f64,
    /// Video stalled.
    pub video_stall: bool,
    /// Navdata stalled.
    pub navdata_stall: bool,
    /// Battery level forced by the latest `battery` event already started, if any.
    pub battery_set_pct: Option<f64>,
    /// Battery drain while flying (%/min); `None` = the simulator's ~12-minute model.
    pub battery_drain_pct_per_min: Option<f64>,
    /// Wind speed (m/s).
    pub wind_mps: f64,
    /// Wind from (degrees).
    pub wind_from_deg: f64,
}

impl FaultState {
    /// Override this state with `e` if it is in force at `t`; a `battery` event stays in
    /// force (as the level it set) once started.
    pub fn apply(&mut self, e: &FaultEvent, t: f64) {
        if let Fault::Battery { pct } = e.fault {
            if t >= e.start_s {
                self.battery_set_pct = Some(pct);
            }
            return;
        }
        if !e.active(t) {
            return;
        }
        match e.fault {
            Fault::NavdataLoss { pct } => self.navdata_loss_pct = pct,
            Fault::AtLoss { pct } => self.at_loss_pct = pct,
            Fault::Latency { ms, jitter_ms } => {
                self.latency_ms = ms;
                self.jitter_ms = jitter_ms;
            }
            Fault::VideoStall => self.video_stall = true,
            Fault::NavdataStall => self.navdata_stall = true,
            Fault::Wind { mps, from_deg } => {
                self.wind_mps = mps;
                self.wind_from_deg = from_deg;
            }
            Fault::BatteryDrain { pct_per_min } => {
                self.battery_drain_pct_per_min = Some(pct_per_min)
            }
            Fault::Battery { .. } => {}
        }
    }

    /// Wind velocity (north, east; m/s): the air moves *towards* the opposite of
    /// `wind_from_deg` (a wind from the north, 0°, blows southwards).
    pub fn wind_velocity(&self) -> (f64, f64) {
        let (s, c) = self.wind_from_deg.to_radians().sin_cos();
        (-self.wind_mps * c, -self.wind_mps * s)
    }
}

impl FaultEvent {
    /// Active at `t` (start inclusive, end exclusive).
    pub fn active(&self, t: f64) -> bool {
        t >= self.start_s && self.end_s.is_none_or(|e| t < e)
    }
}

impl Faults {
    /// Baseline overridden by every event active at `t` (later events win).
    pub fn at(&self, t: f64) -> FaultState {
        let mut s = FaultState {
            navdata_loss_pct: self.navdata_loss_pct,
            at_loss_pct: self.at_loss_pct,
            latency_ms: self.latency_ms,
            jitter_ms: self.jitter_ms,
            wind_mps: self.wind_mps,
            wind_from_deg: self.wind_from_deg,
            battery_drain_pct_per_min: self.battery_drain_pct_per_min,
            ..FaultState::default()
        };
        for e in &self.events {
            s.apply(e, t);
        }
        s
    }

    /// Check ranges; errors name the field (`faults.events[2].end_s`, ...).
    pub fn validate(&self) -> Result<(), super::WorldError> {
        use super::check::{finite, non_negative, percent};
        percent("faults.navdata_loss_pct", self.navdata_loss_pct)?;
        percent("faults.at_loss_pct", self.at_loss_pct)?;
        non_negative("faults.latency_ms", self.latency_ms)?;
        non_negative("faults.jitter_ms", self.jitter_ms)?;
        percent("faults.battery_pct", self.battery_pct)?;
        if let Some(d) = self.battery_drain_pct_per_min {
            non_negative("faults.battery_drain_pct_per_min", d)?;
        }
        non_negative("faults.wind_mps", self.wind_mps)?;
        finite("faults.wind_from_deg", self.wind_from_deg)?;
        for (i, e) in self.events.iter().enumerate() {
            let f = |name: &str| format!("faults.events[{i}].{name}");
            non_negative(&f("start_s"), e.start_s)?;
            if let Some(end) = e.end_s {
                finite(&f("end_s"), end)?;
                if end <= e.start_s {
                    return Err(super::WorldError::invalid(
                        f("end_s"),
                        "must be after start_s",
                    ));
                }
            }
            match e.fault {
                Fault::NavdataLoss { pct } | Fault::AtLoss { pct } | Fault::Battery { pct } => {
                    percent(&f("fault.pct"), pct)?
                }
                Fault::Latency { ms, jitter_ms } => {
                    non_negative(&f("fault.ms"), ms)?;
                    non_negative(&f("fault.jitter_ms"), jitter_ms)?;
                }
                Fault::Wind { mps, from_deg } => {
                    non_negative(&f("fault.mps"), mps)?;
                    finite(&f("fault.from_deg"), from_deg)?;
                }
                Fault::BatteryDrain { pct_per_min } => {
                    non_negative(&f("fault.pct_per_min"), pct_per_min)?
                }
                Fault::VideoStall | Fault::NavdataStall => {}
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> Faults {
        toml::from_str(s).unwrap()
    }

    #[test]
    fn events_override_baseline_only_while_active() {
        let f = parse(
            "navdata_loss_pct = 5.0\n\
             [[events]]\nstart_s = 10.0\nend_s = 12.0\nfault = { kind = \"video_stall\" }\n\
             [[events]]\nstart_s = 20.0\nfault = { kind = \"navdata_loss\", pct = 30.0 }\n\
             [[events]]\nstart_s = 5.0\nfault = { kind = \"battery\", pct = 15.0 }\n",
        );
        f.validate().unwrap();
        let s = f.at(11.0);
        assert!(s.video_stall);
        assert_eq!(s.navdata_loss_pct, 5.0);
        assert_eq!(s.battery_set_pct, Some(15.0));
        assert!(!f.at(12.0).video_stall);
        assert_eq!(f.at(25.0).navdata_loss_pct, 30.0);
        assert_eq!(f.at(1.0).battery_set_pct, None);
    }

    #[test]
    fn bad_values_name_the_field() {
        let f =
            parse("[[events]]\nstart_s = 3.0\nend_s = 2.0\nfault = { kind = \"navdata_stall\" }\n");
        let e = f.validate().unwrap_err().to_string();
        assert!(e.contains("faults.events[0].end_s"), "{e}");
        let f = parse("at_loss_pct = 120.0");
        assert!(f
            .validate()
            .unwrap_err()
            .to_string()
            .contains("faults.at_loss_pct"));
        assert!(toml::from_str::<Faults>(
            "[[events]]\nstart_s = 1.0\nfault = { kind = \"meteor\" }"
        )
        .is_err());
    }
}
