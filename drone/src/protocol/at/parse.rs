//! Drone-side AT datagram parser with every tolerance of drone.md §1.1:
//! `\r`, `\n` or `\r\n` terminators (or none after the last command), trailing
//! NUL bytes, an empty trailing argument, unknown commands kept as
//! [`AtCommand::Unknown`] (the drone ignores them), and the 1024-byte cap.

use super::{at_int_to_f32, AtCommand};
use crate::protocol::error::AtError;

/// Largest AT datagram accepted (drone.md §1.1); a longer one is rejected whole.
pub const MAX_DATAGRAM: usize = 1024;

/// Parse one UDP datagram into its `(sequence number, command)` pairs, in
/// order. Any malformed command rejects the whole datagram, so nothing of a
/// corrupted datagram is acted on.
pub fn parse_datagram(datagram: &[u8]) -> Result<Vec<(u32, AtCommand)>, AtError> {
    if datagram.len() > MAX_DATAGRAM {
        return Err(AtError::TooLong {
            len: datagram.len(),
            max: MAX_DATAGRAM,
        });
    }
    datagram
        .split(|&b| b == b'\r' || b == b'\n')
        .map(trim_nul)
        .filter(|segment| !segment.is_empty())
        .enumerate()
        .map(|(index, segment)| {
            let text = std::str::from_utf8(segment).map_err(|_| AtError::NotText { index })?;
            parse_command(index, text)
        })
        .collect()
}

/// Drop NUL bytes at the end of a command (some clients terminate with one).
fn trim_nul(segment: &[u8]) -> &[u8] {
    let end = segment.iter().rposition(|&b| b != 0).map_or(0, |i| i + 1);
    &segment[..end]
}

/// One `AT*NAME=SEQ[,ARG...]` text, terminator already removed.
fn parse_command(index: usize, text: &str) -> Result<(u32, AtCommand), AtError> {
    let malformed = || AtError::Malformed {
        index,
        text: text.chars().take(64).collect(),
    };
    let body = text.strip_prefix("AT*").ok_or_else(malformed)?;
    let (name, rest) = body.split_once('=').ok_or_else(malformed)?;
    let name_ok = !name.is_empty()
        && name
            .bytes()
            .all(|b| b.is_ascii_uppercase() || b.is_ascii_digit() || b == b'_');
    if !name_ok {
        return Err(malformed());
    }
    let mut tokens = split_args(name, rest)?;
    if tokens.len() > 1 && tokens.last().is_some_and(|t| t.is_empty()) {
        tokens.pop();
    }
    let (seq_text, args) = tokens.split_first().ok_or_else(malformed)?;
    let seq = seq_text.parse::<u32>().map_err(|_| AtError::BadSequence {
        command: name.to_string(),
        value: seq_text.to_string(),
    })?;
    Ok((seq, Args { name, args }.command()?))
}

/// Split on commas outside double quotes; quotes are kept in the tokens.
fn split_args<'a>(name: &str, rest: &'a str) -> Result<Vec<&'a str>, AtError> {
    let mut tokens = Vec::new();
    let mut start = 0;
    let mut quoted = false;
    for (i, c) in rest.char_indices() {
        match c {
            '"' => quoted = !quoted,
            ',' if !quoted => {
                tokens.push(&rest[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    if quoted {
        return Err(AtError::UnterminatedQuote {
            command: name.to_string(),
        });
    }
    tokens.push(&rest[start..]);
    Ok(tokens)
}

/// The arguments of one command after its sequence number.
struct Args<'a> {
    name: &'a str,
    args: &'a [&'a str],
}

impl Args<'_> {
    /// Build the typed command for a known name, or [`AtCommand::Unknown`].
    fn command(&self) -> Result<AtCommand, AtError> {
        Ok(match self.name {
            "REF" => {
                self.count(1)?;
                AtCommand::Ref {
                    bits: self.bits(0)?,
                }
            }
            "PCMD" => {
                self.count(5)?;
                AtCommand::Pcmd {
                    flag: self.bits(0)?,
                    roll: self.float(1)?,
                    pitch: self.float(2)?,
                    gaz: self.float(3)?,
                    yaw: self.float(4)?,
                }
            }
            "PCMD_MAG" => {
                self.count(7)?;
                AtCommand::PcmdMag {
                    flag: self.bits(0)?,
                    roll: self.float(1)?,
                    pitch: self.float(2)?,
                    gaz: self.float(3)?,
                    yaw: self.float(4)?,
                    psi: self.float(5)?,
                    psi_accuracy: self.float(6)?,
                }
            }
            "FTRIM" => self.count(0).map(|_| AtCommand::Ftrim)?,
            "COMWDG" => self.count(0).map(|_| AtCommand::Comwdg)?,
            "CALIB" => {
                self.count(1)?;
                AtCommand::Calib {
                    device: self.bits(0)? as i32,
                }
            }
            "CONFIG" => {
                self.count(2)?;
                AtCommand::Config {
                    key: self.string(0),
                    value: self.string(1),
                }
            }
            "CONFIG_IDS" => {
                self.count(3)?;
                AtCommand::ConfigIds {
                    session: self.string(0),
                    profile: self.string(1),
                    application: self.string(2),
                }
            }
            "CTRL" => {
                self.count(2)?;
                AtCommand::Ctrl {
                    mode: self.bits(0)?,
                    arg: self.bits(1)?,
                }
            }
            _ => AtCommand::Unknown {
                name: self.name.to_string(),
                args: self.args.iter().map(|a| a.to_string()).collect(),
            },
        })
    }

    fn count(&self, expected: usize) -> Result<(), AtError> {
        if self.args.len() == expected {
            Ok(())
        } else {
            Err(AtError::ArgCount {
                command: self.name.to_string(),
                expected,
                got: self.args.len(),
            })
        }
    }

    fn text(&self, index: usize) -> &str {
        self.args.get(index).copied().unwrap_or_default()
    }

    /// A 32-bit integer argument as its bit pattern: accepts the signed
    /// (`-1085485875`) and the unsigned (`3209481421`) spelling alike.
    fn bits(&self, index: usize) -> Result<u32, AtError> {
        let text = self.text(index);
        let value = text
            .parse::<i64>()
            .ok()
            .filter(|v| (i64::from(i32::MIN)..=i64::from(u32::MAX)).contains(v));
        value.map(|v| v as u32).ok_or_else(|| AtError::BadInteger {
            command: self.name.to_string(),
            index,
            value: text.to_string(),
        })
    }

    /// A float argument sent as the decimal value of its IEEE-754 bits (§1.1).
    fn float(&self, index: usize) -> Result<f32, AtError> {
        self.bits(index).map(|b| at_int_to_f32(b as i32))
    }

    /// A string argument: quoted on the wire (a bare token is accepted as is).
    fn string(&self, index: usize) -> String {
        let text = self.text(index);
        text.strip_prefix('"')
            .and_then(|t| t.strip_suffix('"'))
            .unwrap_or(text)
            .to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one(text: &[u8]) -> (u32, AtCommand) {
        let mut cmds = parse_datagram(text).unwrap();
        assert_eq!(cmds.len(), 1);
        cmds.remove(0)
    }

    #[test]
    fn accepts_every_terminator_and_trailing_nul() {
        for text in [
            &b"AT*FTRIM=5\r"[..],
            b"AT*FTRIM=5\n",
            b"AT*FTRIM=5\r\n",
            b"AT*FTRIM=5\r\0",
            b"AT*FTRIM=5\0",
            b"AT*FTRIM=5",
        ] {
            assert_eq!(one(text), (5, AtCommand::Ftrim), "{text:?}");
        }
    }

    #[test]
    fn accepts_an_empty_trailing_argument() {
        assert_eq!(one(b"AT*FTRIM=5,\r"), (5, AtCommand::Ftrim));
        assert_eq!(
            one(b"AT*CTRL=9,5,0,\r"),
            (9, AtCommand::Ctrl { mode: 5, arg: 0 })
        );
    }

    #[test]
    fn several_commands_in_order() {
        let cmds =
            parse_datagram(b"AT*REF=1,290718208\rAT*PCMD=2,1,0,-1085485875,0,0\nAT*COMWDG=3\r\n")
                .unwrap();
        let seqs: Vec<u32> = cmds.iter().map(|c| c.0).collect();
        assert_eq!(seqs, [1, 2, 3]);
        assert_eq!(
            cmds[1].1,
            AtCommand::Pcmd {
                flag: 1,
                roll: 0.0,
                pitch: -0.8,
                gaz: 0.0,
                yaw: 0.0
            }
        );
    }

    #[test]
    fn unsigned_float_spelling_is_the_same_bits() {
        let (_, cmd) = one(b"AT*PCMD=2,1,3209481421,0,0,0\r");
        assert_eq!(
            cmd,
            AtCommand::Pcmd {
                flag: 1,
                roll: -0.8,
                pitch: 0.0,
                gaz: 0.0,
                yaw: 0.0
            }
        );
    }

    #[test]
    fn config_strings_may_contain_commas() {
        let (_, cmd) = one(b"AT*CONFIG=4,\"custom:application_desc\",\"My app, v1\"\r");
        assert_eq!(
            cmd,
            AtCommand::Config {
                key: "custom:application_desc".into(),
                value: "My app, v1".into()
            }
        );
    }

    #[test]
    fn unknown_commands_are_returned_for_the_drone_to_ignore() {
        let (seq, cmd) = one(b"AT*LED=7,1,1065353216,2\r");
        assert_eq!(seq, 7);
        assert_eq!(
            cmd,
            AtCommand::Unknown {
                name: "LED".into(),
                args: vec!["1".into(), "1065353216".into(), "2".into()]
            }
        );
    }

    #[test]
    fn rejects_overlong_datagrams_whole() {
        let cmd = b"AT*COMWDG=1\r";
        let mut big = Vec::new();
        while big.len() + cmd.len() <= MAX_DATAGRAM {
            big.extend_from_slice(cmd);
        }
        assert!(parse_datagram(&big).is_ok());
        big.resize(MAX_DATAGRAM + 1, 0);
        assert_eq!(
            parse_datagram(&big),
            Err(AtError::TooLong {
                len: 1025,
                max: 1024
            })
        );
    }

    #[test]
    fn malformed_input_is_a_typed_error() {
        assert!(matches!(
            parse_datagram(b"AT*REF=1,2\rHELLO\r"),
            Err(AtError::Malformed { index: 1, .. })
        ));
        assert!(matches!(
            parse_datagram(b"AT*REF=x,2\r"),
            Err(AtError::BadSequence { .. })
        ));
        assert!(matches!(
            parse_datagram(b"AT*REF=1\r"),
            Err(AtError::ArgCount {
                expected: 1,
                got: 0,
                ..
            })
        ));
        assert!(matches!(
            parse_datagram(b"AT*PCMD=1,1,0,0,0,zz\r"),
            Err(AtError::BadInteger { index: 4, .. })
        ));
        assert!(matches!(
            parse_datagram(b"AT*REF=1,99999999999\r"),
            Err(AtError::BadInteger { .. })
        ));
        assert!(matches!(
            parse_datagram(b"AT*CONFIG=1,\"a,b\r"),
            Err(AtError::UnterminatedQuote { .. })
        ));
        assert!(matches!(
            parse_datagram(b"AT*REF=1,\xff\r"),
            Err(AtError::NotText { index: 0 })
        ));
        assert!(matches!(
            parse_datagram(b"AT*=1\r"),
            Err(AtError::Malformed { .. })
        ));
    }

    #[test]
    fn empty_datagram_has_no_commands() {
        assert_eq!(parse_datagram(b""), Ok(vec![]));
        assert_eq!(parse_datagram(b"\r\n\0"), Ok(vec![]));
    }
}
