//! Authentication of the station (gcs.md §5).
//!
//! One access token guards everything but `/api/health`, `/api/login` and the
//! static UI. It comes from `--token` / `PURSUIT_TOKEN`, else from the token
//! file in the data directory, which is generated (0600) at the first start.
//! Browsers cannot put an `Authorization` header on an MJPEG `<img>` or on the
//! WebSocket handshake, so `POST /api/login` trades the token for an HttpOnly,
//! SameSite=Strict session cookie; scripts may send `Authorization: Bearer`.
//! Every comparison is constant-time (`subtle`).

use std::collections::VecDeque;
use std::fs;
use std::io::Write;
use std::os::unix::fs::{DirBuilderExt, OpenOptionsExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use rand::rngs::OsRng;
use rand::Rng;
use subtle::ConstantTimeEq;

/// Name of the session cookie set by `POST /api/login`.
pub const SESSION_COOKIE: &str = "pursuit_session";
/// File name of the generated token inside the data directory.
pub const TOKEN_FILE: &str = "token";
/// Length of a generated token: 24 symbols of 32 = 120 bits, short enough to type on a phone.
const TOKEN_LEN: usize = 24;
/// Unambiguous symbols of generated tokens (no 0/O, 1/l/I).
const TOKEN_ALPHABET: &[u8] = b"abcdefghjkmnpqrstuvwxyz23456789";
/// Most sessions remembered at once; the oldest is forgotten first.
const MAX_SESSIONS: usize = 256;
/// Shortest token accepted from the user (flag, environment or file).
const MIN_TOKEN_LEN: usize = 8;

/// Why no token could be established.
#[derive(Debug, thiserror::Error)]
pub enum AuthError {
    /// The token given or stored is unusable.
    #[error("the access token from {source_name} must be at least {MIN_TOKEN_LEN} visible characters without spaces")]
    WeakToken {
        /// Where the token came from.
        source_name: String,
    },
    /// The data directory or token file could not be read or written.
    #[error("token file {path}: {err}")]
    Io {
        /// The file or directory concerned.
        path: PathBuf,
        /// The OS error.
        err: std::io::Error,
    },
}

/// Where the token in use came from (printed at every start).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum TokenSource {
    /// `--token` or `PURSUIT_TOKEN`.
    Given,
    /// Read from the token file of an earlier start.
    Stored(PathBuf),
    /// Generated now and written to this file.
    Generated(PathBuf),
}

/// The token in use and where it came from.
#[derive(Clone, PartialEq, Eq)]
pub struct ResolvedToken {
    /// The secret itself.
    pub token: String,
    /// Its origin.
    pub source: TokenSource,
}

impl std::fmt::Debug for ResolvedToken {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ResolvedToken")
            .field("token", &"<redacted>")
            .field("source", &self.source)
            .finish()
    }
}

/// Picks the token: `given` if any, else the stored file, else a new one written 0600.
pub fn resolve_token(given: Option<String>, data_dir: &Path) -> Result<ResolvedToken, AuthError> {
    if let Some(token) = given {
        check_strength(&token, "--token / PURSUIT_TOKEN")?;
        return Ok(ResolvedToken {
            token,
            source: TokenSource::Given,
        });
    }
    let path = data_dir.join(TOKEN_FILE);
    let io = |err| AuthError::Io {
        path: path.clone(),
        err,
    };
    match fs::read_to_string(&path) {
        Ok(text) => {
            let token = text.trim().to_owned();
            check_strength(&token, &path.display().to_string())?;
            fs::set_permissions(&path, fs::Permissions::from_mode(0o600)).map_err(io)?;
            Ok(ResolvedToken {
                token,
                source: TokenSource::Stored(path),
            })
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            fs::DirBuilder::new()
                .recursive(true)
                .mode(0o700)
                .create(data_dir)
                .map_err(io)?;
            let token = generate_token();
            let mut file = fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .mode(0o600)
                .open(&path)
                .map_err(io)?;
            writeln!(file, "{token}").map_err(io)?;
            Ok(ResolvedToken {
                token,
                source: TokenSource::Generated(path),
            })
        }
        Err(e) => Err(io(e)),
    }
}

fn check_strength(token: &str, source_name: &str) -> Result<(), AuthError> {
    let visible = token.chars().all(|c| c.is_ascii_graphic());
    if token.len() < MIN_TOKEN_LEN || !visible {
        return Err(AuthError::WeakToken {
            source_name: source_name.to_owned(),
        });
    }
    Ok(())
}

fn generate_token() -> String {
    (0..TOKEN_LEN)
        .map(|_| TOKEN_ALPHABET[OsRng.gen_range(0..TOKEN_ALPHABET.len())] as char)
        .collect()
}

/// The station's verifier: the token and the sessions it opened.
pub struct Auth {
    token: String,
    sessions: Mutex<VecDeque<String>>,
}

impl Auth {
    /// A verifier for `token`.
    pub fn new(token: String) -> Self {
        Self {
            token,
            sessions: Mutex::new(VecDeque::new()),
        }
    }

    /// Constant-time check of a presented token.
    pub fn token_matches(&self, presented: &str) -> bool {
        bool::from(presented.as_bytes().ct_eq(self.token.as_bytes()))
    }

    /// Opens a session for a correct token; `None` (and nothing stored) otherwise.
    pub fn login(&self, presented: &str) -> Option<String> {
        if !self.token_matches(presented) {
            return None;
        }
        let id: String = (0..32)
            .map(|_| format!("{:02x}", OsRng.gen::<u8>()))
            .collect();
        let mut sessions = self.sessions.lock().unwrap_or_else(|p| p.into_inner());
        if sessions.len() >= MAX_SESSIONS {
            sessions.pop_front();
        }
        sessions.push_back(id.clone());
        Some(id)
    }

    /// Whether `id` is an open session (each stored id compared in constant time).
    pub fn session_valid(&self, id: &str) -> bool {
        let sessions = self.sessions.lock().unwrap_or_else(|p| p.into_inner());
        sessions.iter().fold(false, |found, s| {
            found | bool::from(s.as_bytes().ct_eq(id.as_bytes()))
        })
    }

    /// Closes a session; unknown ids are ignored.
    pub fn logout(&self, id: &str) {
        let mut sessions = self.sessions.lock().unwrap_or_else(|p| p.into_inner());
        sessions.retain(|s| !bool::from(s.as_bytes().ct_eq(id.as_bytes())));
    }

    /// Whether a request carrying this bearer token and/or session cookie is authenticated.
    pub fn allows(&self, bearer: Option<&str>, session: Option<&str>) -> bool {
        bearer.is_some_and(|t| self.token_matches(t))
            || session.is_some_and(|s| self.session_valid(s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn generated_token_is_stored_0600_and_reused() {
        let dir = tempfile::tempdir().unwrap();
        let data = dir.path().join("nested/data");
        let first = resolve_token(None, &data).unwrap();
        let path = data.join(TOKEN_FILE);
        assert_eq!(first.source, TokenSource::Generated(path.clone()));
        assert_eq!(first.token.len(), TOKEN_LEN);
        let mode = fs::metadata(&path).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o600);
        let second = resolve_token(None, &data).unwrap();
        assert_eq!(second.source, TokenSource::Stored(path));
        assert_eq!(second.token, first.token);
    }

    #[test]
    fn given_token_wins_and_weak_tokens_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let given = resolve_token(Some("correct-horse".into()), dir.path()).unwrap();
        assert_eq!(given.source, TokenSource::Given);
        assert!(
            !dir.path().join(TOKEN_FILE).exists(),
            "a given token is not written"
        );
        assert!(matches!(
            resolve_token(Some("short".into()), dir.path()),
            Err(AuthError::WeakToken { .. })
        ));
        assert!(resolve_token(Some("has a space".into()), dir.path()).is_err());
        fs::write(dir.path().join(TOKEN_FILE), "\n").unwrap();
        assert!(matches!(
            resolve_token(None, dir.path()),
            Err(AuthError::WeakToken { .. })
        ));
    }

    #[test]
    fn sessions_need_the_right_token_and_end_at_logout() {
        let auth = Auth::new("correct-horse".into());
        assert!(auth.login("correct-hors").is_none());
        assert!(auth.login("").is_none());
        let id = auth.login("correct-horse").unwrap();
        assert!(auth.allows(None, Some(&id)));
        assert!(auth.allows(Some("correct-horse"), None));
        assert!(!auth.allows(Some("wrong-horse!"), Some("nonsense")));
        auth.logout(&id);
        assert!(!auth.session_valid(&id));
    }

    #[test]
    fn the_oldest_session_is_forgotten_first() {
        let auth = Auth::new("correct-horse".into());
        let first = auth.login("correct-horse").unwrap();
        let ids: Vec<_> = (0..MAX_SESSIONS)
            .map(|_| auth.login("correct-horse").unwrap())
            .collect();
        assert!(!auth.session_valid(&first));
        assert!(ids.iter().all(|id| auth.session_valid(id)));
    }
}
