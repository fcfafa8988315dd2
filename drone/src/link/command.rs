//! What the link sends every command period (drone.md §1.1, §2): the REF level,
//! the PCMD (or hover), COMWDG when the drone's watchdog bit is set, one-shot
//! commands, and the CONFIG → ACK → CTRL 5 handshake. Pure: time is passed in.

use super::config::LinkConfig;
use crate::protocol::at::AtCommand;
use crate::protocol::navdata::DroneState;
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;
use std::time::{Duration, Instant};

/// How long the emergency bit is held at most when navdata does not confirm
/// the toggle (no navdata at all).
const EMERGENCY_HOLD: Duration = Duration::from_secs(1);

/// A command to the drone (INTERFACES.md `drone::link`); latest wins.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum LinkCommand {
    /// Take off (REF bit 9 = 1) and hover.
    Takeoff,
    /// Land (REF bit 9 = 0).
    Land,
    /// Toggle the emergency state (REF bit 8 held until navdata shows the toggle): motors cut.
    Emergency,
    /// Hold position (PCMD flag 0).
    Hover,
    /// Progressive command, fractions in [−1, 1] (drone.md §1.1 PCMD signs).
    Move {
        /// Positive = right.
        roll: f32,
        /// Negative = forward.
        pitch: f32,
        /// Positive = up.
        gaz: f32,
        /// Positive = clockwise.
        yaw: f32,
    },
    /// Select the camera: 0 front, 1 bottom (`video:video_channel`).
    Camera(u8),
    /// Flat trim (on the ground).
    FlatTrim,
}

/// Where the configuration handshake is (drone.md §1.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Handshake {
    /// Nothing in flight.
    Idle,
    /// CONFIG sent at this time, waiting for the ACK bit.
    WaitAck(Instant),
    /// ACK seen: sending CTRL 5 until the bit clears.
    Acked,
}

/// Emergency toggle in progress.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Toggle {
    before: Option<bool>,
    until: Instant,
}

/// The command state machine.
#[derive(Debug)]
pub struct Commander {
    seq: u32,
    fly: bool,
    pcmd: Option<[f32; 4]>,
    toggle: Option<Toggle>,
    ftrim: bool,
    comwdg: bool,
    configs: VecDeque<(String, String)>,
    handshake: Handshake,
    ack_timeout: Duration,
    last_state: Option<DroneState>,
}

impl Commander {
    /// A commander that will first write `cfg.setup`.
    pub fn new(cfg: &LinkConfig) -> Self {
        Commander {
            seq: 0,
            fly: false,
            pcmd: None,
            toggle: None,
            ftrim: false,
            comwdg: false,
            configs: cfg.setup.pairs().into(),
            handshake: Handshake::Idle,
            ack_timeout: Duration::from_millis(cfg.config_ack_timeout_ms.max(1)),
            last_state: None,
        }
    }

    /// Apply a user command.
    pub fn apply(&mut self, cmd: LinkCommand, now: Instant) {
        match cmd {
            LinkCommand::Takeoff => {
                self.fly = true;
                self.pcmd = None;
            }
            LinkCommand::Land => {
                self.fly = false;
                self.pcmd = None;
            }
            LinkCommand::Emergency => {
                self.fly = false;
                self.pcmd = None;
                let before = self.last_state.map(DroneState::emergency);
                self.toggle = Some(Toggle {
                    before,
                    until: now + EMERGENCY_HOLD,
                });
            }
            LinkCommand::Hover => self.pcmd = None,
            LinkCommand::Move {
                roll,
                pitch,
                gaz,
                yaw,
            } => {
                self.pcmd = Some([roll, pitch, gaz, yaw].map(|v| {
                    if v.is_finite() {
                        v.clamp(-1.0, 1.0)
                    } else {
                        0.0
                    }
                }));
            }
            LinkCommand::Camera(c) => self.queue_config("video:video_channel", &c.to_string()),
            LinkCommand::FlatTrim => self.ftrim = true,
        }
    }

    /// Queue a CONFIG write (sent with the ACK handshake).
    pub fn queue_config(&mut self, key: &str, value: &str) {
        self.configs.push_back((key.to_string(), value.to_string()));
    }

    /// Configuration writes not yet acknowledged.
    pub fn pending_configs(&self) -> usize {
        self.configs.len()
    }

    /// Learn from a navdata state word: ACK bit, watchdog bit, emergency bit.
    pub fn on_state(&mut self, state: DroneState) {
        self.last_state = Some(state);
        self.comwdg |= state.communication_watchdog();
        if let Some(t) = self.toggle {
            if t.before.is_some_and(|b| b != state.emergency()) {
                self.toggle = None;
            }
        }
        self.handshake = match (self.handshake, state.command_ack()) {
            (Handshake::WaitAck(_), true) => Handshake::Acked,
            (Handshake::Acked, false) => {
                self.configs.pop_front();
                Handshake::Idle
            }
            (h, _) => h,
        };
    }

    /// The commands of this period, in order (config step, one-shots, REF, PCMD).
    pub fn tick(&mut self, now: Instant) -> Vec<AtCommand> {
        let mut out = Vec::with_capacity(5);
        self.config_step(now, &mut out);
        if std::mem::take(&mut self.comwdg) {
            out.push(AtCommand::Comwdg);
        }
        if std::mem::take(&mut self.ftrim) {
            out.push(AtCommand::Ftrim);
        }
        if self.toggle.is_some_and(|t| now >= t.until) {
            self.toggle = None;
        }
        let bits = match (self.toggle, self.fly) {
            (Some(_), _) => AtCommand::REF_EMERGENCY,
            (None, true) => AtCommand::REF_TAKEOFF,
            (None, false) => AtCommand::REF_LAND,
        };
        out.push(AtCommand::Ref { bits });
        out.push(match self.pcmd {
            Some([roll, pitch, gaz, yaw]) => AtCommand::Pcmd {
                flag: AtCommand::PCMD_PROGRESSIVE,
                roll,
                pitch,
                gaz,
                yaw,
            },
            None => AtCommand::Pcmd {
                flag: 0,
                roll: 0.0,
                pitch: 0.0,
                gaz: 0.0,
                yaw: 0.0,
            },
        });
        out
    }

    fn config_step(&mut self, now: Instant, out: &mut Vec<AtCommand>) {
        let Some((key, value)) = self.configs.front().cloned() else {
            return;
        };
        match self.handshake {
            Handshake::Idle => {
                out.push(AtCommand::Config { key, value });
                self.handshake = Handshake::WaitAck(now);
            }
            Handshake::WaitAck(sent) if now.duration_since(sent) >= self.ack_timeout => {
                out.push(AtCommand::Config { key, value });
                self.handshake = Handshake::WaitAck(now);
            }
            Handshake::WaitAck(_) => {}
            Handshake::Acked => out.push(AtCommand::Ctrl {
                mode: AtCommand::CTRL_ACK,
                arg: 0,
            }),
        }
    }

    /// Encode commands into one datagram with consecutive sequence numbers
    /// (the first datagram starts at 1, which resets the drone's counter).
    pub fn encode(&mut self, cmds: &[AtCommand]) -> Vec<u8> {
        let mut text = String::new();
        for c in cmds {
            self.seq = self.seq.wrapping_add(1).max(1);
            text.push_str(&c.encode(self.seq));
        }
        text.into_bytes()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocol::navdata::StateBit;

    fn cmdr() -> Commander {
        Commander::new(&LinkConfig::default())
    }

    fn ack(on: bool) -> DroneState {
        DroneState(0).with(StateBit::CommandAck, on)
    }

    #[test]
    fn handshake_config_ack_ctrl5_next() {
        let mut c = cmdr();
        let t0 = Instant::now();
        let first = c.tick(t0);
        assert!(
            matches!(&first[0], AtCommand::Config { key, value } if key == "general:navdata_demo" && value == "TRUE")
        );
        assert!(!c
            .tick(t0)
            .iter()
            .any(|x| matches!(x, AtCommand::Config { .. })));
        c.on_state(ack(true));
        assert!(matches!(c.tick(t0)[0], AtCommand::Ctrl { mode: 5, .. }));
        c.on_state(ack(false));
        assert!(
            matches!(&c.tick(t0)[0], AtCommand::Config { key, .. } if key == "general:navdata_options")
        );
        assert_eq!(c.pending_configs(), 7);
    }

    #[test]
    fn config_is_resent_without_ack() {
        let mut c = cmdr();
        let t0 = Instant::now();
        c.tick(t0);
        let later = c.tick(t0 + Duration::from_millis(600));
        assert!(matches!(later[0], AtCommand::Config { .. }));
    }

    #[test]
    fn ref_and_pcmd_follow_the_latest_command() {
        let mut c = cmdr();
        let t = Instant::now();
        c.apply(LinkCommand::Takeoff, t);
        c.apply(
            LinkCommand::Move {
                roll: 0.0,
                pitch: -2.0,
                gaz: f32::NAN,
                yaw: 0.5,
            },
            t,
        );
        let cmds = c.tick(t);
        assert!(cmds.contains(&AtCommand::Ref {
            bits: AtCommand::REF_TAKEOFF
        }));
        assert!(cmds.contains(&AtCommand::Pcmd {
            flag: 1,
            roll: 0.0,
            pitch: -1.0,
            gaz: 0.0,
            yaw: 0.5
        }));
        c.apply(LinkCommand::Hover, t);
        assert!(c.tick(t).contains(&AtCommand::Pcmd {
            flag: 0,
            roll: 0.0,
            pitch: 0.0,
            gaz: 0.0,
            yaw: 0.0
        }));
    }

    #[test]
    fn emergency_is_held_until_navdata_shows_the_toggle() {
        let mut c = cmdr();
        let t = Instant::now();
        c.on_state(DroneState(0));
        c.apply(LinkCommand::Emergency, t);
        assert!(c.tick(t).contains(&AtCommand::Ref {
            bits: AtCommand::REF_EMERGENCY
        }));
        assert!(c.tick(t).contains(&AtCommand::Ref {
            bits: AtCommand::REF_EMERGENCY
        }));
        c.on_state(DroneState(0).with(StateBit::Emergency, true));
        assert!(c.tick(t).contains(&AtCommand::Ref {
            bits: AtCommand::REF_LAND
        }));
    }

    #[test]
    fn comwdg_when_the_watchdog_bit_is_set_and_sequence_numbers_run_on() {
        let mut c = cmdr();
        let t = Instant::now();
        c.on_state(DroneState(0).with(StateBit::CommunicationWatchdog, true));
        let cmds = c.tick(t);
        assert!(cmds.contains(&AtCommand::Comwdg));
        let text = String::from_utf8(c.encode(&cmds)).unwrap();
        assert!(text.starts_with("AT*CONFIG=1,"));
        assert!(text.contains("AT*COMWDG=2\r"));
        assert!(!c.tick(t).contains(&AtCommand::Comwdg));
    }
}
