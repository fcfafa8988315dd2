//! Navdata, drone port 5554 (drone.md §1.2): packet parse (with checksum
//! verification) and encode, typed state bits, option blocks and a builder for
//! bootstrap, demo and full-mode packets.
//!
//! ```
//! use pursuit_drone::protocol::navdata::{self, Demo, NavdataBuilder, BOOTSTRAP_STATE};
//! let bytes = NavdataBuilder::new(BOOTSTRAP_STATE, 1).encode().unwrap();
//! assert_eq!(bytes.len(), 24);
//! let packet = navdata::parse(&bytes).unwrap();
//! assert!(packet.state.navdata_bootstrap());
//! assert!(packet.demo().is_none());
//! ```

mod block;
mod blocks;
mod builder;
mod demo;
mod options;
mod state;

use serde::{Deserialize, Serialize};

pub use block::Block;
pub use blocks::{Gps, NavTime, RawMeasures};
pub use builder::NavdataBuilder;
pub use demo::{ControlState, CtrlState, Demo};
pub use options::{
    official_size, NavOption, OptionValue, BLOCK_HEADER, CHECKSUM_SIZE, CHECKSUM_TAG, OFFICIAL,
};
pub use state::{DroneState, StateBit, BOOTSTRAP_STATE};

use crate::protocol::bytes::{byte_sum, Reader};
use crate::protocol::error::NavdataError;

/// First word of every navdata packet.
pub const HEADER: u32 = 0x5566_7788;
/// Header + state + sequence + vision flag.
const FIXED_LEN: usize = 16;

/// One navdata packet.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Navdata {
    /// The state word.
    pub state: DroneState,
    /// Packet sequence number (starts at 1, strictly increasing).
    pub sequence: u32,
    /// Vision flag.
    pub vision_flag: u32,
    /// Option blocks in packet order, the checksum block excluded.
    pub options: Vec<NavOption>,
    /// Checksum: byte sum of everything before the checksum block.
    pub checksum: u32,
}

impl Navdata {
    /// The first block with `tag`.
    pub fn option(&self, tag: u16) -> Option<&NavOption> {
        self.options.iter().find(|o| o.tag == tag)
    }

    /// The demo block, when present and well-formed ([`parse`] rejects a
    /// malformed one, so on parsed packets `None` means "absent").
    pub fn demo(&self) -> Option<Demo> {
        self.option(Demo::TAG)?.read().ok()
    }

    /// The packet bytes, the checksum block computed (the `checksum` field is
    /// not used; see [`NavdataBuilder`] for a consistent packet).
    pub fn encode(&self) -> Result<Vec<u8>, NavdataError> {
        let mut out = self.encode_body()?;
        let sum = byte_sum(&out);
        out.extend_from_slice(&CHECKSUM_TAG.to_le_bytes());
        out.extend_from_slice(&CHECKSUM_SIZE.to_le_bytes());
        out.extend_from_slice(&sum.to_le_bytes());
        Ok(out)
    }

    /// Everything before the checksum block.
    fn encode_body(&self) -> Result<Vec<u8>, NavdataError> {
        let len = FIXED_LEN
            + self
                .options
                .iter()
                .map(|o| o.payload.len() + BLOCK_HEADER)
                .sum::<usize>();
        let mut out = Vec::with_capacity(len + usize::from(CHECKSUM_SIZE));
        for word in [HEADER, self.state.0, self.sequence, self.vision_flag] {
            out.extend_from_slice(&word.to_le_bytes());
        }
        for option in &self.options {
            if option.tag == CHECKSUM_TAG {
                return Err(NavdataError::ReservedTag);
            }
            let size = option.size().ok_or(NavdataError::OptionTooLarge {
                tag: option.tag,
                len: option.payload.len(),
            })?;
            out.extend_from_slice(&option.tag.to_le_bytes());
            out.extend_from_slice(&size.to_le_bytes());
            out.extend_from_slice(&option.payload);
        }
        Ok(out)
    }

    /// The checksum this packet's bytes have.
    pub fn compute_checksum(&self) -> Result<u32, NavdataError> {
        self.encode_body().map(|b| byte_sum(&b))
    }
}

/// Parse and verify one navdata datagram: header word, option blocks (each
/// size ≥ 4 and within the datagram), the demo block's layout, and the
/// checksum block, which must be last and match the byte sum.
pub fn parse(datagram: &[u8]) -> Result<Navdata, NavdataError> {
    let too_short = NavdataError::TooShort {
        len: datagram.len(),
    };
    if datagram.len() < FIXED_LEN + usize::from(CHECKSUM_SIZE) {
        return Err(too_short);
    }
    let mut r = Reader::new(datagram);
    let (header, state, sequence, vision_flag) =
        (|| Some((r.u32()?, r.u32()?, r.u32()?, r.u32()?)))().ok_or(too_short)?;
    if header != HEADER {
        return Err(NavdataError::BadHeader { found: header });
    }
    let mut options = Vec::new();
    loop {
        let offset = r.pos();
        let (tag, size) = (|| Some((r.u16()?, r.u16()?)))().ok_or(NavdataError::MissingChecksum)?;
        if tag == CHECKSUM_TAG {
            let checksum = read_checksum(&mut r, datagram, offset, size)?;
            return Ok(Navdata {
                state: DroneState(state),
                sequence,
                vision_flag,
                options,
                checksum,
            });
        }
        if usize::from(size) < BLOCK_HEADER {
            return Err(NavdataError::OptionTooSmall { tag, offset, size });
        }
        let payload =
            r.take(usize::from(size) - BLOCK_HEADER)
                .ok_or(NavdataError::OptionOverrun {
                    tag,
                    offset,
                    size,
                    remaining: datagram.len() - offset,
                })?;
        let option = NavOption {
            tag,
            payload: payload.to_vec(),
        };
        if tag == Demo::TAG {
            option.read::<Demo>()?;
        }
        options.push(option);
    }
}

/// Read and verify the checksum block whose header (at `offset`) was just read.
fn read_checksum(
    r: &mut Reader<'_>,
    datagram: &[u8],
    offset: usize,
    size: u16,
) -> Result<u32, NavdataError> {
    if size != CHECKSUM_SIZE {
        return Err(NavdataError::BadChecksumSize { size });
    }
    let stored = r.u32().ok_or(NavdataError::OptionOverrun {
        tag: CHECKSUM_TAG,
        offset,
        size,
        remaining: datagram.len() - offset,
    })?;
    let computed = checksum(&datagram[..offset]);
    if stored != computed {
        return Err(NavdataError::ChecksumMismatch { stored, computed });
    }
    match r.remaining() {
        0 => Ok(stored),
        count => Err(NavdataError::TrailingBytes { count }),
    }
}

/// The navdata checksum of `bytes` (everything before the checksum block):
/// their unsigned 32-bit wrapping byte sum (drone.md §1.2).
pub fn checksum(bytes: &[u8]) -> u32 {
    byte_sum(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn packet() -> Vec<u8> {
        let demo = Demo {
            battery_pct: 80,
            altitude_mm: 1000,
            ..Demo::default()
        };
        NavdataBuilder::new(DroneState(0x1), 7)
            .demo(&demo)
            .encode()
            .unwrap()
    }

    #[test]
    fn rejects_each_malformation_with_its_error() {
        let good = packet();
        assert!(parse(&good).is_ok());
        assert_eq!(parse(&good[..20]), Err(NavdataError::TooShort { len: 20 }));
        let mut bad = good.clone();
        bad[0] = 0;
        assert!(matches!(parse(&bad), Err(NavdataError::BadHeader { .. })));
        let mut bad = good.clone();
        bad[30] ^= 1; // inside the demo payload
        assert!(matches!(
            parse(&bad),
            Err(NavdataError::ChecksumMismatch { .. })
        ));
        let mut bad = good.clone();
        bad.push(0);
        assert_eq!(parse(&bad), Err(NavdataError::TrailingBytes { count: 1 }));
        assert_eq!(
            parse(&good[..good.len() - 8]),
            Err(NavdataError::MissingChecksum)
        );
        let mut bad = good.clone();
        bad[18] = 0;
        bad[19] = 0; // demo size 0
        assert!(matches!(
            parse(&bad),
            Err(NavdataError::OptionTooSmall {
                tag: 0,
                offset: 16,
                size: 0
            })
        ));
        let mut bad = good.clone();
        bad[19] = 0xFF; // demo size > datagram
        assert!(matches!(
            parse(&bad),
            Err(NavdataError::OptionOverrun { tag: 0, .. })
        ));
    }

    #[test]
    fn rejects_a_short_demo_block_and_bad_checksum_size() {
        let short = Navdata {
            state: DroneState(0),
            sequence: 1,
            vision_flag: 0,
            options: vec![NavOption {
                tag: 0,
                payload: vec![0; 8],
            }],
            checksum: 0,
        };
        let bytes = short.encode().unwrap();
        assert_eq!(
            parse(&bytes),
            Err(NavdataError::BlockTooShort {
                tag: 0,
                size: 12,
                needed: 44
            })
        );
        let mut bad = NavdataBuilder::new(DroneState(0), 1).encode().unwrap();
        bad[18] = 12;
        assert_eq!(parse(&bad), Err(NavdataError::BadChecksumSize { size: 12 }));
    }

    #[test]
    fn encoder_rejects_unencodable_options() {
        let mut n = parse(&packet()).unwrap();
        n.options.push(NavOption {
            tag: CHECKSUM_TAG,
            payload: vec![],
        });
        assert_eq!(n.encode(), Err(NavdataError::ReservedTag));
        n.options.pop();
        n.options.push(NavOption {
            tag: 5,
            payload: vec![0; 70000],
        });
        assert!(matches!(
            n.encode(),
            Err(NavdataError::OptionTooLarge { tag: 5, .. })
        ));
    }
}
