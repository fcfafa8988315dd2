//! The messages already handled (gcs.md §3 "duplicate delivery does not trigger twice"): one
//! JSON line per message key in `<data_dir>/mail-seen.jsonl`, fsync'd before the message is
//! deleted / flagged on the server, so neither a second delivery nor a restart between
//! processing and deletion triggers twice.
//!
//! The key is the Message-ID, or the SHA-256 of the raw bytes for a message without one.
//! POP3 messages left on the server are also remembered by their UIDL so they are not fetched
//! again at every poll.

use std::collections::HashSet;
use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

/// The file name under the data directory.
pub const FILE_NAME: &str = "mail-seen.jsonl";

/// One line of the file.
#[derive(Debug, Serialize, Deserialize)]
struct Line {
    key: String,
    /// Unix time it was recorded, s (for a person reading the file).
    t: u64,
}

/// The persistent set of handled message keys.
#[derive(Debug)]
pub struct SeenStore {
    path: PathBuf,
    keys: HashSet<String>,
    file: File,
}

impl SeenStore {
    /// Opens (or creates) the store in `dir`; unreadable lines (a torn last write) are skipped.
    pub fn open(dir: &Path) -> std::io::Result<SeenStore> {
        std::fs::create_dir_all(dir)?;
        let path = dir.join(FILE_NAME);
        let mut keys = HashSet::new();
        let mut torn = false;
        if let Ok(f) = File::open(&path) {
            for line in BufReader::new(f).split(b'\n') {
                let line = line?;
                match serde_json::from_slice::<Line>(&line) {
                    Ok(l) => {
                        keys.insert(l.key);
                    }
                    Err(_) => torn = !line.is_empty(),
                }
            }
        }
        let mut file = OpenOptions::new().create(true).append(true).open(&path)?;
        if torn {
            // End a torn last line so the next record starts on a line of its own.
            file.write_all(b"\n")?;
        }
        Ok(SeenStore { path, keys, file })
    }

    /// Whether `key` was recorded.
    pub fn contains(&self, key: &str) -> bool {
        self.keys.contains(key)
    }

    /// Records `key` and syncs it to disk before returning.
    pub fn record(&mut self, key: &str) -> std::io::Result<()> {
        if self.keys.contains(key) {
            return Ok(());
        }
        let t = crate::clock::unix_now().as_secs();
        let mut line = serde_json::to_string(&Line {
            key: key.to_owned(),
            t,
        })
        .map_err(std::io::Error::other)?;
        line.push('\n');
        self.file.write_all(line.as_bytes())?;
        self.file.sync_data()?;
        self.keys.insert(key.to_owned());
        Ok(())
    }

    /// The file behind the store.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// The key of a message: `id:<Message-ID>`, else `sha256:<hex of the raw bytes>`.
pub fn message_key(message_id: Option<&str>, raw: &[u8]) -> String {
    match message_id {
        Some(id) => format!("id:{id}"),
        None => {
            let digest = Sha256::digest(raw);
            let hex: String = digest.iter().map(|b| format!("{b:02x}")).collect();
            format!("sha256:{hex}")
        }
    }
}

/// The key of a POP3 message left on the server.
pub fn uidl_key(uidl: &str) -> String {
    format!("uidl:{uidl}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_survive_a_reopen() {
        let dir = tempfile::tempdir().unwrap();
        let mut s = SeenStore::open(dir.path()).unwrap();
        assert!(!s.contains("id:a@b"));
        s.record("id:a@b").unwrap();
        s.record("id:a@b").unwrap();
        assert!(s.contains("id:a@b"));
        drop(s);
        let text = std::fs::read_to_string(dir.path().join(FILE_NAME)).unwrap();
        assert_eq!(text.lines().count(), 1, "recorded once: {text}");
        let s = SeenStore::open(dir.path()).unwrap();
        assert!(s.contains("id:a@b"));
        assert!(!s.contains("id:other"));
    }

    #[test]
    fn a_torn_line_is_skipped() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(
            dir.path().join(FILE_NAME),
            "{\"key\":\"id:x\",\"t\":1}\n{\"key\":\"id:y\",\"t",
        )
        .unwrap();
        let mut s = SeenStore::open(dir.path()).unwrap();
        assert!(s.contains("id:x") && !s.contains("id:y"));
        s.record("id:z").unwrap();
        assert!(SeenStore::open(dir.path()).unwrap().contains("id:z"));
    }

    #[test]
    fn message_keys() {
        assert_eq!(message_key(Some("m@x"), b"raw"), "id:m@x");
        let a = message_key(None, b"raw");
        assert!(a.starts_with("sha256:") && a.len() == 7 + 64);
        assert_eq!(a, message_key(None, b"raw"));
        assert_ne!(a, message_key(None, b"raw2"));
    }
}
