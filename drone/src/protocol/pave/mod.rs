//! PaVE video framing, drone TCP port 5555 (drone.md §1.3): the 64-byte header
//! (some firmware sends 68: always skip `header_size` bytes) and a streaming
//! de-framer that resynchronises on the `PaVE` signature after garbage.
//!
//! ```
//! use pursuit_drone::protocol::pave::{Deframer, PaveFrame, PaveHeader};
//! let frame = PaveFrame::new(PaveHeader { frame_number: 9, ..PaveHeader::default() }, vec![0, 0, 0, 1, 0x65]);
//! let mut stream = b"junk".to_vec();
//! stream.extend(frame.encode().unwrap());
//! let mut deframer = Deframer::default();
//! deframer.push(&stream);
//! let items: Vec<_> = deframer.frames().collect();
//! assert!(items[0].is_err()); // the 4 junk bytes, reported as a resync
//! assert_eq!(items[1].as_ref().unwrap().header.frame_number, 9);
//! ```

mod deframer;

use serde::{Deserialize, Serialize};

use crate::protocol::bytes::Reader;
use crate::protocol::error::PaveError;

pub use deframer::{Deframer, DeframerConfig};

/// The 4-byte signature that starts every header.
pub const SIGNATURE: [u8; 4] = *b"PaVE";
/// Length of the header layout (`header_size` may be larger, e.g. 68).
pub const HEADER_LEN: usize = 64;

/// A PaVE header, every field of the 64-byte layout (drone.md §1.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct PaveHeader {
    /// Offset 4: version (2).
    pub version: u8,
    /// Offset 5: codec (4 = H.264).
    pub codec: u8,
    /// Offset 6: bytes from the header start to the payload (64, some firmware 68).
    pub header_size: u16,
    /// Offset 8: payload bytes after the header.
    pub payload_size: u32,
    /// Offset 12: coded width (640).
    pub encoded_width: u16,
    /// Offset 14: coded height (368).
    pub encoded_height: u16,
    /// Offset 16: displayed width (640).
    pub display_width: u16,
    /// Offset 18: displayed height (360).
    pub display_height: u16,
    /// Offset 20: frame number.
    pub frame_number: u32,
    /// Offset 24: timestamp, ms.
    pub timestamp_ms: u32,
    /// Offset 28: chunks of this frame.
    pub total_chunks: u8,
    /// Offset 29: index of this chunk.
    pub chunk_index: u8,
    /// Offset 30: 1 IDR, 2 I, 3 P.
    pub frame_type: u8,
    /// Offset 31: control (0 = normal).
    pub control: u8,
    /// Offset 32: stream byte position, low word.
    pub stream_byte_position_lw: u32,
    /// Offset 36: stream byte position, high word.
    pub stream_byte_position_uw: u32,
    /// Offset 40: stream id.
    pub stream_id: u16,
    /// Offset 42: slices of this frame.
    pub total_slices: u8,
    /// Offset 43: index of this slice.
    pub slice_index: u8,
    /// Offset 44: SPS bytes at the payload start (IDR frames).
    pub header1_size: u8,
    /// Offset 45: PPS bytes after the SPS (IDR frames).
    pub header2_size: u8,
    /// Offset 46: reserved (carried, not interpreted).
    pub reserved2: [u8; 2],
    /// Offset 48: advertised payload size.
    pub advertised_size: u32,
    /// Offset 52: reserved (carried, not interpreted).
    pub reserved3: [u8; 12],
}

impl PaveHeader {
    /// `frame_type` of an IDR frame.
    pub const FRAME_IDR: u8 = 1;
    /// `frame_type` of a non-IDR I frame.
    pub const FRAME_I: u8 = 2;
    /// `frame_type` of a P frame.
    pub const FRAME_P: u8 = 3;
    /// `codec` of H.264.
    pub const CODEC_H264: u8 = 4;

    /// Whether this is an IDR frame (carries SPS + PPS + IDR slice).
    pub fn is_idr(&self) -> bool {
        self.frame_type == Self::FRAME_IDR
    }

    /// Parse the first 64 bytes of `bytes` (signature, `header_size` ≥ 64).
    pub fn parse(bytes: &[u8]) -> Result<PaveHeader, PaveError> {
        let mut r = Reader::new(bytes);
        let signature: [u8; 4] = r.array().ok_or(PaveError::TooShort { len: bytes.len() })?;
        if signature != SIGNATURE {
            return Err(PaveError::BadSignature { found: signature });
        }
        let header = read_fields(&mut r).ok_or(PaveError::TooShort { len: bytes.len() })?;
        if usize::from(header.header_size) < HEADER_LEN {
            return Err(PaveError::HeaderSizeTooSmall {
                header_size: header.header_size,
            });
        }
        Ok(header)
    }

    /// The 64 header bytes, fields written as they are.
    pub fn encode(&self) -> [u8; HEADER_LEN] {
        let mut out = Vec::with_capacity(HEADER_LEN);
        out.extend_from_slice(&SIGNATURE);
        out.extend_from_slice(&[self.version, self.codec]);
        out.extend_from_slice(&self.header_size.to_le_bytes());
        out.extend_from_slice(&self.payload_size.to_le_bytes());
        for v in [
            self.encoded_width,
            self.encoded_height,
            self.display_width,
            self.display_height,
        ] {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out.extend_from_slice(&self.frame_number.to_le_bytes());
        out.extend_from_slice(&self.timestamp_ms.to_le_bytes());
        out.extend_from_slice(&[
            self.total_chunks,
            self.chunk_index,
            self.frame_type,
            self.control,
        ]);
        out.extend_from_slice(&self.stream_byte_position_lw.to_le_bytes());
        out.extend_from_slice(&self.stream_byte_position_uw.to_le_bytes());
        out.extend_from_slice(&self.stream_id.to_le_bytes());
        out.extend_from_slice(&[
            self.total_slices,
            self.slice_index,
            self.header1_size,
            self.header2_size,
        ]);
        out.extend_from_slice(&self.reserved2);
        out.extend_from_slice(&self.advertised_size.to_le_bytes());
        out.extend_from_slice(&self.reserved3);
        let mut header = [0u8; HEADER_LEN];
        header.copy_from_slice(&out);
        header
    }
}

/// Fields after the signature, in layout order.
fn read_fields(r: &mut Reader<'_>) -> Option<PaveHeader> {
    Some(PaveHeader {
        version: r.u8()?,
        codec: r.u8()?,
        header_size: r.u16()?,
        payload_size: r.u32()?,
        encoded_width: r.u16()?,
        encoded_height: r.u16()?,
        display_width: r.u16()?,
        display_height: r.u16()?,
        frame_number: r.u32()?,
        timestamp_ms: r.u32()?,
        total_chunks: r.u8()?,
        chunk_index: r.u8()?,
        frame_type: r.u8()?,
        control: r.u8()?,
        stream_byte_position_lw: r.u32()?,
        stream_byte_position_uw: r.u32()?,
        stream_id: r.u16()?,
        total_slices: r.u8()?,
        slice_index: r.u8()?,
        header1_size: r.u8()?,
        header2_size: r.u8()?,
        reserved2: r.array()?,
        advertised_size: r.u32()?,
        reserved3: r.array()?,
    })
}

impl Default for PaveHeader {
    /// What the drone sends for one H.264 frame of the front camera: version 2,
    /// 64-byte header, coded 640x368 displayed 640x360, one chunk, one slice,
    /// a P frame; sizes and numbers zero.
    fn default() -> Self {
        PaveHeader {
            version: 2,
            codec: Self::CODEC_H264,
            header_size: HEADER_LEN as u16,
            payload_size: 0,
            encoded_width: 640,
            encoded_height: 368,
            display_width: 640,
            display_height: 360,
            frame_number: 0,
            timestamp_ms: 0,
            total_chunks: 1,
            chunk_index: 0,
            frame_type: Self::FRAME_P,
            control: 0,
            stream_byte_position_lw: 0,
            stream_byte_position_uw: 0,
            stream_id: 0,
            total_slices: 1,
            slice_index: 0,
            header1_size: 0,
            header2_size: 0,
            reserved2: [0; 2],
            advertised_size: 0,
            reserved3: [0; 12],
        }
    }
}

/// One frame of the stream: header, the bytes between the 64-byte layout and
/// `header_size` (empty for 64-byte headers; kept, never interpreted) and the
/// payload (H.264 Annex-B).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct PaveFrame {
    /// The header.
    pub header: PaveHeader,
    /// Header bytes beyond the 64-byte layout.
    pub extra: Vec<u8>,
    /// The payload.
    pub payload: Vec<u8>,
}

impl PaveFrame {
    /// A frame with a 64-byte header whose `header_size`, `payload_size` and
    /// `advertised_size` are set from `payload`.
    pub fn new(mut header: PaveHeader, payload: Vec<u8>) -> PaveFrame {
        header.header_size = HEADER_LEN as u16;
        let len = u32::try_from(payload.len()).unwrap_or(u32::MAX);
        header.payload_size = len;
        header.advertised_size = len;
        PaveFrame {
            header,
            extra: Vec::new(),
            payload,
        }
    }

    /// The frame bytes: header, extra header bytes, payload. Fails when the
    /// header's sizes disagree with the bytes held.
    pub fn encode(&self) -> Result<Vec<u8>, PaveError> {
        let h = &self.header;
        let consistent = usize::from(h.header_size) == HEADER_LEN + self.extra.len()
            && usize::try_from(h.payload_size).ok() == Some(self.payload.len());
        if !consistent {
            return Err(PaveError::SizeMismatch {
                header_size: h.header_size,
                payload_size: h.payload_size,
                extra: self.extra.len(),
                payload: self.payload.len(),
            });
        }
        let mut out = Vec::with_capacity(usize::from(h.header_size) + self.payload.len());
        out.extend_from_slice(&h.encode());
        out.extend_from_slice(&self.extra);
        out.extend_from_slice(&self.payload);
        Ok(out)
    }
}

/// H.264 NAL unit types of an Annex-B payload, in order (the 5 low bits of the
/// byte after each `00 00 01` start code; drone.md §1.3: 7 = SPS, 8 = PPS,
/// 5 = IDR slice, 1 = P slice). Used to tell I-frames from P-frames in captures.
///
/// ```
/// use pursuit_drone::protocol::pave::nal_types;
/// assert_eq!(nal_types(&[0, 0, 0, 1, 0x67, 9, 0, 0, 1, 0x65]), [7, 5]);
/// ```
pub fn nal_types(payload: &[u8]) -> Vec<u8> {
    payload
        .windows(4)
        .filter(|w| w[..3] == [0, 0, 1])
        .map(|w| w[3] & 0x1f)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_round_trips_and_checks_signature_and_size() {
        let h = PaveHeader {
            frame_number: 42,
            frame_type: PaveHeader::FRAME_IDR,
            ..PaveHeader::default()
        };
        let bytes = h.encode();
        assert_eq!(&bytes[..4], b"PaVE");
        assert_eq!(PaveHeader::parse(&bytes), Ok(h));
        assert!(PaveHeader::parse(&bytes).unwrap().is_idr());
        assert_eq!(
            PaveHeader::parse(&bytes[..63]),
            Err(PaveError::TooShort { len: 63 })
        );
        let mut bad = bytes;
        bad[0] = b'X';
        assert!(matches!(
            PaveHeader::parse(&bad),
            Err(PaveError::BadSignature { .. })
        ));
        let small = PaveHeader {
            header_size: 60,
            ..h
        }
        .encode();
        assert_eq!(
            PaveHeader::parse(&small),
            Err(PaveError::HeaderSizeTooSmall { header_size: 60 })
        );
    }

    #[test]
    fn frame_encode_checks_sizes() {
        let mut f = PaveFrame::new(PaveHeader::default(), vec![1, 2, 3]);
        assert_eq!(f.encode().unwrap().len(), 67);
        f.payload.push(4);
        assert!(matches!(f.encode(), Err(PaveError::SizeMismatch { .. })));
    }
}
