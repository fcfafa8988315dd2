//! Manual controls (drone.md §4.5): the key map, held keys and the 500 ms dead-man.
//!
//! Browsers, the on-screen pad and gamepads all send [`Key`] presses: a press repeats while the
//! key is held, and a key that is not refreshed within [`ManualConfig::dead_man_ms`] counts as
//! released, so a lost release event (closed tab, dropped WebSocket) can never leave the drone
//! flying on. Time is always a parameter (`now_ms`, any monotonic millisecond clock): nothing
//! here reads a clock.

use std::collections::BTreeMap;
use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::command::{Authority, Command, FlightAction, Recording};
use crate::control::Pcmd;

/// The keys of drone.md §4.5.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum Key {
    /// Forward.
    W,
    /// Back.
    S,
    /// Left.
    A,
    /// Right.
    D,
    /// Up.
    Z,
    /// Down.
    C,
    /// Rotate anticlockwise.
    Q,
    /// Rotate clockwise.
    E,
    /// Switch front/bottom camera.
    X,
    /// Record video on/off.
    V,
    /// Record trajectory on/off.
    B,
    /// Arm the autopilot.
    F,
    /// Cycle the autopilot mode.
    G,
    /// Take off / land.
    Space,
    /// Land now and disarm everything.
    Esc,
}

/// A key name that is not in the key map.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown key {0:?} (expected one of W S A D Z C Q E X V B F G Space Esc)")]
pub struct UnknownKey(pub String);

impl FromStr for Key {
    type Err = UnknownKey;

    /// Case-insensitive; `" "`/`"Space"` and `"Esc"`/`"Escape"` as browsers name them.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let key = match s.to_ascii_uppercase().as_str() {
            "W" => Self::W,
            "S" => Self::S,
            "A" => Self::A,
            "D" => Self::D,
            "Z" => Self::Z,
            "C" => Self::C,
            "Q" => Self::Q,
            "E" => Self::E,
            "X" => Self::X,
            "V" => Self::V,
            "B" => Self::B,
            "F" => Self::F,
            "G" => Self::G,
            " " | "SPACE" => Self::Space,
            "ESC" | "ESCAPE" => Self::Esc,
            _ => return Err(UnknownKey(s.to_owned())),
        };
        Ok(key)
    }
}

impl TryFrom<String> for Key {
    type Error = UnknownKey;
    fn try_from(s: String) -> Result<Self, Self::Error> {
        s.parse()
    }
}

impl fmt::Display for Key {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Space => f.write_str("Space"),
            Self::Esc => f.write_str("Esc"),
            other => write!(f, "{other:?}"),
        }
    }
}

impl From<Key> for String {
    fn from(k: Key) -> Self {
        k.to_string()
    }
}

/// One axis of manual motion, as a PCMD field and a sign.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    /// PCMD pitch (negative = forward).
    Pitch,
    /// PCMD roll (positive = right).
    Roll,
    /// PCMD gaz (positive = up).
    Gaz,
    /// PCMD yaw (positive = clockwise).
    Yaw,
}

/// What a key does.
#[derive(Debug, Clone, PartialEq)]
pub enum KeyEffect {
    /// Held motion along an axis with this sign (±1), in PCMD conventions (drone.md §1.1).
    Motion(Axis, f32),
    /// A one-shot command, fired on the press edge (not on repeats).
    Once(Command),
}

impl Key {
    /// What the key does; `flying` chooses between take-off and landing for Space.
    pub fn effect(self, flying: bool) -> KeyEffect {
        use KeyEffect::{Motion, Once};
        match self {
            Self::W => Motion(Axis::Pitch, -1.0),
            Self::S => Motion(Axis::Pitch, 1.0),
            Self::A => Motion(Axis::Roll, -1.0),
            Self::D => Motion(Axis::Roll, 1.0),
            Self::Z => Motion(Axis::Gaz, 1.0),
            Self::C => Motion(Axis::Gaz, -1.0),
            Self::Q => Motion(Axis::Yaw, -1.0),
            Self::E => Motion(Axis::Yaw, 1.0),
            Self::X => Once(Command::Camera { camera: None }),
            Self::V => Once(Command::Record {
                what: Recording::Video,
                on: None,
            }),
            Self::B => Once(Command::Record {
                what: Recording::Trajectory,
                on: None,
            }),
            Self::F => Once(Command::Autopilot {
                armed: true,
                mode: None,
            }),
            Self::G => Once(Command::CycleMode),
            Self::Space if flying => Once(Command::flight(FlightAction::Land)),
            Self::Space => Once(Command::flight(FlightAction::Takeoff)),
            Self::Esc => Once(Command::flight(FlightAction::LandNow)),
        }
    }

    /// The arbitration class of a press of this key (see [`crate::command::arbitrate`]).
    pub fn authority(self) -> Authority {
        match self.effect(false) {
            KeyEffect::Motion(..) => Authority::Manual,
            KeyEffect::Once(c) => c.authority(),
        }
    }
}

/// Manual flight settings (drone.md §4.5, §4.1 "manual flight uses the drone's full range").
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ManualConfig {
    /// A held key not refreshed within this many ms counts as released (§4.5 dead-man: 500).
    pub dead_man_ms: u64,
    /// PCMD magnitude of a tilt key (W/S/A/D), fraction of the drone's full tilt (§4.1: 1.0).
    pub tilt: f32,
    /// PCMD magnitude of Z/C, fraction of `control_vz_max` (§4.1: 1.0).
    pub gaz: f32,
    /// PCMD magnitude of Q/E, fraction of `control_yaw` (§4.1: 1.0).
    pub yaw: f32,
    /// A stick position (`Command::Stick`) not refreshed within this many ms counts as
    /// released: the client streams at ≈ 20 Hz, so 300 ms is several lost messages (gcs.md §2).
    pub stick_timeout_ms: u64,
}

impl Default for ManualConfig {
    fn default() -> Self {
        Self {
            dead_man_ms: 500,
            tilt: 1.0,
            gaz: 1.0,
            yaw: 1.0,
            stick_timeout_ms: 300,
        }
    }
}

/// The last stick position and when it arrived (the analog twin of [`HeldKeys`]).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct HeldStick {
    last: Option<(Pcmd, u64)>,
}

impl HeldStick {
    /// Records a stick position at `now_ms`, each axis clamped to [−1, 1]; `None` when a value is
    /// not a finite number (nothing changes).
    pub fn event(&mut self, pcmd: Pcmd, now_ms: u64) -> Option<()> {
        let p = [pcmd.roll, pcmd.pitch, pcmd.gaz, pcmd.yaw];
        if !p.iter().all(|v| v.is_finite()) {
            return None;
        }
        self.last = (pcmd != Pcmd::ZERO).then(|| (pcmd.clamped(), now_ms));
        Some(())
    }

    /// The stick's PCMD at `now_ms`: zero once not refreshed within `stick_timeout_ms`.
    pub fn pcmd(&self, cfg: &ManualConfig, now_ms: u64) -> Pcmd {
        match self.last {
            Some((p, t)) if now_ms.saturating_sub(t) < cfg.stick_timeout_ms => p,
            _ => Pcmd::ZERO,
        }
    }

    /// Forgets the stick (land now, emergency).
    pub fn clear(&mut self) {
        self.last = None;
    }
}

impl Key {
    /// Every key in help order (drone.md §4.5), for the UI's help and key table.
    pub const ALL: [Key; 15] = [
        Key::W,
        Key::S,
        Key::A,
        Key::D,
        Key::Z,
        Key::C,
        Key::Q,
        Key::E,
        Key::X,
        Key::V,
        Key::B,
        Key::F,
        Key::G,
        Key::Space,
        Key::Esc,
    ];

    /// What the key does, in words (the UI's help overlay).
    pub fn help(self) -> &'static str {
        match self {
            Key::W => "forward",
            Key::S => "back",
            Key::A => "left",
            Key::D => "right",
            Key::Z => "up",
            Key::C => "down",
            Key::Q => "rotate anti-clockwise",
            Key::E => "rotate clockwise",
            Key::X => "switch front / bottom camera",
            Key::V => "record video on / off",
            Key::B => "record trajectory on / off",
            Key::F => "arm the autopilot",
            Key::G => "cycle autopilot mode",
            Key::Space => "take off / land",
            Key::Esc => "land now, disarm everything",
        }
    }
}

/// The keys currently held, each with the time it was last refreshed.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct HeldKeys {
    last_seen_ms: BTreeMap<Key, u64>,
}

impl HeldKeys {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Records a key event at `now_ms`. Returns `true` on a press edge (the key was not held, or
    /// had been released by the dead-man), `false` on a repeat or a release.
    pub fn event(&mut self, cfg: &ManualConfig, key: Key, down: bool, now_ms: u64) -> bool {
        if !down {
            self.last_seen_ms.remove(&key);
            return false;
        }
        let was_held = self.is_held(cfg, key, now_ms);
        self.last_seen_ms.insert(key, now_ms);
        !was_held
    }

    /// Whether `key` is held at `now_ms` (refreshed within the dead-man time).
    pub fn is_held(&self, cfg: &ManualConfig, key: Key, now_ms: u64) -> bool {
        self.last_seen_ms
            .get(&key)
            .is_some_and(|&t| now_ms.saturating_sub(t) < cfg.dead_man_ms)
    }

    /// Forgets every key whose dead-man time has run out at `now_ms`.
    pub fn expire(&mut self, cfg: &ManualConfig, now_ms: u64) {
        self.last_seen_ms
            .retain(|_, t| now_ms.saturating_sub(*t) < cfg.dead_man_ms);
    }

    /// Forgets every key (land now, emergency).
    pub fn clear(&mut self) {
        self.last_seen_ms.clear();
    }

    /// Whether any motion key is held at `now_ms`.
    pub fn any_motion(&self, cfg: &ManualConfig, now_ms: u64) -> bool {
        self.pcmd(cfg, now_ms) != Pcmd::ZERO
    }

    /// The PCMD values of the held motion keys at `now_ms`: opposite keys cancel, stale keys
    /// (dead-man) count as released.
    pub fn pcmd(&self, cfg: &ManualConfig, now_ms: u64) -> Pcmd {
        let mut out = Pcmd::ZERO;
        for &key in self
            .last_seen_ms
            .keys()
            .filter(|&&k| self.is_held(cfg, k, now_ms))
        {
            if let KeyEffect::Motion(axis, sign) = key.effect(false) {
                match axis {
                    Axis::Pitch => out.pitch += sign * cfg.tilt,
                    Axis::Roll => out.roll += sign * cfg.tilt,
                    Axis::Gaz => out.gaz += sign * cfg.gaz,
                    Axis::Yaw => out.yaw += sign * cfg.yaw,
                }
            }
        }
        out.clamped()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const CFG: ManualConfig = ManualConfig {
        dead_man_ms: 500,
        tilt: 1.0,
        gaz: 1.0,
        yaw: 1.0,
        stick_timeout_ms: 300,
    };

    #[test]
    fn stick_clamps_refuses_nan_and_times_out() {
        let mut s = HeldStick::default();
        let fwd = Pcmd {
            pitch: -2.0,
            ..Pcmd::ZERO
        };
        assert_eq!(s.event(fwd, 1000), Some(()));
        assert_eq!(s.pcmd(&CFG, 1299).pitch, -1.0, "clamped, still fresh");
        assert_eq!(
            s.pcmd(&CFG, 1300),
            Pcmd::ZERO,
            "300 ms without refresh: hover"
        );
        let nan = Pcmd {
            yaw: f32::NAN,
            ..Pcmd::ZERO
        };
        assert_eq!(s.event(nan, 1300), None);
        assert_eq!(
            s.pcmd(&CFG, 1100).pitch,
            -1.0,
            "a refused value changes nothing"
        );
        s.event(Pcmd::ZERO, 1200);
        assert_eq!(s.pcmd(&CFG, 1201), Pcmd::ZERO, "released");
    }

    #[test]
    fn every_key_has_help() {
        for k in Key::ALL {
            assert!(!k.help().is_empty());
            assert_eq!(k.to_string().parse::<Key>(), Ok(k));
        }
    }

    #[test]
    fn key_names_parse_case_insensitively() {
        assert_eq!("w".parse::<Key>(), Ok(Key::W));
        assert_eq!("Escape".parse::<Key>(), Ok(Key::Esc));
        assert_eq!(" ".parse::<Key>(), Ok(Key::Space));
        assert_eq!("space".parse::<Key>(), Ok(Key::Space));
        assert_eq!("K".parse::<Key>(), Err(UnknownKey("K".into())));
        let k: Key = serde_json::from_str("\"esc\"").unwrap();
        assert_eq!(serde_json::to_string(&k).unwrap(), "\"Esc\"");
        assert!(serde_json::from_str::<Key>("\"F1\"").is_err());
    }

    #[test]
    fn key_map_follows_pcmd_conventions() {
        let mut held = HeldKeys::new();
        held.event(&CFG, Key::W, true, 0);
        held.event(&CFG, Key::D, true, 0);
        held.event(&CFG, Key::Z, true, 0);
        held.event(&CFG, Key::E, true, 0);
        // Forward = negative pitch, right = positive roll, up = positive gaz, clockwise = +yaw.
        assert_eq!(
            held.pcmd(&CFG, 10),
            Pcmd {
                roll: 1.0,
                pitch: -1.0,
                gaz: 1.0,
                yaw: 1.0
            }
        );
        let mut other = HeldKeys::new();
        for k in [Key::S, Key::A, Key::C, Key::Q] {
            other.event(&CFG, k, true, 0);
        }
        assert_eq!(
            other.pcmd(&CFG, 10),
            Pcmd {
                roll: -1.0,
                pitch: 1.0,
                gaz: -1.0,
                yaw: -1.0
            }
        );
    }

    #[test]
    fn opposite_keys_cancel() {
        let mut held = HeldKeys::new();
        held.event(&CFG, Key::W, true, 0);
        held.event(&CFG, Key::S, true, 0);
        assert_eq!(held.pcmd(&CFG, 1), Pcmd::ZERO);
        assert!(!held.any_motion(&CFG, 1));
    }

    #[test]
    fn dead_man_releases_after_500_ms() {
        let mut held = HeldKeys::new();
        assert!(
            held.event(&CFG, Key::W, true, 1000),
            "first press is an edge"
        );
        assert!(
            !held.event(&CFG, Key::W, true, 1300),
            "repeat is not an edge"
        );
        assert_eq!(
            held.pcmd(&CFG, 1799).pitch,
            -1.0,
            "refreshed at 1300: still held"
        );
        assert_eq!(
            held.pcmd(&CFG, 1800),
            Pcmd::ZERO,
            "500 ms without refresh: released"
        );
        assert!(!held.is_held(&CFG, Key::W, 1800));
        assert!(
            held.event(&CFG, Key::W, true, 1900),
            "a press after the dead-man is an edge"
        );
        held.expire(&CFG, 2400);
        assert_eq!(held, HeldKeys::new());
    }

    #[test]
    fn release_stops_at_once() {
        let mut held = HeldKeys::new();
        held.event(&CFG, Key::Q, true, 0);
        assert!(!held.event(&CFG, Key::Q, false, 10));
        assert_eq!(held.pcmd(&CFG, 10), Pcmd::ZERO);
    }

    #[test]
    fn discrete_keys_and_their_authority() {
        assert_eq!(
            Key::Space.effect(false),
            KeyEffect::Once(Command::flight(FlightAction::Takeoff))
        );
        assert_eq!(
            Key::Space.effect(true),
            KeyEffect::Once(Command::flight(FlightAction::Land))
        );
        assert_eq!(
            Key::Esc.effect(true),
            KeyEffect::Once(Command::flight(FlightAction::LandNow))
        );
        assert_eq!(Key::G.effect(true), KeyEffect::Once(Command::CycleMode));
        assert_eq!(Key::Esc.authority(), Authority::LandNow);
        assert_eq!(Key::W.authority(), Authority::Manual);
        assert_eq!(Key::Space.authority(), Authority::Manual);
        assert_eq!(Key::F.authority(), Authority::Autopilot);
        assert_eq!(Key::X.authority(), Authority::Passive);
    }

    #[test]
    fn magnitudes_come_from_the_config() {
        let cfg = ManualConfig { tilt: 0.4, ..CFG };
        let mut held = HeldKeys::new();
        held.event(&cfg, Key::A, true, 0);
        assert_eq!(held.pcmd(&cfg, 0).roll, -0.4);
    }
}
