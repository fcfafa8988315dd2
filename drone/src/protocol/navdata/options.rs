//! Navdata option blocks (drone.md §1.2): the tag table with the official
//! sizes, the raw block as carried in a packet, and the typed views.

use serde::{Deserialize, Serialize};

use super::block::Block;
use super::blocks::{Gps, NavTime, RawMeasures};
use super::demo::Demo;
use crate::protocol::error::NavdataError;

/// Tag of the checksum block, always last (`tag 0xFFFF, size 8`).
pub const CHECKSUM_TAG: u16 = 0xFFFF;
/// Size of the checksum block, header included.
pub const CHECKSUM_SIZE: u16 = 8;
/// Size of an option block header (`u16 tag, u16 size`); `size` includes it.
pub const BLOCK_HEADER: usize = 4;

/// Names and official sizes (header included) of tags 0..=27, as in the
/// full-mode capture of `shared/data/ardrone` with the firmware 2.4.8 GPS
/// block for tag 27 (216 bytes). Real clients reject other sizes.
pub const OFFICIAL: [(&str, u16); 28] = [
    ("demo", 148),
    ("time", 8),
    ("raw_measures", 52),
    ("phys_measures", 46),
    ("gyros_offsets", 16),
    ("euler_angles", 12),
    ("references", 88),
    ("trims", 16),
    ("rc_references", 24),
    ("pwm", 76),
    ("altitude", 56),
    ("vision_raw", 16),
    ("vision_of", 44),
    ("vision", 92),
    ("vision_perf", 108),
    ("trackers_send", 364),
    ("vision_detect", 328),
    ("watchdog", 8),
    ("adc_data_frame", 40),
    ("video_stream", 65),
    ("games", 12),
    ("pressure_raw", 18),
    ("magneto", 75),
    ("wind_speed", 56),
    ("kalman_pressure", 72),
    ("hdvideo_stream", 32),
    ("wifi", 8),
    ("gps", 216),
];

/// Size of tag 27 in firmware before the GPS block (`zimmu_3000`).
const ZIMMU_3000_SIZE: usize = 12;

/// The official size (header included) of a known tag.
pub fn official_size(tag: u16) -> Option<u16> {
    OFFICIAL.get(usize::from(tag)).map(|(_, size)| *size)
}

/// One option block as carried in a packet: the tag and the payload after the
/// 4-byte header (so `size = payload.len() + 4`). Kept raw so that a packet
/// re-encodes byte for byte; typed views come from [`NavOption::value`].
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct NavOption {
    /// Option tag (0 demo, 1 time, ... 27 GPS; never 0xFFFF).
    pub tag: u16,
    /// Payload bytes after the block header.
    pub payload: Vec<u8>,
}

/// The decoded content of an option block.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum OptionValue {
    /// Tag 0.
    Demo(Demo),
    /// Tag 1.
    Time(NavTime),
    /// Tag 2.
    RawMeasures(RawMeasures),
    /// Tag 27 as in firmware 2.4.8.
    Gps(Gps),
    /// A block without a typed layout here (kept as raw bytes).
    Undecoded,
}

impl NavOption {
    /// A block holding a typed value, zero-padded to the tag's official size.
    pub fn from_block<B: Block>(block: &B) -> NavOption {
        let mut payload = Vec::with_capacity(B::FIELDS);
        block.write(&mut payload);
        let size = official_size(B::TAG).map_or(payload.len(), |s| usize::from(s) - BLOCK_HEADER);
        payload.resize(size.max(payload.len()), 0);
        NavOption {
            tag: B::TAG,
            payload,
        }
    }

    /// A block of zeros at the tag's official size (`None` for an unknown tag).
    pub fn zeroed(tag: u16) -> Option<NavOption> {
        let size = usize::from(official_size(tag)?) - BLOCK_HEADER;
        Some(NavOption {
            tag,
            payload: vec![0; size],
        })
    }

    /// Size field on the wire (payload + header), if it fits a `u16`.
    pub fn size(&self) -> Option<u16> {
        u16::try_from(self.payload.len() + BLOCK_HEADER).ok()
    }

    /// The tag's name (`None` for tags beyond the official table). Tag 27 of
    /// the 12-byte pre-GPS layout is `zimmu_3000`.
    pub fn name(&self) -> Option<&'static str> {
        if self.tag == 27 && self.payload.len() + BLOCK_HEADER == ZIMMU_3000_SIZE {
            return Some("zimmu_3000");
        }
        OFFICIAL.get(usize::from(self.tag)).map(|(name, _)| *name)
    }

    /// Read the block as type `B` (error if the block is too short).
    pub fn read<B: Block>(&self) -> Result<B, NavdataError> {
        B::read(&self.payload).ok_or(NavdataError::BlockTooShort {
            tag: self.tag,
            size: self.payload.len() + BLOCK_HEADER,
            needed: B::FIELDS + BLOCK_HEADER,
        })
    }

    /// The typed content for tags with a layout here; [`OptionValue::Undecoded`]
    /// for the others (and for the 12-byte pre-GPS tag 27).
    pub fn value(&self) -> Result<OptionValue, NavdataError> {
        Ok(match self.tag {
            Demo::TAG => OptionValue::Demo(self.read()?),
            NavTime::TAG => OptionValue::Time(self.read()?),
            RawMeasures::TAG => OptionValue::RawMeasures(self.read()?),
            Gps::TAG if self.name() == Some("gps") => OptionValue::Gps(self.read()?),
            _ => OptionValue::Undecoded,
        })
    }
}
