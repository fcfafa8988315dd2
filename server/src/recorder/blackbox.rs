//! The blackbox's record kinds and payloads (gcs.md §4): raw navdata and AT datagrams, PaVE
//! frames, the effective config, the target photo and template, the inputs between ticks
//! and the station's decisions — enough for `pursuit replay` to re-run the loop offline.

use pursuit_drone::command::Command;
use pursuit_drone::protocol::pave::PaveHeader;
use serde::{Deserialize, Serialize};

use super::framing::Record;

/// Blackbox file name inside a recording.
pub const FILE: &str = "blackbox.bin";

/// What a record holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Kind {
    /// The station's effective configuration, JSON.
    Config = 1,
    /// A navdata datagram received, raw.
    Navdata = 2,
    /// An AT datagram sent, raw.
    At = 3,
    /// A PaVE frame: [`VideoHeader`] JSON, a NUL, the H.264 payload.
    Video = 4,
    /// A loop tick ([`super::events::TickRecord`], JSON).
    Decision = 5,
    /// Commands of one tick ([`CommandsRecord`], JSON).
    Commands = 6,
    /// A new target photo, PNG.
    Photo = 7,
    /// The target's template, PNG.
    Template = 8,
    /// The target was dropped (no payload).
    ClearTarget = 9,
    /// A new focal length (JSON number, px).
    FocalPx = 10,
}

impl Kind {
    /// The kind of a record byte, `None` for one this reader does not know.
    pub fn of(byte: u8) -> Option<Kind> {
        use Kind::*;
        [
            Config,
            Navdata,
            At,
            Video,
            Decision,
            Commands,
            Photo,
            Template,
            ClearTarget,
            FocalPx,
        ]
        .into_iter()
        .find(|k| *k as u8 == byte)
    }
}

/// Commands of one tick with the loop clock.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CommandsRecord {
    /// Loop clock, ms.
    pub now_ms: u64,
    /// The commands, in order.
    pub commands: Vec<Command>,
}

/// The header part of a [`Kind::Video`] record.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct VideoHeader {
    /// The PaVE header as received.
    pub pave: PaveHeader,
}

/// A [`Kind::Video`] payload.
pub fn video_payload(header: &PaveHeader, h264: &[u8]) -> Vec<u8> {
    let mut out = serde_json::to_vec(&VideoHeader { pave: *header }).unwrap_or_default();
    out.push(0);
    out.extend_from_slice(h264);
    out
}

/// Splits a [`Kind::Video`] record into its header and H.264 payload.
pub fn split_video(rec: &Record) -> Option<(PaveHeader, &[u8])> {
    let nul = rec.payload.iter().position(|b| *b == 0)?;
    let head: VideoHeader = serde_json::from_slice(&rec.payload[..nul]).ok()?;
    Some((head.pave, &rec.payload[nul + 1..]))
}
