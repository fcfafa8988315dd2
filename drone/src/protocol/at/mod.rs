//! AT commands, drone port 5556 (drone.md §1.1): the typed command set, its
//! text encoding (link side) and a tolerant datagram parser (simulator side).
//!
//! ```
//! use pursuit_drone::protocol::at::{parse_datagram, AtCommand};
//! let text = AtCommand::Ref { bits: AtCommand::REF_TAKEOFF }.encode(7);
//! assert_eq!(text, "AT*REF=7,290718208\r");
//! let cmds = parse_datagram(text.as_bytes()).unwrap();
//! assert_eq!(cmds, vec![(7, AtCommand::Ref { bits: 290718208 })]);
//! ```

mod parse;

use serde::{Deserialize, Serialize};

pub use crate::protocol::seq::{SequenceConfig, SequenceGate};
pub use parse::{parse_datagram, MAX_DATAGRAM};

/// One AT command without its sequence number (the number is given to
/// [`AtCommand::encode`] and returned next to the command by [`parse_datagram`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "command", rename_all = "snake_case")]
pub enum AtCommand {
    /// `AT*REF=seq,bits`: bit 9 take off / stay flying (level), bit 8 emergency
    /// toggle (0→1 edge). See [`AtCommand::REF_TAKEOFF`] and friends.
    Ref {
        /// The raw bit field.
        bits: u32,
    },
    /// `AT*PCMD=seq,flag,roll,pitch,gaz,yaw` (floats in [-1, 1]).
    Pcmd {
        /// Bit 0 = use the values (0 = hover), bit 1 = combined yaw.
        flag: u32,
        /// Fraction of max tilt, positive = right.
        roll: f32,
        /// Fraction of max tilt, negative = nose down = forward.
        pitch: f32,
        /// Fraction of max vertical speed, positive = up.
        gaz: f32,
        /// Fraction of max yaw rate, positive = clockwise.
        yaw: f32,
    },
    /// `AT*PCMD_MAG`: PCMD plus magnetometer heading and its accuracy.
    PcmdMag {
        /// As [`AtCommand::Pcmd`].
        flag: u32,
        /// As [`AtCommand::Pcmd`].
        roll: f32,
        /// As [`AtCommand::Pcmd`].
        pitch: f32,
        /// As [`AtCommand::Pcmd`].
        gaz: f32,
        /// As [`AtCommand::Pcmd`].
        yaw: f32,
        /// Magnetometer heading (normalised, -1..1).
        psi: f32,
        /// Accuracy of `psi`.
        psi_accuracy: f32,
    },
    /// `AT*FTRIM=seq`: flat trim (ground only).
    Ftrim,
    /// `AT*COMWDG=seq`: reset the communication watchdog (state bit 30).
    Comwdg,
    /// `AT*CALIB=seq,device`: magnetometer calibration (device 0).
    Calib {
        /// Device to calibrate.
        device: i32,
    },
    /// `AT*CONFIG=seq,"section:key","value"`.
    Config {
        /// `section:key`, e.g. `general:navdata_demo`.
        key: String,
        /// The value, always sent as a quoted string.
        value: String,
    },
    /// `AT*CONFIG_IDS=seq,"session","profile","application"`.
    ConfigIds {
        /// Session id (hex text).
        session: String,
        /// Profile (user) id.
        profile: String,
        /// Application id.
        application: String,
    },
    /// `AT*CTRL=seq,mode,arg`: mode 5 = ACK (clears state bit 6), mode 4 =
    /// send the configuration dump on TCP 5559.
    Ctrl {
        /// Control mode.
        mode: u32,
        /// Second argument (0 in every use of §1.1).
        arg: u32,
    },
    /// A well-formed command this codec does not know; the drone ignores it.
    Unknown {
        /// Command name after `AT*`.
        name: String,
        /// Raw argument texts after the sequence number (quotes kept).
        args: Vec<String>,
    },
}

impl AtCommand {
    /// REF base value set by the official SDK (bits 18, 20, 22, 24, 28): land.
    pub const REF_LAND: u32 = 290_717_696;
    /// REF base + bit 9: take off / stay flying.
    pub const REF_TAKEOFF: u32 = Self::REF_LAND | Self::REF_FLY_BIT;
    /// REF base + bit 8: emergency toggle.
    pub const REF_EMERGENCY: u32 = Self::REF_LAND | Self::REF_EMERGENCY_BIT;
    /// REF bit 9: 1 = take off / stay flying, 0 = land.
    pub const REF_FLY_BIT: u32 = 1 << 9;
    /// REF bit 8: emergency toggle on its 0→1 edge.
    pub const REF_EMERGENCY_BIT: u32 = 1 << 8;
    /// CTRL mode 4: send the configuration dump on TCP 5559.
    pub const CTRL_GET_CONFIG: u32 = 4;
    /// CTRL mode 5: acknowledge (clears state bit 6).
    pub const CTRL_ACK: u32 = 5;
    /// PCMD flag bit 0: use the values (0 = hover).
    pub const PCMD_PROGRESSIVE: u32 = 1;
    /// PCMD flag bit 1: combined yaw.
    pub const PCMD_COMBINED_YAW: u32 = 2;

    /// The wire name after `AT*`.
    pub fn name(&self) -> &str {
        match self {
            AtCommand::Ref { .. } => "REF",
            AtCommand::Pcmd { .. } => "PCMD",
            AtCommand::PcmdMag { .. } => "PCMD_MAG",
            AtCommand::Ftrim => "FTRIM",
            AtCommand::Comwdg => "COMWDG",
            AtCommand::Calib { .. } => "CALIB",
            AtCommand::Config { .. } => "CONFIG",
            AtCommand::ConfigIds { .. } => "CONFIG_IDS",
            AtCommand::Ctrl { .. } => "CTRL",
            AtCommand::Unknown { name, .. } => name,
        }
    }

    /// The argument texts after the sequence number, as sent on the wire.
    fn wire_args(&self) -> Vec<String> {
        let f = |v: f32| f32_to_at_int(v).to_string();
        let q = |s: &str| format!("\"{s}\"");
        match self {
            AtCommand::Ref { bits } => vec![bits.to_string()],
            AtCommand::Pcmd {
                flag,
                roll,
                pitch,
                gaz,
                yaw,
            } => {
                vec![flag.to_string(), f(*roll), f(*pitch), f(*gaz), f(*yaw)]
            }
            AtCommand::PcmdMag {
                flag,
                roll,
                pitch,
                gaz,
                yaw,
                psi,
                psi_accuracy,
            } => vec![
                flag.to_string(),
                f(*roll),
                f(*pitch),
                f(*gaz),
                f(*yaw),
                f(*psi),
                f(*psi_accuracy),
            ],
            AtCommand::Ftrim | AtCommand::Comwdg => vec![],
            AtCommand::Calib { device } => vec![device.to_string()],
            AtCommand::Config { key, value } => vec![q(key), q(value)],
            AtCommand::ConfigIds {
                session,
                profile,
                application,
            } => {
                vec![q(session), q(profile), q(application)]
            }
            AtCommand::Ctrl { mode, arg } => vec![mode.to_string(), arg.to_string()],
            AtCommand::Unknown { args, .. } => args.clone(),
        }
    }

    /// The command as real clients send it: `AT*NAME=seq[,arg...]\r`.
    /// Strings must not contain `"`, `\r` or `\n` (the wire format cannot carry them).
    pub fn encode(&self, seq: u32) -> String {
        let mut out = format!("AT*{}={seq}", self.name());
        for arg in self.wire_args() {
            out.push(',');
            out.push_str(&arg);
        }
        out.push('\r');
        out
    }
}

/// A float argument as sent on the wire: the IEEE-754 bit pattern read as a
/// signed int32 (drone.md §1.1; -0.8 → -1085485875).
pub fn f32_to_at_int(value: f32) -> i32 {
    value.to_bits() as i32
}

/// Inverse of [`f32_to_at_int`].
pub fn at_int_to_f32(value: i32) -> f32 {
    f32::from_bits(value as u32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn float_as_int_matches_the_spec_examples() {
        for (f, i) in [
            (-0.8, -1085485875),
            (0.5, 1056964608),
            (-0.5, -1090519040),
            (1.0, 1065353216),
        ] {
            assert_eq!(f32_to_at_int(f), i);
            assert_eq!(at_int_to_f32(i), f);
        }
    }

    #[test]
    fn ref_constants_match_the_spec() {
        assert_eq!(AtCommand::REF_TAKEOFF, 290718208);
        assert_eq!(AtCommand::REF_LAND, 290717696);
        assert_eq!(AtCommand::REF_EMERGENCY, 290717952);
    }

    #[test]
    fn encodes_each_command_like_the_official_sdk() {
        let cases = [
            (
                AtCommand::Pcmd {
                    flag: 1,
                    roll: -0.8,
                    pitch: 0.5,
                    gaz: -0.5,
                    yaw: 1.0,
                },
                "AT*PCMD=3,1,-1085485875,1056964608,-1090519040,1065353216\r",
            ),
            (AtCommand::Ftrim, "AT*FTRIM=3\r"),
            (AtCommand::Comwdg, "AT*COMWDG=3\r"),
            (AtCommand::Calib { device: 0 }, "AT*CALIB=3,0\r"),
            (
                AtCommand::Config {
                    key: "general:navdata_demo".into(),
                    value: "TRUE".into(),
                },
                "AT*CONFIG=3,\"general:navdata_demo\",\"TRUE\"\r",
            ),
            (
                AtCommand::ConfigIds {
                    session: "a".into(),
                    profile: "b".into(),
                    application: "c".into(),
                },
                "AT*CONFIG_IDS=3,\"a\",\"b\",\"c\"\r",
            ),
            (AtCommand::Ctrl { mode: 5, arg: 0 }, "AT*CTRL=3,5,0\r"),
            (
                AtCommand::PcmdMag {
                    flag: 0,
                    roll: 0.0,
                    pitch: 0.0,
                    gaz: 0.0,
                    yaw: 0.0,
                    psi: 0.5,
                    psi_accuracy: 1.0,
                },
                "AT*PCMD_MAG=3,0,0,0,0,0,1056964608,1065353216\r",
            ),
        ];
        for (cmd, text) in cases {
            assert_eq!(cmd.encode(3), text);
        }
    }
}
