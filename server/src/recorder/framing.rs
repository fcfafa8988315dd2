//! The blackbox's record framing (gcs.md §4): append-only, length-prefixed records, so a
//! file cut anywhere (SIGKILL, full disk) reads back up to its last complete record.
//!
//! File: the magic [`MAGIC`], then records `len: u32 LE | kind: u8 | t_us: u64 LE | payload`
//! where `len` counts kind, timestamp and payload, and `t_us` is the station's monotonic
//! clock since the recording started.

use std::io::{self, Read, Write};

/// First bytes of every blackbox file (format name and version).
pub const MAGIC: &[u8; 8] = b"PURSBB01";
/// Bytes of kind and timestamp inside `len`.
const FIXED: usize = 1 + 8;
/// Largest record accepted by the reader (a corrupt length must not allocate gigabytes).
pub const MAX_RECORD: usize = 16 * 1024 * 1024;

/// One record read back.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Record {
    /// What the payload is (see [`crate::recorder::blackbox::Kind`]).
    pub kind: u8,
    /// Monotonic µs since the recording started.
    pub t_us: u64,
    /// The payload.
    pub payload: Vec<u8>,
}

/// Why a blackbox could not be read at all (a cut tail is not an error).
#[derive(Debug, thiserror::Error)]
pub enum FramingError {
    /// The file does not start with [`MAGIC`].
    #[error("not a Pursuit blackbox (bad magic)")]
    BadMagic,
    /// Reading failed.
    #[error("blackbox read failed: {0}")]
    Io(#[from] io::Error),
}

/// Writes one record (one `write_all` of a prepared buffer, so a partial write only ever
/// leaves a cut tail).
pub fn write_record<W: Write>(w: &mut W, kind: u8, t_us: u64, payload: &[u8]) -> io::Result<()> {
    let len = u32::try_from(FIXED + payload.len())
        .map_err(|_| io::Error::new(io::ErrorKind::InvalidInput, "record too large"))?;
    let mut buf = Vec::with_capacity(4 + FIXED + payload.len());
    buf.extend_from_slice(&len.to_le_bytes());
    buf.push(kind);
    buf.extend_from_slice(&t_us.to_le_bytes());
    buf.extend_from_slice(payload);
    w.write_all(&buf)
}

/// Reads records until the end or the first incomplete one.
pub struct Reader<R: Read> {
    inner: R,
    /// Whether the file ended inside a record (a cut tail).
    pub truncated: bool,
}

impl<R: Read> Reader<R> {
    /// Checks the magic.
    pub fn new(mut inner: R) -> Result<Self, FramingError> {
        let mut magic = [0u8; 8];
        read_full(&mut inner, &mut magic)?
            .then_some(())
            .filter(|()| &magic == MAGIC)
            .ok_or(FramingError::BadMagic)?;
        Ok(Self {
            inner,
            truncated: false,
        })
    }

    /// The next complete record; `None` at the end or at a cut or corrupt tail.
    pub fn next_record(&mut self) -> Result<Option<Record>, FramingError> {
        let mut len = [0u8; 4];
        match read_some(&mut self.inner, &mut len)? {
            0 => return Ok(None),
            4 => {}
            _ => return self.cut(),
        }
        let len = u32::from_le_bytes(len) as usize;
        if !(FIXED..=MAX_RECORD).contains(&len) {
            return self.cut();
        }
        let mut body = vec![0u8; len];
        if !read_full(&mut self.inner, &mut body)? {
            return self.cut();
        }
        let mut t = [0u8; 8];
        t.copy_from_slice(&body[1..FIXED]);
        Ok(Some(Record {
            kind: body[0],
            t_us: u64::from_le_bytes(t),
            payload: body[FIXED..].to_vec(),
        }))
    }

    fn cut(&mut self) -> Result<Option<Record>, FramingError> {
        self.truncated = true;
        Ok(None)
    }
}

/// Fills `buf`; false when the input ended first.
fn read_full<R: Read>(r: &mut R, buf: &mut [u8]) -> io::Result<bool> {
    Ok(read_some(r, buf)? == buf.len())
}

/// Reads up to `buf.len()` bytes, fewer only at the end of the input.
fn read_some<R: Read>(r: &mut R, buf: &mut [u8]) -> io::Result<usize> {
    let mut got = 0;
    while got < buf.len() {
        match r.read(&mut buf[got..]) {
            Ok(0) => break,
            Ok(n) => got += n,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(got)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(records: &[(u8, u64, &[u8])]) -> Vec<u8> {
        let mut buf = MAGIC.to_vec();
        for (k, t, p) in records {
            write_record(&mut buf, *k, *t, p).unwrap();
        }
        buf
    }

    fn read_all(bytes: &[u8]) -> (Vec<Record>, bool) {
        let mut r = Reader::new(bytes).unwrap();
        let mut out = Vec::new();
        while let Some(rec) = r.next_record().unwrap() {
            out.push(rec);
        }
        (out, r.truncated)
    }

    #[test]
    fn records_round_trip_in_order() {
        let bytes = file(&[(1, 10, b"abc"), (2, 20, b""), (3, 30, &[0xff; 300])]);
        let (recs, cut) = read_all(&bytes);
        assert!(!cut);
        assert_eq!(recs.len(), 3);
        assert_eq!(
            (recs[0].kind, recs[0].t_us, &recs[0].payload[..]),
            (1, 10, &b"abc"[..])
        );
        assert_eq!((recs[1].kind, recs[1].payload.len()), (2, 0));
        assert_eq!(recs[2].payload, vec![0xff; 300]);
    }

    #[test]
    fn a_cut_anywhere_reads_back_every_complete_record() {
        let bytes = file(&[(1, 1, b"first"), (2, 2, b"second record")]);
        let first_end = MAGIC.len() + 4 + FIXED + 5;
        for cut in MAGIC.len()..bytes.len() {
            let (recs, truncated) = read_all(&bytes[..cut]);
            let want = usize::from(cut >= first_end);
            assert_eq!(recs.len(), want, "cut at {cut}");
            assert_eq!(
                truncated,
                cut != MAGIC.len() && cut != first_end,
                "cut at {cut}"
            );
        }
        assert_eq!(read_all(&bytes).0.len(), 2);
    }

    #[test]
    fn a_corrupt_length_stops_the_reader_and_bad_magic_is_refused() {
        let mut bytes = file(&[(1, 1, b"ok")]);
        bytes.extend_from_slice(&u32::MAX.to_le_bytes());
        bytes.extend_from_slice(&[0u8; 32]);
        let (recs, truncated) = read_all(&bytes);
        assert_eq!(recs.len(), 1);
        assert!(truncated);
        assert!(matches!(
            Reader::new(&b"NOTMAGIC...."[..]),
            Err(FramingError::BadMagic)
        ));
        assert!(matches!(
            Reader::new(&b"PU"[..]),
            Err(FramingError::BadMagic)
        ));
    }
}
