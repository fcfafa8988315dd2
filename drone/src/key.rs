//! The keys of the manual controls (drone.md §4.5) as a type: names, parsing and help text.
//! What a key does lives in [`crate::manual`] (`Key::effect`, `Key::authority`); this module
//! depends on nothing else, so the command vocabulary ([`crate::command`], which carries key
//! presses) and the manual controls (which turn keys into commands) do not import each other.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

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

/// The names [`Key::from_str`] accepts, as a JSON-schema (ECMA/Rust) regular expression: the
/// station's API document declares it, so a client knows exactly which names pass.
pub const PATTERN: &str =
    "^([WwSsAaDdZzCcQqEeXxVvBbFfGg ]|[Ss][Pp][Aa][Cc][Ee]|[Ee][Ss][Cc]([Aa][Pp][Ee])?)$";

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

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn pattern() -> regex::Regex {
        regex::Regex::new(PATTERN).expect("the key pattern compiles")
    }

    #[test]
    fn the_pattern_takes_every_key_name() {
        let re = pattern();
        for key in Key::ALL {
            let name = key.to_string();
            assert!(re.is_match(&name), "{name}");
            assert!(re.is_match(&name.to_lowercase()), "{name}");
        }
        for other in ["", "WW", "Spac", "Escap", "escapee", "1", "\u{e9}"] {
            assert!(
                !re.is_match(other) && other.parse::<Key>().is_err(),
                "{other:?}"
            );
        }
    }

    proptest! {
        #[test]
        fn the_pattern_and_the_parser_agree(s in "[ a-zA-Z\\u{e9}]{0,7}") {
            prop_assert_eq!(pattern().is_match(&s), s.parse::<Key>().is_ok(), "{:?}", s);
        }
    }
}
