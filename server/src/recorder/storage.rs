//! The recordings folder: listing the recordings and keeping them under `max_total_mb`
//! (gcs.md §4): the oldest finished recordings are deleted first, never the running one.

use std::path::{Path, PathBuf};

use super::manifest::{valid_id, Manifest};

/// The recordings under `root`, oldest first (folders without a readable manifest skipped).
pub fn list(root: &Path) -> Vec<Manifest> {
    let Ok(entries) = std::fs::read_dir(root) else {
        return Vec::new();
    };
    let mut out: Vec<Manifest> = entries
        .filter_map(Result::ok)
        .filter(|e| e.file_type().is_ok_and(|t| t.is_dir()))
        .filter(|e| valid_id(&e.file_name().to_string_lossy()))
        .filter_map(|e| Manifest::load(&e.path()).ok())
        .collect();
    out.sort_by(|a, b| (a.started_unix_ms, &a.id).cmp(&(b.started_unix_ms, &b.id)));
    out
}

/// Bytes a recording folder holds on disk (every file, whatever the manifest says).
pub fn folder_bytes(dir: &Path) -> u64 {
    std::fs::read_dir(dir)
        .map(|it| {
            it.filter_map(Result::ok)
                .filter_map(|e| e.metadata().ok())
                .filter(|m| m.is_file())
                .map(|m| m.len())
                .sum()
        })
        .unwrap_or(0)
}

/// Deletes the oldest recordings other than `running` until all of them fit in `max_bytes`;
/// returns the ids deleted.
pub fn enforce_cap(root: &Path, max_bytes: u64, running: Option<&str>) -> Vec<String> {
    let recordings = list(root);
    let sizes: Vec<(String, PathBuf, u64)> = recordings
        .into_iter()
        .map(|m| {
            let dir = root.join(&m.id);
            let bytes = folder_bytes(&dir);
            (m.id, dir, bytes)
        })
        .collect();
    let mut total: u64 = sizes.iter().map(|s| s.2).sum();
    let mut deleted = Vec::new();
    for (id, dir, bytes) in sizes {
        if total <= max_bytes {
            break;
        }
        if Some(id.as_str()) == running {
            continue;
        }
        match std::fs::remove_dir_all(&dir) {
            Ok(()) => {
                total = total.saturating_sub(bytes);
                deleted.push(id);
            }
            Err(e) => tracing::warn!("cannot delete recording {id}: {e}"),
        }
    }
    deleted
}

#[cfg(test)]
mod tests {
    use super::*;

    fn recording(root: &Path, id: &str, started: u64, bytes: usize) {
        let dir = root.join(id);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("data.bin"), vec![0u8; bytes]).unwrap();
        let m = Manifest {
            stopped_unix_ms: Some(started + 1),
            ..Manifest::started(id.into(), started, "sim".into())
        };
        m.store(&dir).unwrap();
    }

    #[test]
    fn the_oldest_go_first_and_the_running_one_never() {
        let root = tempfile::tempdir().unwrap();
        recording(root.path(), "a", 1, 10_000);
        recording(root.path(), "b", 2, 10_000);
        recording(root.path(), "c", 3, 10_000);
        std::fs::create_dir(root.path().join("not..valid")).unwrap();
        let ids: Vec<_> = list(root.path()).into_iter().map(|m| m.id).collect();
        assert_eq!(ids, ["a", "b", "c"]);
        // Room for about two: the oldest, which is running, stays; the next oldest goes.
        let deleted = enforce_cap(root.path(), 21_000, Some("a"));
        assert_eq!(deleted, ["b"]);
        let ids: Vec<_> = list(root.path()).into_iter().map(|m| m.id).collect();
        assert_eq!(ids, ["a", "c"]);
        assert!(enforce_cap(root.path(), 1_000_000, None).is_empty());
        assert_eq!(enforce_cap(root.path(), 0, Some("c")), ["a"]);
    }
}
