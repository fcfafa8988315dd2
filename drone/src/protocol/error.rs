//! Typed errors of the three decoders. Every malformed input maps to one of
//! these; nothing in the codec panics on outside bytes.

use thiserror::Error;

/// Why an AT command datagram (drone.md §1.1) was rejected. A rejected
/// datagram is rejected whole: none of its commands should be acted on.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum AtError {
    /// Longer than the 1024-byte datagram cap of §1.1.
    #[error("AT datagram of {len} bytes exceeds the {max}-byte cap")]
    TooLong {
        /// Datagram length.
        len: usize,
        /// The cap.
        max: usize,
    },
    /// A command contains bytes that are not UTF-8 text.
    #[error("AT command {index} is not text")]
    NotText {
        /// Index of the command in the datagram.
        index: usize,
    },
    /// A command does not start with `AT*NAME=`.
    #[error("AT command {index} is malformed (expected `AT*NAME=SEQ`): {text:?}")]
    Malformed {
        /// Index of the command in the datagram.
        index: usize,
        /// The offending text (truncated to 64 characters).
        text: String,
    },
    /// The sequence number is not a decimal `u32`.
    #[error("AT*{command}: bad sequence number {value:?}")]
    BadSequence {
        /// Command name.
        command: String,
        /// The text found.
        value: String,
    },
    /// A known command has the wrong number of arguments.
    #[error("AT*{command}: expected {expected} arguments after the sequence number, got {got}")]
    ArgCount {
        /// Command name.
        command: String,
        /// Arguments the command takes.
        expected: usize,
        /// Arguments found.
        got: usize,
    },
    /// A numeric argument is not a decimal 32-bit integer.
    #[error("AT*{command}: argument {index} is not a 32-bit integer: {value:?}")]
    BadInteger {
        /// Command name.
        command: String,
        /// Argument position (0 = first after the sequence number).
        index: usize,
        /// The text found.
        value: String,
    },
    /// A quoted string argument has no closing quote.
    #[error("AT*{command}: unterminated quoted string")]
    UnterminatedQuote {
        /// Command name.
        command: String,
    },
}

/// Why a navdata datagram (drone.md §1.2) was rejected.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum NavdataError {
    /// Shorter than the fixed 16-byte header plus the 8-byte checksum block.
    #[error("navdata of {len} bytes is shorter than the 24-byte minimum")]
    TooShort {
        /// Datagram length.
        len: usize,
    },
    /// The first word is not 0x55667788.
    #[error("navdata header is {found:#010x}, expected 0x55667788")]
    BadHeader {
        /// The word found.
        found: u32,
    },
    /// An option block's size is below its own 4-byte header (size 0 included).
    #[error("navdata option tag {tag} at byte {offset} has size {size} (< 4)")]
    OptionTooSmall {
        /// Option tag.
        tag: u16,
        /// Byte offset of the block.
        offset: usize,
        /// Declared size.
        size: u16,
    },
    /// An option block runs past the end of the datagram.
    #[error("navdata option tag {tag} at byte {offset} has size {size} but only {remaining} bytes remain")]
    OptionOverrun {
        /// Option tag.
        tag: u16,
        /// Byte offset of the block.
        offset: usize,
        /// Declared size.
        size: u16,
        /// Bytes left from the block start.
        remaining: usize,
    },
    /// The datagram ends without the checksum block (tag 0xFFFF).
    #[error("navdata has no checksum block")]
    MissingChecksum,
    /// The checksum block's size is not 8.
    #[error("navdata checksum block has size {size}, expected 8")]
    BadChecksumSize {
        /// Declared size.
        size: u16,
    },
    /// The stored checksum differs from the byte sum.
    #[error("navdata checksum mismatch: stored {stored}, computed {computed}")]
    ChecksumMismatch {
        /// Value in the packet.
        stored: u32,
        /// Byte sum of everything before the checksum block.
        computed: u32,
    },
    /// Bytes follow the checksum block.
    #[error("{count} bytes follow the navdata checksum block")]
    TrailingBytes {
        /// How many.
        count: usize,
    },
    /// A typed option block is shorter than its fields.
    #[error("navdata option tag {tag} has size {size}, too small for its {needed}-byte layout")]
    BlockTooShort {
        /// Option tag.
        tag: u16,
        /// Declared size.
        size: usize,
        /// Size its decoded fields need.
        needed: usize,
    },
    /// An option cannot be encoded: payload too large for a `u16` size.
    #[error("navdata option tag {tag} has {len} payload bytes, more than a u16 size allows")]
    OptionTooLarge {
        /// Option tag.
        tag: u16,
        /// Payload length.
        len: usize,
    },
    /// An option uses the checksum tag 0xFFFF, which only the encoder may write.
    #[error("navdata option uses the reserved checksum tag 0xFFFF")]
    ReservedTag,
}

/// Why a PaVE header or frame (drone.md §1.3) was rejected.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum PaveError {
    /// Fewer than the 64 header bytes.
    #[error("PaVE header needs 64 bytes, got {len}")]
    TooShort {
        /// Bytes available.
        len: usize,
    },
    /// The first four bytes are not `PaVE`.
    #[error("PaVE signature missing (found {found:02x?})")]
    BadSignature {
        /// The four bytes found.
        found: [u8; 4],
    },
    /// `header_size` is below 64.
    #[error("PaVE header_size {header_size} is below 64")]
    HeaderSizeTooSmall {
        /// Declared header size.
        header_size: u16,
    },
    /// `payload_size` exceeds the de-framer's configured limit.
    #[error("PaVE payload_size {payload_size} exceeds the {max}-byte limit")]
    PayloadTooLarge {
        /// Declared payload size.
        payload_size: u32,
        /// Configured limit.
        max: usize,
    },
    /// A frame's header sizes disagree with its bytes (encoder input).
    #[error("PaVE frame inconsistent: header_size {header_size} / payload_size {payload_size} vs {extra} extra header bytes and {payload} payload bytes")]
    SizeMismatch {
        /// Declared header size.
        header_size: u16,
        /// Declared payload size.
        payload_size: u32,
        /// Extra header bytes held by the frame.
        extra: usize,
        /// Payload bytes held by the frame.
        payload: usize,
    },
    /// The de-framer skipped bytes that were not part of any frame before it
    /// found the next `PaVE` signature.
    #[error("PaVE stream resynchronised after skipping {skipped} bytes")]
    Resync {
        /// Bytes skipped.
        skipped: usize,
    },
}
