//! A recording's `manifest.json` (gcs.md §4): id, start/stop time, drone, duration and the
//! files with their sizes. It is rewritten atomically (temp file + rename) so a reader, or a
//! station killed mid-write, only ever sees a whole manifest.

use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// File name of the manifest inside a recording folder.
pub const MANIFEST: &str = "manifest.json";

/// One file of a recording.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct FileEntry {
    /// File name inside the recording folder.
    pub name: String,
    /// Size, bytes.
    pub bytes: u64,
}

/// The manifest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct Manifest {
    /// The recording id (its folder name, see [`valid_id`]).
    pub id: String,
    /// Start, ms since the Unix epoch.
    pub started_unix_ms: u64,
    /// Stop, ms since the Unix epoch; `None` while recording (or after a crash).
    pub stopped_unix_ms: Option<u64>,
    /// The drone: `sim` or its IP address.
    pub drone: String,
    /// Length, s (up to the last manifest rewrite while recording).
    pub duration_s: f64,
    /// Loop ticks recorded (trajectory rows, blackbox decisions).
    pub ticks: u64,
    /// Annotated video frames written.
    pub video_frames: u64,
    /// Raw H.264 frames written.
    pub raw_frames: u64,
    /// Events the recorder had to drop (its queue was full).
    pub dropped: u64,
    /// Whether the recording ended on a write error (e.g. a full disk).
    pub error: Option<String>,
    /// The files, with their sizes at the last rewrite.
    pub files: Vec<FileEntry>,
}

impl Manifest {
    /// The manifest of a recording that has just started: nothing counted, no files, no stop
    /// time yet (a reader then knows it is still running, or that the station died).
    pub fn started(id: String, started_unix_ms: u64, drone: String) -> Manifest {
        Manifest {
            id,
            started_unix_ms,
            stopped_unix_ms: None,
            drone,
            duration_s: 0.0,
            ticks: 0,
            video_frames: 0,
            raw_frames: 0,
            dropped: 0,
            error: None,
            files: Vec::new(),
        }
    }

    /// Reads `dir/manifest.json`.
    pub fn load(dir: &Path) -> std::io::Result<Manifest> {
        let text = std::fs::read(dir.join(MANIFEST))?;
        serde_json::from_slice(&text).map_err(std::io::Error::other)
    }

    /// Refreshes `files` from the folder's contents (the manifest itself excluded).
    pub fn scan_files(&mut self, dir: &Path) -> std::io::Result<()> {
        let mut files = Vec::new();
        for entry in std::fs::read_dir(dir)? {
            let entry = entry?;
            let name = entry.file_name().to_string_lossy().into_owned();
            if name == MANIFEST || name.starts_with('.') || !entry.file_type()?.is_file() {
                continue;
            }
            files.push(FileEntry {
                name,
                bytes: entry.metadata()?.len(),
            });
        }
        files.sort_by(|a, b| a.name.cmp(&b.name));
        self.files = files;
        Ok(())
    }

    /// Writes `dir/manifest.json` atomically: a temp file, fsync, rename.
    pub fn store(&self, dir: &Path) -> std::io::Result<()> {
        let tmp: PathBuf = dir.join(".manifest.json.tmp");
        let json = serde_json::to_vec_pretty(self).map_err(std::io::Error::other)?;
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(&json)?;
        f.sync_all()?;
        std::fs::rename(&tmp, dir.join(MANIFEST))
    }
}

/// [`valid_id`] as a regular expression (the API document declares it; a test checks they agree).
pub const ID_PATTERN: &str = "^[A-Za-z0-9_][A-Za-z0-9_-]{0,63}$";

/// [`valid_file_name`] as a regular expression, with a length of 1–64 declared beside it: an
/// alphanumeric first, then no two dots in a row.
pub const FILE_PATTERN: &str = "^[A-Za-z0-9](\\.?[A-Za-z0-9_-])*\\.?$";

/// Whether `id` may name a recording folder: 1–64 of `[A-Za-z0-9_-]`, not starting with `-`
/// (no `.`, so no `..`, no `/`, no hidden folders; gcs.md §5 bad input changes nothing).
pub fn valid_id(id: &str) -> bool {
    (1..=64).contains(&id.len())
        && !id.starts_with('-')
        && id
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-')
}

/// Whether `name` may name a file inside a recording: 1–64 of `[A-Za-z0-9_.-]`, starting
/// with a letter or digit and with no `..` (so never `..`, never hidden, never a path).
pub fn valid_file_name(name: &str) -> bool {
    (1..=64).contains(&name.len())
        && name.as_bytes()[0].is_ascii_alphanumeric()
        && !name.contains("..")
        && name
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'_' | b'-' | b'.'))
}

/// An id for a recording started at `unix_ms` (UTC, sortable): `YYYYMMDD-HHMMSS-mmm`.
pub fn id_for(unix_ms: u64) -> String {
    let secs = unix_ms / 1000;
    let (days, rem) = (secs / 86_400, secs % 86_400);
    let (y, m, d) = civil_from_days(days as i64);
    format!(
        "{y:04}{m:02}{d:02}-{:02}{:02}{:02}-{:03}",
        rem / 3600,
        rem / 60 % 60,
        rem % 60,
        unix_ms % 1000
    )
}

/// Gregorian date of a day count since 1970-01-01 (H. Hinnant's `civil_from_days`).
fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = (if mp < 10 { mp + 3 } else { mp - 9 }) as u32;
    (yoe + era * 400 + i64::from(m <= 2), m, d)
}

/// Now, ms since the Unix epoch.
pub fn unix_ms_now() -> u64 {
    crate::clock::unix_now().as_millis() as u64
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn the_patterns_and_the_checks_agree(s in "[a-zA-Z0-9_./-]{0,70}") {
            let id = regex::Regex::new(ID_PATTERN).unwrap();
            prop_assert_eq!(id.is_match(&s), valid_id(&s), "id {:?}", s);
            let file = regex::Regex::new(FILE_PATTERN).unwrap();
            let by_pattern = file.is_match(&s) && (1..=64).contains(&s.len());
            prop_assert_eq!(by_pattern, valid_file_name(&s), "file {:?}", s);
        }
    }

    #[test]
    fn ids_and_file_names_are_strict() {
        for ok in ["20261220-164210-001", "a", "rec_1-b"] {
            assert!(valid_id(ok), "{ok}");
        }
        for bad in [
            "",
            "..",
            ".",
            "a/b",
            "a\\b",
            "-x",
            "a.b",
            "ü",
            &"x".repeat(65),
            "a b",
        ] {
            assert!(!valid_id(bad), "{bad:?}");
        }
        for ok in ["video.mp4", "trajectory.csv", "map.png", "blackbox.bin"] {
            assert!(valid_file_name(ok), "{ok}");
        }
        for bad in [
            "", "..", "../x", ".hidden", "a/b", "a..b", "x%2f", "a\0", "-x",
        ] {
            assert!(!valid_file_name(bad), "{bad:?}");
        }
    }

    #[test]
    fn ids_sort_by_time_and_read_as_utc() {
        assert_eq!(id_for(0), "19700101-000000-000");
        assert_eq!(id_for(1_797_784_930_123), "20261220-164210-123");
        assert!(id_for(1_000_000) < id_for(2_000_000));
    }

    #[test]
    fn the_manifest_is_rewritten_whole_and_lists_the_files() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("a.csv"), b"12345").unwrap();
        std::fs::write(dir.path().join("b.bin"), b"1").unwrap();
        let mut m = Manifest::started("x".into(), 1, "sim".into());
        m.scan_files(dir.path()).unwrap();
        m.store(dir.path()).unwrap();
        m.stopped_unix_ms = Some(9);
        m.store(dir.path()).unwrap();
        let back = Manifest::load(dir.path()).unwrap();
        assert_eq!(back, m);
        let bytes: Vec<_> = back.files.iter().map(|f| f.bytes).collect();
        assert_eq!(bytes, [5, 1], "each file's size as scanned");
        let names: Vec<_> = back.files.iter().map(|f| f.name.as_str()).collect();
        assert_eq!(names, ["a.csv", "b.bin"]);
        assert!(!dir.path().join(".manifest.json.tmp").exists());
    }
}
