//! Streaming PaVE de-framer: TCP bytes in any chunking → frames. Skips
//! `header_size` (not a fixed 64) and, after garbage or a bad header, scans for
//! the next `PaVE` signature (drone.md §1.3).

use serde::{Deserialize, Serialize};

use super::{PaveFrame, PaveHeader, HEADER_LEN, SIGNATURE};
use crate::protocol::error::PaveError;

/// Tunables of the de-framer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct DeframerConfig {
    /// Largest `payload_size` accepted, bytes; a larger one is treated as a
    /// corrupt header (bounds memory on a bad stream). Real 640x360 IDR frames
    /// are ~20 KB.
    pub max_payload: usize,
}

impl Default for DeframerConfig {
    fn default() -> Self {
        DeframerConfig {
            max_payload: 1 << 20,
        }
    }
}

/// Buffers stream bytes and yields complete frames.
#[derive(Debug, Clone, Default)]
pub struct Deframer {
    config: DeframerConfig,
    buf: Vec<u8>,
    /// Garbage skipped since the last reported resync.
    pending_skip: usize,
    /// Garbage skipped in total.
    garbage: u64,
}

impl Deframer {
    /// A de-framer with the given tunables.
    pub fn new(config: DeframerConfig) -> Self {
        Deframer {
            config,
            ..Deframer::default()
        }
    }

    /// Append stream bytes.
    pub fn push(&mut self, bytes: &[u8]) {
        self.buf.extend_from_slice(bytes);
    }

    /// Bytes buffered and not yet part of a yielded frame.
    pub fn buffered(&self) -> usize {
        self.buf.len()
    }

    /// Bytes skipped as garbage so far.
    pub fn garbage_bytes(&self) -> u64 {
        self.garbage
    }

    /// Every item available from the bytes pushed so far.
    pub fn frames(&mut self) -> impl Iterator<Item = Result<PaveFrame, PaveError>> + '_ {
        std::iter::from_fn(move || self.next_frame())
    }

    /// The next complete frame, or an error for skipped garbage
    /// ([`PaveError::Resync`]) or a corrupt header (its signature is then
    /// skipped so the next call resynchronises); `None` = need more bytes.
    pub fn next_frame(&mut self) -> Option<Result<PaveFrame, PaveError>> {
        if !self.seek_signature() {
            return None;
        }
        if self.pending_skip > 0 {
            let skipped = std::mem::take(&mut self.pending_skip);
            return Some(Err(PaveError::Resync { skipped }));
        }
        if self.buf.len() < HEADER_LEN {
            return None;
        }
        let header = match self.checked_header() {
            Ok(h) => h,
            Err(e) => {
                self.buf.drain(..SIGNATURE.len());
                return Some(Err(e));
            }
        };
        let header_size = usize::from(header.header_size);
        let total = header_size.saturating_add(header.payload_size as usize);
        if self.buf.len() < total {
            return None;
        }
        let extra = self.buf[HEADER_LEN..header_size].to_vec();
        let payload = self.buf[header_size..total].to_vec();
        self.buf.drain(..total);
        Some(Ok(PaveFrame {
            header,
            extra,
            payload,
        }))
    }

    /// Drop bytes before the first signature; true when one starts the buffer.
    /// Keeps a tail that could be the start of a signature split across pushes.
    fn seek_signature(&mut self) -> bool {
        let found = self
            .buf
            .windows(SIGNATURE.len())
            .position(|w| w == SIGNATURE);
        let skip = found.unwrap_or_else(|| self.buf.len().saturating_sub(SIGNATURE.len() - 1));
        if skip > 0 {
            self.buf.drain(..skip);
            self.pending_skip += skip;
            self.garbage += skip as u64;
        }
        found.is_some()
    }

    /// The header at the buffer start, checked against the payload limit.
    fn checked_header(&self) -> Result<PaveHeader, PaveError> {
        let header = PaveHeader::parse(&self.buf)?;
        if header.payload_size as usize > self.config.max_payload {
            return Err(PaveError::PayloadTooLarge {
                payload_size: header.payload_size,
                max: self.config.max_payload,
            });
        }
        Ok(header)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(n: u32, len: usize) -> Vec<u8> {
        PaveFrame::new(
            PaveHeader {
                frame_number: n,
                ..PaveHeader::default()
            },
            vec![n as u8; len],
        )
        .encode()
        .unwrap()
    }

    #[test]
    fn byte_by_byte_gives_the_same_frames() {
        let stream = [frame(1, 10), frame(2, 0), frame(3, 300)].concat();
        let mut d = Deframer::default();
        let mut numbers = Vec::new();
        for b in &stream {
            d.push(std::slice::from_ref(b));
            numbers.extend(d.frames().map(|f| f.unwrap().header.frame_number));
        }
        assert_eq!(numbers, [1, 2, 3]);
        assert_eq!(d.buffered(), 0);
        assert_eq!(d.garbage_bytes(), 0);
    }

    #[test]
    fn resyncs_after_garbage_and_corrupt_headers() {
        let mut corrupt = frame(9, 5);
        corrupt[6] = 10; // header_size 10 < 64
        let stream = [
            b"xxPaV".to_vec(),
            frame(1, 4),
            corrupt,
            b"zz".to_vec(),
            frame(2, 4),
        ]
        .concat();
        let mut d = Deframer::default();
        d.push(&stream);
        let items: Vec<_> = d.frames().collect();
        assert_eq!(items[0], Err(PaveError::Resync { skipped: 5 }));
        assert_eq!(items[1].as_ref().map(|f| f.header.frame_number), Ok(1));
        assert_eq!(
            items[2],
            Err(PaveError::HeaderSizeTooSmall { header_size: 10 })
        );
        assert_eq!(
            items[3],
            Err(PaveError::Resync {
                skipped: 60 + 5 + 2
            })
        );
        assert_eq!(items[4].as_ref().map(|f| f.header.frame_number), Ok(2));
        assert_eq!(items.len(), 5);
    }

    #[test]
    fn oversized_payload_is_rejected_not_buffered() {
        let mut d = Deframer::new(DeframerConfig { max_payload: 100 });
        d.push(&frame(1, 101));
        assert!(matches!(
            d.next_frame(),
            Some(Err(PaveError::PayloadTooLarge {
                payload_size: 101,
                max: 100
            }))
        ));
    }
}
