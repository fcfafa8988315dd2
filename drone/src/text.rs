//! Text commands (drone.md §4.6): email bodies, `POST /api/command`, the UI command box.
//!
//! Whitespace-separated, case-insensitive tokens: `ACTD` (activate; must come first in any
//! message with another command), `MOVX<s><d>Y<s><d>` (move d metres, 0–9, along X north and
//! Y east, s = P or N), `RECV`, `RECB` (toggle video / trajectory recording) and `AUTO<m>` (arm
//! the autopilot in mode 1 standby, 2 sentry, 3 search). A message is accepted or rejected
//! whole: one bad token and nothing happens, and the error names that token.

use crate::command::{AutopilotMode, Command, Recording};

/// Why a text message was rejected.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum TextError {
    /// The message has no tokens.
    #[error("empty command message")]
    Empty,
    /// A token is not a command.
    #[error("unknown command token {token:?} (token {position}); expected ACTD, MOVX<P|N><0-9>Y<P|N><0-9>, RECV, RECB or AUTO<1-3>")]
    Unknown {
        /// The token as written.
        token: String,
        /// Its 1-based position in the message.
        position: usize,
    },
    /// A command appears without `ACTD` as the first token.
    #[error(
        "command token {token:?} (token {position}) needs ACTD as the first token of the message"
    )]
    NotActivated {
        /// The first command token of the message.
        token: String,
        /// Its 1-based position.
        position: usize,
    },
    /// `ACTD` appears anywhere but first.
    #[error("ACTD token {token:?} must be the first token, found at token {position}")]
    MisplacedActivation {
        /// The token as written.
        token: String,
        /// Its 1-based position.
        position: usize,
    },
}

/// Whitespace as `str::split_whitespace` sees it (Unicode `White_Space`), as a regex class.
macro_rules! ws {
    () => {
        "[\\t\\n\\x0B\\x0C\\r \\x85\\xA0\\u1680\\u2000-\\u200A\\u2028\\u2029\\u202F\\u205F\\u3000]"
    };
}

/// The messages [`parse`] accepts, as a regular expression (the station's API document
/// declares it): `ACTD` first, then any of the command tokens, case-insensitive, separated by
/// whitespace. A test checks that the two agree.
pub const PATTERN: &str = concat!(
    "^",
    ws!(),
    "*[Aa][Cc][Tt][Dd](",
    ws!(),
    "+([Rr][Ee][Cc][VvBb]|[Aa][Uu][Tt][Oo][1-3]|[Mm][Oo][Vv][Xx][PpNn][0-9][Yy][PpNn][0-9]))*",
    ws!(),
    "*$"
);

/// One parsed token.
#[derive(Debug, Clone, PartialEq)]
enum Token {
    Activate,
    Command(Command),
}

/// Parses a whole message into the commands it asks for, in order. `ACTD` alone is a valid
/// message with no commands (it only activates).
///
/// ```
/// use pursuit_drone::command::{AutopilotMode, Command};
/// let cmds = pursuit_drone::text::parse("actd movxp3yn2 AUTO3").unwrap();
/// assert_eq!(cmds, vec![
///     Command::Move { dx: 3.0, dy: -2.0 },
///     Command::Autopilot { armed: true, mode: Some(AutopilotMode::Search) },
/// ]);
/// let err = pursuit_drone::text::parse("ACTD MOVXP3YQ2").unwrap_err();
/// assert!(err.to_string().contains("MOVXP3YQ2"));
/// ```
pub fn parse(message: &str) -> Result<Vec<Command>, TextError> {
    let raw: Vec<&str> = message.split_whitespace().collect();
    if raw.is_empty() {
        return Err(TextError::Empty);
    }
    let mut tokens = Vec::with_capacity(raw.len());
    for (i, word) in raw.iter().enumerate() {
        let token = parse_token(word).ok_or_else(|| TextError::Unknown {
            token: (*word).to_owned(),
            position: i + 1,
        })?;
        tokens.push(token);
    }
    if let Some(i) = tokens.iter().skip(1).position(|t| *t == Token::Activate) {
        return Err(TextError::MisplacedActivation {
            token: raw[i + 1].to_owned(),
            position: i + 2,
        });
    }
    if tokens[0] != Token::Activate {
        return Err(TextError::NotActivated {
            token: raw[0].to_owned(),
            position: 1,
        });
    }
    Ok(tokens
        .into_iter()
        .filter_map(|t| match t {
            Token::Command(c) => Some(c),
            Token::Activate => None,
        })
        .collect())
}

fn parse_token(word: &str) -> Option<Token> {
    let upper = word.to_ascii_uppercase();
    let command = match upper.as_str() {
        "ACTD" => return Some(Token::Activate),
        "RECV" => Command::Record {
            what: Recording::Video,
            on: None,
        },
        "RECB" => Command::Record {
            what: Recording::Trajectory,
            on: None,
        },
        other => {
            if let Some(m) = other.strip_prefix("AUTO") {
                auto(m)?
            } else {
                movement(other.strip_prefix("MOV")?)?
            }
        }
    };
    Some(Token::Command(command))
}

/// `<m>` of `AUTO<m>`: exactly one digit 1–3.
fn auto(m: &str) -> Option<Command> {
    let digit = single_digit(m.as_bytes())?;
    Some(Command::Autopilot {
        armed: true,
        mode: Some(AutopilotMode::from_number(digit)?),
    })
}

/// `X<s><d>Y<s><d>` of `MOVX<s><d>Y<s><d>` (bytes: no slicing inside a multi-byte char).
fn movement(rest: &str) -> Option<Command> {
    match rest.as_bytes() {
        [b'X', sx, dx, b'Y', sy, dy] => Some(Command::Move {
            dx: signed_metres(*sx, *dx)?,
            dy: signed_metres(*sy, *dy)?,
        }),
        _ => None,
    }
}

/// `<s><d>`: P or N, then one digit.
fn signed_metres(sign: u8, digit: u8) -> Option<f64> {
    let sign = match sign {
        b'P' => 1.0,
        b'N' => -1.0,
        _ => return None,
    };
    Some(sign * f64::from(single_digit(&[digit])?))
}

fn single_digit(s: &[u8]) -> Option<u32> {
    match s {
        [d @ b'0'..=b'9'] => Some(u32::from(d - b'0')),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn pattern() -> regex::Regex {
        regex::Regex::new(PATTERN).expect("the text pattern compiles")
    }

    /// Messages built from real tokens, near-misses and odd whitespace.
    fn message() -> impl Strategy<Value = String> {
        let token = prop::sample::select(vec![
            "ACTD",
            "actd",
            "RECV",
            "recb",
            "AUTO1",
            "auto3",
            "AUTO4",
            "AUTO",
            "MOVXP3YN2",
            "movxn0yp9",
            "MOVXP3Y2",
            "MOVXQ1YP1",
            "ACT",
            "x",
            "\u{e9}",
        ]);
        let space = prop::sample::select(vec![
            " ", "  ", "\t", "\n", "\u{a0}", "\u{3000}", "\u{1c}", "",
        ]);
        prop::collection::vec((space, token), 0..5).prop_map(|parts| {
            parts
                .into_iter()
                .map(|(s, t)| format!("{s}{t}"))
                .collect::<String>()
        })
    }

    proptest! {
        #[test]
        fn the_pattern_and_the_parser_agree(m in message()) {
            prop_assert_eq!(pattern().is_match(&m), parse(&m).is_ok(), "{:?}", m);
        }
    }

    fn mv(dx: f64, dy: f64) -> Command {
        Command::Move { dx, dy }
    }

    #[test]
    fn every_move_form() {
        for (sx, fx) in [("P", 1.0), ("N", -1.0)] {
            for (sy, fy) in [("P", 1.0), ("N", -1.0)] {
                for d in 0..=9u32 {
                    let e = 9 - d;
                    let text = format!("ACTD MOVX{sx}{d}Y{sy}{e}");
                    assert_eq!(
                        parse(&text),
                        Ok(vec![mv(fx * f64::from(d), fy * f64::from(e))]),
                        "{text}"
                    );
                    assert_eq!(parse(&text.to_lowercase()), parse(&text));
                }
            }
        }
    }

    #[test]
    fn every_other_form_case_insensitive() {
        let video = Command::Record {
            what: Recording::Video,
            on: None,
        };
        let traj = Command::Record {
            what: Recording::Trajectory,
            on: None,
        };
        let arm = |m| Command::Autopilot {
            armed: true,
            mode: Some(m),
        };
        assert_eq!(parse("ACTD"), Ok(vec![]));
        assert_eq!(parse("actd recv"), Ok(vec![video.clone()]));
        assert_eq!(parse("Actd RecB"), Ok(vec![traj.clone()]));
        assert_eq!(parse("ACTD AUTO1"), Ok(vec![arm(AutopilotMode::Standby)]));
        assert_eq!(parse("ACTD auto2"), Ok(vec![arm(AutopilotMode::Sentry)]));
        assert_eq!(
            parse("\tACTD\n  AuTo3 \r\n"),
            Ok(vec![arm(AutopilotMode::Search)])
        );
        assert_eq!(
            parse("ACTD RECV MOVXN1YP0 RECB AUTO1"),
            Ok(vec![
                video,
                mv(-1.0, 0.0),
                traj,
                arm(AutopilotMode::Standby)
            ])
        );
    }

    #[test]
    fn actd_must_come_first() {
        assert_eq!(
            parse("RECV"),
            Err(TextError::NotActivated {
                token: "RECV".into(),
                position: 1
            })
        );
        assert_eq!(
            parse("auto1 ACTD"),
            Err(TextError::MisplacedActivation {
                token: "ACTD".into(),
                position: 2
            })
        );
        assert_eq!(
            parse("ACTD RECV actd"),
            Err(TextError::MisplacedActivation {
                token: "actd".into(),
                position: 3
            })
        );
    }

    #[test]
    fn bad_tokens_reject_the_whole_message_and_are_named() {
        let bad = [
            "MOVXP3Y2",
            "MOVXP10YP1",
            "MOVXQ1YP1",
            "MOVYP1XP1",
            "MOVXP1YP",
            "MOVXP1YPA",
            "MOVX",
            "AUTO0",
            "AUTO4",
            "AUTO",
            "AUTO12",
            "RECX",
            "ACT",
            "ACTDRECV",
            "héllo",
            "MOVXP١YP1",
        ];
        for token in bad {
            let text = format!("ACTD RECV {token} AUTO1");
            let err = parse(&text).unwrap_err();
            assert_eq!(
                err,
                TextError::Unknown {
                    token: token.into(),
                    position: 3
                },
                "{text}"
            );
            assert!(err.to_string().contains(token), "{err}");
        }
        // An unknown token is reported even before the ACTD rule.
        assert!(matches!(
            parse("FLY ACTD"),
            Err(TextError::Unknown { position: 1, .. })
        ));
        assert_eq!(parse(""), Err(TextError::Empty));
        assert_eq!(parse("  \n "), Err(TextError::Empty));
    }
}
