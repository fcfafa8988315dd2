//! Builder of navdata packets for the simulator: bootstrap (no options), demo
//! mode (demo block + the options of `general:navdata_options`) and full mode
//! (every tag 0..=27), always at the official sizes (drone.md §1.2).

use std::collections::BTreeMap;

use super::block::Block;
use super::options::{NavOption, OFFICIAL};
use super::{Demo, DroneState, Navdata};
use crate::protocol::error::NavdataError;

/// Collects blocks and writes them in tag order, as the drone does.
///
/// ```
/// use pursuit_drone::protocol::navdata::{self, Demo, DroneState, NavdataBuilder};
/// let demo = Demo { battery_pct: 75, ..Demo::default() };
/// let full = NavdataBuilder::new(DroneState(0), 2).demo(&demo).full().encode().unwrap();
/// let packet = navdata::parse(&full).unwrap();
/// assert_eq!(packet.options.len(), 28);
/// assert_eq!(packet.demo().unwrap().battery_pct, 75);
/// ```
#[derive(Debug, Clone)]
pub struct NavdataBuilder {
    state: DroneState,
    sequence: u32,
    vision_flag: u32,
    options: BTreeMap<u16, Vec<u8>>,
}

impl NavdataBuilder {
    /// `general:navdata_options` mask selecting every tag (full mode).
    pub const FULL_MASK: u32 = (1 << OFFICIAL.len()) - 1;

    /// A packet with no options yet (as is: a bootstrap packet).
    pub fn new(state: DroneState, sequence: u32) -> Self {
        NavdataBuilder {
            state,
            sequence,
            vision_flag: 0,
            options: BTreeMap::new(),
        }
    }

    /// Set the vision flag.
    #[must_use]
    pub fn vision_flag(mut self, flag: u32) -> Self {
        self.vision_flag = flag;
        self
    }

    /// Add (or replace) the demo block.
    #[must_use]
    pub fn demo(self, demo: &Demo) -> Self {
        self.block(demo)
    }

    /// Add (or replace) a typed block, padded to its official size.
    #[must_use]
    pub fn block<B: Block>(self, block: &B) -> Self {
        self.option(NavOption::from_block(block))
    }

    /// Add (or replace) a raw block.
    #[must_use]
    pub fn option(mut self, option: NavOption) -> Self {
        self.options.insert(option.tag, option.payload);
        self
    }

    /// Add a zeroed official-size block for every tag whose bit (`1 << tag`)
    /// is set in `mask` and that is not present yet (demo mode's
    /// `general:navdata_options`).
    #[must_use]
    pub fn options_mask(mut self, mask: u32) -> Self {
        for tag in 0..OFFICIAL.len() as u16 {
            if mask & (1 << tag) != 0 && !self.options.contains_key(&tag) {
                if let Some(zero) = NavOption::zeroed(tag) {
                    self.options.insert(tag, zero.payload);
                }
            }
        }
        self
    }

    /// Full mode: every tag 0..=27 (missing ones zeroed at the official size).
    #[must_use]
    pub fn full(self) -> Self {
        self.options_mask(Self::FULL_MASK)
    }

    /// The packet, with its checksum computed.
    pub fn build(self) -> Result<Navdata, NavdataError> {
        let mut packet = Navdata {
            state: self.state,
            sequence: self.sequence,
            vision_flag: self.vision_flag,
            options: self
                .options
                .into_iter()
                .map(|(tag, payload)| NavOption { tag, payload })
                .collect(),
            checksum: 0,
        };
        packet.checksum = packet.compute_checksum()?;
        Ok(packet)
    }

    /// The packet bytes.
    pub fn encode(self) -> Result<Vec<u8>, NavdataError> {
        self.build()?.encode()
    }
}

#[cfg(test)]
mod tests {
    use super::super::{parse, NavTime, BOOTSTRAP_STATE};
    use super::*;

    #[test]
    fn bootstrap_is_24_bytes() {
        let bytes = NavdataBuilder::new(BOOTSTRAP_STATE, 1).encode().unwrap();
        assert_eq!(bytes.len(), 24);
        assert_eq!(&bytes[16..20], &[0xFF, 0xFF, 8, 0]);
    }

    #[test]
    fn demo_mode_uses_official_sizes_in_tag_order() {
        let mask = 1 << 2 | 1 << 1;
        let bytes = NavdataBuilder::new(DroneState(0), 3)
            .block(&NavTime::new(1, 2))
            .demo(&Demo::default())
            .options_mask(mask)
            .encode()
            .unwrap();
        let p = parse(&bytes).unwrap();
        let layout: Vec<(u16, Option<u16>)> = p.options.iter().map(|o| (o.tag, o.size())).collect();
        assert_eq!(layout, [(0, Some(148)), (1, Some(8)), (2, Some(52))]);
        assert_eq!(
            p.option(1).unwrap().read::<NavTime>().unwrap(),
            NavTime::new(1, 2)
        );
        assert_eq!(bytes.len(), 16 + 148 + 8 + 52 + 8);
    }

    #[test]
    fn full_mode_has_every_tag_at_official_size() {
        let p = NavdataBuilder::new(DroneState(0), 3)
            .full()
            .build()
            .unwrap();
        let sizes: Vec<u16> = p.options.iter().filter_map(|o| o.size()).collect();
        let official: Vec<u16> = OFFICIAL.iter().map(|(_, s)| *s).collect();
        assert_eq!(sizes, official);
        assert_eq!(p.options.last().map(|o| o.tag), Some(27));
    }
}
