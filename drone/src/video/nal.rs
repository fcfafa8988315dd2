//! Splitting an H.264 Annex-B byte stream into NAL units (ITU-T H.264 Annex B):
//! needed to find IDR slices (type 5) and the SPS/PPS lengths that the PaVE
//! header advertises (`header1_size`, `header2_size`, drone.md §1.3).

/// NAL unit types that matter for the drone stream (H.264 Table 7-1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NalType {
    /// Coded slice of a non-IDR picture (P frames): type 1.
    Slice,
    /// Coded slice of an IDR picture: type 5.
    Idr,
    /// Sequence parameter set: type 7.
    Sps,
    /// Picture parameter set: type 8.
    Pps,
    /// Any other type (SEI, AUD, ...).
    Other(u8),
}

impl NalType {
    fn from_header(byte: u8) -> Self {
        match byte & 0x1F {
            1 => NalType::Slice,
            5 => NalType::Idr,
            7 => NalType::Sps,
            8 => NalType::Pps,
            t => NalType::Other(t),
        }
    }
}

/// The NAL units of an Annex-B buffer as `(type, bytes including the start code)`.
///
/// Start codes are `00 00 01` or `00 00 00 01`; bytes before the first start
/// code are ignored (a corrupt prefix), an empty unit is skipped.
pub fn nal_units(data: &[u8]) -> Vec<(NalType, &[u8])> {
    let starts = start_codes(data);
    let mut units = Vec::with_capacity(starts.len());
    for (i, &(start, code_len)) in starts.iter().enumerate() {
        let end = starts.get(i + 1).map_or(data.len(), |&(s, _)| s);
        if let Some(&header) = data.get(start + code_len) {
            if start + code_len < end {
                units.push((NalType::from_header(header), &data[start..end]));
            }
        }
    }
    units
}

/// Positions and lengths (3 or 4) of every start code.
fn start_codes(data: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i + 3 <= data.len() {
        if data[i] == 0 && data[i + 1] == 0 && data[i + 2] == 1 {
            if i > 0 && data[i - 1] == 0 && out.last().is_none_or(|&(s, l)| s + l < i) {
                out.push((i - 1, 4));
            } else {
                out.push((i, 3));
            }
            i += 3;
        } else {
            i += 1;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splits_four_and_three_byte_start_codes() {
        let data = [
            0, 0, 0, 1, 0x67, 1, 2, 0, 0, 1, 0x68, 3, 0, 0, 0, 1, 0x65, 9,
        ];
        let units = nal_units(&data);
        let types: Vec<_> = units.iter().map(|u| u.0).collect();
        assert_eq!(types, vec![NalType::Sps, NalType::Pps, NalType::Idr]);
        assert_eq!(units[0].1.len(), 7);
        assert_eq!(units[1].1.len(), 5);
        assert_eq!(units[2].1.len(), 6);
    }

    #[test]
    fn garbage_has_no_units() {
        assert!(nal_units(&[1, 2, 3, 0, 0]).is_empty());
        assert!(nal_units(&[]).is_empty());
        assert!(nal_units(&[0, 0, 1]).is_empty());
    }
}
