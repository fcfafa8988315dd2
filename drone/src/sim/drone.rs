//! The simulated drone's protocol-facing state (drone.md §1, §3): AT command
//! handling with the sequence rules, the watchdogs, the configuration
//! handshake, and the navdata packets it emits. Physics advances lazily to the
//! simulated time of every event, in fixed 5 ms steps, so the result depends
//! only on the simulated clock.

use super::dynamics::STEP_S;
use super::faults::FaultControl;
use super::flight::{Flight, Pcmd};
use super::settings::{parse_bool, valid_key, Settings};
use super::world::scenario::Fault;
use crate::protocol::at::{parse_datagram, AtCommand, SequenceGate};
use crate::protocol::navdata::{CtrlState, Demo, DroneState, NavTime, NavdataBuilder, StateBit};
use serde::Serialize;
use std::time::Duration;

/// Communication watchdog: state bit 30 after this long without a command (drone.md §1.2).
const WATCHDOG_S: f64 = 0.050;
/// Lost communication: hover after this long without a command (drone.md §1.1, §3).
const LOST_COM_S: f64 = 2.0;
/// Battery-low state bit below this level, % (firmware: ~20 %).
const BATTERY_LOW_PCT: f64 = 20.0;
/// Bits always on: altitude control (4), PIC version OK (23) and the four
/// threads (24-27), as in both real captures (drone.md §1.2). Camera ready (7)
/// is on in the full capture only, so it is set once out of bootstrap.
const BASE_BITS: u32 = 1 << 4 | 1 << 23 | 0xF << 24;

/// Navdata mode (drone.md §1.2 "Modes").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum NavdataMode {
    /// After boot, until the client sets `general:navdata_demo`: 24-byte packets.
    Bootstrap,
    /// ~15 Hz, demo block + `general:navdata_options`.
    Demo,
    /// ~200 Hz, every block.
    Full,
}

impl NavdataMode {
    /// Packet period, s (drone.md §1.2: demo ≈ 15 Hz, full ≈ 200 Hz).
    pub fn period_s(self) -> f64 {
        match self {
            NavdataMode::Full => 1.0 / 200.0,
            NavdataMode::Bootstrap | NavdataMode::Demo => 1.0 / 15.0,
        }
    }
}

/// Counters of what the drone received (for tests and the log).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct SimCounters {
    /// AT datagrams that failed to parse (dropped whole).
    pub malformed_at: u64,
    /// AT commands acted on.
    pub accepted: u64,
    /// AT commands rejected by the sequence rules.
    pub out_of_sequence: u64,
    /// CONFIG commands with a bad key or value (ACKed, not applied).
    pub bad_config: u64,
    /// Navdata packets sent.
    pub navdata_sent: u64,
    /// Navdata wake-up datagrams that were not small (ignored).
    pub bad_wakeups: u64,
    /// Navdata packets built but dropped by a loss fault (their sequence numbers are gaps).
    pub navdata_dropped: u64,
    /// AT datagrams dropped by a loss fault (never seen by the drone).
    pub at_dropped: u64,
}

/// What the AT handler asks the servers to do afterwards.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct AtEffects {
    /// AT*CTRL mode 4: send the config dump on TCP 5559.
    pub send_config_dump: bool,
}

/// The drone.
#[derive(Debug)]
pub struct SimDrone {
    /// Flight state.
    pub flight: Flight,
    /// Configuration store.
    pub settings: Settings,
    /// Receive counters.
    pub counters: SimCounters,
    /// Navdata mode.
    pub mode: NavdataMode,
    /// `general:navdata_options` mask for demo mode.
    pub options_mask: u32,
    /// `video:video_channel` (0 front, 1 bottom).
    pub video_channel: u8,
    /// Video clients connected (state bit 1).
    pub video_clients: u32,
    /// Frame number of the latest encoded video frame.
    pub frame_index: u32,
    /// Scripted and injected faults (issue 4 item 8).
    pub faults: FaultControl,
    phys_t: f64,
    last_command_t: Option<f64>,
    gate: SequenceGate,
    ack: bool,
    sequence: u32,
}

impl SimDrone {
    /// A landed, freshly booted drone (bootstrap navdata) at simulated time `t0`.
    pub fn new(flight: Flight, t0: f64) -> Self {
        SimDrone {
            flight,
            settings: Settings::default(),
            counters: SimCounters::default(),
            mode: NavdataMode::Bootstrap,
            options_mask: 0,
            video_channel: 0,
            video_clients: 0,
            frame_index: 0,
            faults: FaultControl::default(),
            phys_t: t0,
            last_command_t: None,
            gate: SequenceGate::default(),
            ack: false,
            sequence: 0,
        }
    }

    /// The same drone with the scenario's fault script, evaluated from `t0`.
    pub fn with_faults(mut self, faults: FaultControl) -> Self {
        self.faults = faults;
        let t0 = self.phys_t;
        self.sync_faults(t0);
        self
    }

    /// Start a fault at simulated time `now` (see [`FaultControl::inject`]); a battery
    /// level applies at once.
    pub fn inject(
        &mut self,
        fault: Fault,
        now: f64,
        duration_s: Option<f64>,
    ) -> Result<(), super::SimError> {
        self.advance(now);
        if let Some(pct) = self.faults.inject(fault, now, duration_s)? {
            self.flight.battery_pct = pct;
        }
        self.sync_faults(now);
        Ok(())
    }

    /// End every injected fault at `now` (the scenario's script goes on).
    pub fn clear_faults(&mut self, now: f64) {
        self.advance(now);
        self.faults.clear(now);
        self.sync_faults(now);
    }

    /// Evaluate the faults at `t` and hand the vehicle ones to the flight model.
    fn sync_faults(&mut self, t: f64) {
        if let Some(pct) = self.faults.update(t) {
            self.flight.battery_pct = pct;
        }
        let s = self.faults.state();
        self.flight.wind = s.wind_velocity();
        self.flight.drain_pct_per_min = s.battery_drain_pct_per_min;
    }

    /// Simulated time physics has reached, s.
    pub fn time(&self) -> f64 {
        self.phys_t
    }

    /// Step physics up to simulated time `now`, applying the faults of each step and
    /// the lost-communication hover at the exact step it becomes due.
    pub fn advance(&mut self, now: f64) {
        while self.phys_t + STEP_S <= now {
            self.phys_t += STEP_S;
            self.sync_faults(self.phys_t);
            if self.silent_for(self.phys_t) > LOST_COM_S && self.flight.flying() {
                self.flight.set_lost_com(true);
            }
            self.flight.step();
        }
        self.sync_faults(now);
    }

    fn silent_for(&self, now: f64) -> f64 {
        self.last_command_t.map_or(f64::INFINITY, |t| now - t)
    }

    /// Handle one AT datagram received at simulated time `now`.
    pub fn handle_at(&mut self, datagram: &[u8], now: f64) -> AtEffects {
        self.advance(now);
        let mut effects = AtEffects::default();
        let commands = match parse_datagram(datagram) {
            Ok(c) => c,
            Err(_) => {
                self.counters.malformed_at += 1;
                return effects;
            }
        };
        let at = Duration::from_secs_f64(now.max(0.0));
        for (seq, cmd) in commands {
            if !self.gate.accept(seq, at) {
                self.counters.out_of_sequence += 1;
                continue;
            }
            self.counters.accepted += 1;
            self.last_command_t = Some(now);
            self.flight.set_lost_com(false);
            self.apply(cmd, &mut effects);
        }
        effects
    }

    fn apply(&mut self, cmd: AtCommand, effects: &mut AtEffects) {
        match cmd {
            AtCommand::Ref { bits } => self.flight.apply_ref(bits),
            AtCommand::Pcmd {
                flag,
                roll,
                pitch,
                gaz,
                yaw,
            }
            | AtCommand::PcmdMag {
                flag,
                roll,
                pitch,
                gaz,
                yaw,
                ..
            } => {
                let progressive = flag & AtCommand::PCMD_PROGRESSIVE != 0;
                self.flight.apply_pcmd(progressive.then_some(Pcmd {
                    roll,
                    pitch,
                    gaz,
                    yaw,
                }));
            }
            AtCommand::Config { key, value } => {
                self.apply_config(&key, &value);
                self.ack = true;
            }
            AtCommand::Ctrl { mode, .. } if mode == AtCommand::CTRL_ACK => self.ack = false,
            AtCommand::Ctrl { mode, .. } if mode == AtCommand::CTRL_GET_CONFIG => {
                effects.send_config_dump = true
            }
            // FTRIM, COMWDG (any accepted command resets the watchdog), CALIB,
            // CONFIG_IDS (single configuration), unknown commands: nothing more.
            _ => {}
        }
    }

    fn apply_config(&mut self, key: &str, value: &str) {
        if !valid_key(key) || !self.apply_known(key, value) {
            self.counters.bad_config += 1;
            return;
        }
        self.settings.set(key, value);
    }

    /// Apply a key the simulator acts on; false if its value is invalid.
    fn apply_known(&mut self, key: &str, value: &str) -> bool {
        let num = || {
            value
                .trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite() && *v > 0.0)
        };
        let cfg = &mut self.flight.cfg;
        match key {
            "general:navdata_demo" => match parse_bool(value) {
                Some(demo) => {
                    self.mode = if demo {
                        NavdataMode::Demo
                    } else {
                        NavdataMode::Full
                    };
                    true
                }
                None => false,
            },
            "general:navdata_options" => value
                .trim()
                .parse::<u32>()
                .map(|m| self.options_mask = m)
                .is_ok(),
            "video:video_channel" => match value.trim().parse::<u8>() {
                Ok(c @ 0..=3) => {
                    self.video_channel = c;
                    true
                }
                _ => false,
            },
            "control:euler_angle_max" => num().map(|v| cfg.euler_angle_max = v.min(0.52)).is_some(),
            "control:control_vz_max" => num().map(|v| cfg.control_vz_max = v.min(2000.0)).is_some(),
            "control:control_yaw" => num().map(|v| cfg.control_yaw = v.min(6.11)).is_some(),
            "control:altitude_max" => num().map(|v| cfg.altitude_max = v.min(100_000.0)).is_some(),
            _ => true,
        }
    }

    /// The state word at simulated time `now` (drone.md §1.2 "State bits").
    pub fn state(&self, now: f64) -> DroneState {
        let f = &self.flight;
        DroneState(BASE_BITS)
            .with(StateBit::Flying, f.flying())
            .with(StateBit::VideoOn, self.video_clients > 0)
            .with(StateBit::CameraReady, self.mode != NavdataMode::Bootstrap)
            .with(StateBit::CommandAck, self.ack)
            .with(StateBit::NavdataDemo, self.mode != NavdataMode::Full)
            .with(
                StateBit::NavdataBootstrap,
                self.mode == NavdataMode::Bootstrap,
            )
            .with(StateBit::CommunicationLost, f.lost_com)
            .with(StateBit::BatteryLow, f.battery_pct < BATTERY_LOW_PCT)
            .with(
                StateBit::CommunicationWatchdog,
                self.silent_for(now) > WATCHDOG_S,
            )
            .with(StateBit::Emergency, f.emergency)
    }

    /// The demo block of the current state (drone.md §1.2, velocity convention
    /// of [`Demo`]: forward, right, up in mm/s).
    pub fn demo(&self) -> Demo {
        let f = &self.flight;
        let (major, minor) = f.ctrl_state();
        let (fwd, right) = f.body.body_velocity();
        let mdeg = |rad: f64| (rad.to_degrees() * 1000.0) as f32;
        Demo {
            ctrl_state: CtrlState { major, minor },
            battery_pct: f.battery_pct.round() as u32,
            theta_mdeg: mdeg(f.body.pitch),
            phi_mdeg: mdeg(f.body.roll),
            psi_mdeg: mdeg(f.body.yaw),
            altitude_mm: (f.altitude() * 1000.0).round() as i32,
            vx: (fwd * 1000.0) as f32,
            vy: (right * 1000.0) as f32,
            vz: (f.body.vz * 1000.0) as f32,
            frame_index: self.frame_index,
        }
    }

    /// The next navdata packet at simulated time `now`; the sequence number
    /// starts at 1 and never restarts (drone.md §1.2).
    pub fn navdata_packet(&mut self, now: f64) -> Vec<u8> {
        self.advance(now);
        self.sequence = self.sequence.wrapping_add(1).max(1);
        self.counters.navdata_sent += 1;
        let builder = NavdataBuilder::new(self.state(now), self.sequence);
        let builder = match self.mode {
            NavdataMode::Bootstrap => builder,
            NavdataMode::Demo => builder.demo(&self.demo()).options_mask(self.options_mask),
            NavdataMode::Full => builder
                .vision_flag(1)
                .demo(&self.demo())
                .block(&nav_time(now))
                .full(),
        };
        // The builder only fails on inconsistent sizes, which official blocks never have.
        builder.encode().unwrap_or_default()
    }

    /// Last navdata sequence number sent.
    pub fn sequence(&self) -> u32 {
        self.sequence
    }
}

/// The time block (tag 1): top 11 bits seconds, low 21 bits microseconds.
fn nav_time(now: f64) -> NavTime {
    let s = now.max(0.0);
    NavTime::new(s.trunc() as u32, (s.fract() * 1e6) as u32)
}

#[cfg(test)]
mod tests {
    use super::super::dynamics::Body;
    use super::super::flight::FlightConfig;
    use super::*;
    use crate::protocol::navdata;
    use rand::SeedableRng;

    fn drone() -> SimDrone {
        let rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        SimDrone::new(
            Flight::new(FlightConfig::default(), Body::default(), rng),
            0.0,
        )
    }

    fn at(d: &mut SimDrone, text: &str, t: f64) -> AtEffects {
        d.handle_at(text.as_bytes(), t)
    }

    #[test]
    fn bootstrap_then_demo_with_ack_handshake() {
        let mut d = drone();
        let boot = navdata::parse(&d.navdata_packet(0.0)).unwrap();
        assert_eq!(boot.state.0, 0x4F80_0C10); // the bootstrap capture, watchdog bit included
        assert!(boot.options.is_empty());
        at(
            &mut d,
            "AT*CONFIG=1,\"general:navdata_demo\",\"TRUE\"\r",
            0.1,
        );
        let p = navdata::parse(&d.navdata_packet(0.1)).unwrap();
        assert!(p.state.command_ack() && p.state.navdata_demo() && !p.state.navdata_bootstrap());
        assert!(p.demo().is_some());
        at(&mut d, "AT*CTRL=2,5,0\r", 0.12);
        assert!(!d.state(0.12).command_ack());
        assert_eq!(
            p.sequence + 1,
            navdata::parse(&d.navdata_packet(0.2)).unwrap().sequence
        );
    }

    #[test]
    fn full_mode_has_every_block() {
        let mut d = drone();
        at(
            &mut d,
            "AT*CONFIG=1,\"general:navdata_demo\",\"FALSE\"\r",
            0.0,
        );
        let p = navdata::parse(&d.navdata_packet(0.0)).unwrap();
        assert_eq!(p.options.len(), 28);
        assert!(!p.state.navdata_demo());
    }

    #[test]
    fn sequence_rules_and_watchdog() {
        let mut d = drone();
        at(&mut d, "AT*REF=5,290718208\r", 0.0);
        assert!(!d.state(0.01).communication_watchdog());
        assert!(d.state(0.2).communication_watchdog());
        at(&mut d, "AT*REF=4,290717696\r", 0.3); // older number: ignored
        assert_eq!(d.counters.out_of_sequence, 1);
        at(&mut d, "AT*COMWDG=6\r", 0.35);
        assert!(!d.state(0.36).communication_watchdog());
    }

    #[test]
    fn silence_while_flying_means_lost_com_hover() {
        let mut d = drone();
        at(&mut d, "AT*REF=1,290718208\r", 0.0);
        d.advance(1.9);
        assert!(!d.flight.lost_com);
        d.advance(2.5);
        assert!(d.flight.lost_com && d.state(2.5).communication_lost());
        assert_eq!(d.demo().ctrl_state, CtrlState { major: 4, minor: 8 });
        at(&mut d, "AT*REF=1,290718208\r", 2.6); // 1 resets the counter
        assert!(!d.flight.lost_com);
    }

    #[test]
    fn wind_and_drain_faults_reach_the_flight_model() {
        let mut d = drone();
        d.flight.cfg.dynamics.hover_drift_mps2 = 0.0;
        at(&mut d, "AT*REF=1,290718208\r", 0.0);
        d.advance(3.0); // airborne, hovering (lost com after 2 s is a hover too)
        assert!(d.flight.flying());
        let (x0, b0) = (d.flight.body.x, d.flight.battery_pct);
        let wind = Fault::Wind {
            mps: 4.0,
            from_deg: 0.0,
        };
        d.inject(wind, 3.0, Some(10.0)).unwrap();
        let drain = Fault::BatteryDrain { pct_per_min: 60.0 };
        d.inject(drain, 3.0, None).unwrap();
        d.advance(13.0);
        assert!(
            d.flight.body.x < x0 - 2.0,
            "blown south: {:?}",
            d.flight.body
        );
        assert!((b0 - d.flight.battery_pct - 10.0).abs() < 0.05); // 1 %/s for 10 s
        d.advance(20.0); // the gust is over: the hover brake stops the drift
        let x1 = d.flight.body.x;
        d.advance(25.0);
        assert!((d.flight.body.x - x1).abs() < 0.05);
        let names: Vec<_> = d
            .faults
            .log()
            .iter()
            .map(|e| (e.fault, e.started))
            .collect();
        assert_eq!(
            names,
            [("wind", true), ("battery_drain", true), ("wind", false)]
        );
    }

    #[test]
    fn garbage_is_counted_and_changes_nothing() {
        let mut d = drone();
        for junk in [
            &b"\xff\xfe garbage"[..],
            &[b'A'; 2000][..],
            &b"AT*REF=x,1\r"[..],
        ] {
            d.handle_at(junk, 0.1);
        }
        assert!(d.counters.malformed_at >= 2);
        assert_eq!(d.counters.accepted, 0);
        at(
            &mut d,
            "AT*CONFIG=1,\"control:euler_angle_max\",\"abc\"\r",
            0.2,
        );
        assert_eq!(d.counters.bad_config, 1);
        assert_eq!(
            d.flight.cfg.euler_angle_max,
            FlightConfig::default().euler_angle_max
        );
    }
}
