//! The typed layout of a navdata option block (drone.md §1.2), apart from the option table so
//! that the block types (demo, time, raw measures, GPS) and the table that lists them do not
//! import each other.

/// A block type with a typed layout: how it reads from and writes to its payload.
pub trait Block: Sized {
    /// The option tag.
    const TAG: u16;
    /// Payload bytes (after the 4-byte header) the typed fields occupy.
    const FIELDS: usize;
    /// Read the fields from the start of `payload` (`None` if too short).
    fn read(payload: &[u8]) -> Option<Self>;
    /// Append the fields (exactly [`Block::FIELDS`] bytes).
    fn write(&self, out: &mut Vec<u8>);
}
