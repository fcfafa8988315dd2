//! `[recordings]` (gcs.md §4): where recordings go, whether every flight is recorded, and the
//! disk budget.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// `[recordings]` of the station configuration (env `PURSUIT_RECORDINGS__<KEY>`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RecordingsConfig {
    /// Folder of the recordings; `recordings/` inside `server.data_dir` when absent.
    pub dir: Option<PathBuf>,
    /// Record every flight from take-off to landing (video, trajectory and blackbox).
    pub auto: bool,
    /// Disk budget of all recordings, MB; the oldest finished ones are deleted first, never
    /// the running one (0 = no limit).
    pub max_total_mb: u64,
    /// Events queued for the recorder thread; when full an event is dropped and counted (the
    /// loop never waits on the disk).
    pub queue: usize,
    /// The CSV and blackbox are flushed at least this often, ms.
    pub flush_ms: u64,
    /// Target length of one fMP4 fragment, ms: a crash loses at most this much video.
    pub fragment_ms: u32,
    /// Bit rate of the annotated video's H.264, bit/s.
    pub annotated_bitrate_bps: u32,
}

impl Default for RecordingsConfig {
    fn default() -> Self {
        Self {
            dir: None,
            auto: false,
            max_total_mb: 4096,
            queue: 512,
            flush_ms: 500,
            fragment_ms: 1000,
            annotated_bitrate_bps: 1_500_000,
        }
    }
}

impl RecordingsConfig {
    /// The recordings folder for the station's data dir.
    pub fn dir_in(&self, data_dir: &Path) -> PathBuf {
        self.dir
            .clone()
            .unwrap_or_else(|| data_dir.join("recordings"))
    }

    /// The budget in bytes (`None` = unlimited).
    pub fn max_total_bytes(&self) -> Option<u64> {
        (self.max_total_mb > 0).then(|| self.max_total_mb.saturating_mul(1024 * 1024))
    }
}
