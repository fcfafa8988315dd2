//! Authentication of the station (gcs.md §5).
//!
//! One access token guards everything but `/api/health`, `/api/login` and the
//! static UI. It comes from `--token` / `PURSUIT_TOKEN`, else from the token
//! file in the data directory, which is generated (0600) at the first start.
//! Browsers cannot put an `Authorization` header on an MJPEG `<img>` or on the
//! WebSocket handshake, so `POST /api/login` trades the token for an HttpOnly,
//! SameSite=Strict session cookie; scripts may send `Authorization: Bearer`.
//! Every comparison is constant-time (`subtle`).
//!
//! Sessions end at logout, after `idle` without a request or an open stream, and `absolute`
//! after login ([`SessionPolicy`]); every end bumps a generation counter that open WebSockets
//! and MJPEG streams watch, so an ended session's streams close at once (gcs.md §5).

use std::collections::VecDeque;
use std::fs;
use std::io::Write;
use std::os::unix::fs::{DirBuilderExt, OpenOptionsExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use rand::rngs::OsRng;
use rand::Rng;
use subtle::ConstantTimeEq;
use tokio::sync::watch;

/// Name of the session cookie set by `POST /api/login`.
pub const SESSION_COOKIE: &str = "pursuit_session";
/// File name of the generated token inside the data directory.
pub const TOKEN_FILE: &str = "token";
/// Length of a generated token: 24 symbols of [`TOKEN_ALPHABET`]'s 31 ≈ 119 bits, short enough
/// to type on a phone.
const TOKEN_LEN: usize = 24;
/// Unambiguous symbols of generated tokens: lower case, no i/l/o, no 0/1 (31 symbols).
const TOKEN_ALPHABET: &[u8] = b"abcdefghjkmnpqrstuvwxyz23456789";
/// Most sessions remembered at once; the oldest is forgotten first.
const MAX_SESSIONS: usize = 256;
/// Shortest token accepted from the user (flag, environment or file): 16 characters, so a
/// guessed token needs far more tries than the login rate limit allows in a lifetime.
pub const MIN_TOKEN_LEN: usize = 16;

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

/// How long a session lives (gcs.md §5 session expiry).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SessionPolicy {
    /// A session without a request (or an open stream) for this long ends.
    pub idle: Duration,
    /// A session ends this long after its login, whatever its use.
    pub absolute: Duration,
}

impl Default for SessionPolicy {
    /// 8 h idle (a day's flying with breaks), 24 h absolute.
    fn default() -> Self {
        Self {
            idle: Duration::from_secs(8 * 3600),
            absolute: Duration::from_secs(24 * 3600),
        }
    }
}

/// Who made an authenticated request.
#[derive(Clone, PartialEq, Eq)]
pub enum Client {
    /// An API client with the bearer token.
    Bearer,
    /// A browser session (its id).
    Session(String),
    /// A mail from this (allowed) sender (gcs.md §3): commands from mail take the same path
    /// as the API's, logged with the sender and limited per sender.
    Mail(String),
}

impl std::fmt::Debug for Client {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Bearer => f.write_str("Bearer"),
            Self::Session(_) => f.write_str("Session(<redacted>)"),
            Self::Mail(from) => write!(f, "Mail({from})"),
        }
    }
}

struct Session {
    id: String,
    created: Instant,
    seen: Instant,
}

/// The station's verifier: the token and the sessions it opened.
pub struct Auth {
    token: String,
    policy: SessionPolicy,
    sessions: Mutex<VecDeque<Session>>,
    ended: watch::Sender<u64>,
}

impl Auth {
    /// A verifier for `token` with the default [`SessionPolicy`].
    pub fn new(token: String) -> Self {
        Self::with_policy(token, SessionPolicy::default())
    }

    /// A verifier for `token` whose sessions live as `policy` says.
    pub fn with_policy(token: String, policy: SessionPolicy) -> Self {
        Self {
            token,
            policy,
            sessions: Mutex::new(VecDeque::new()),
            ended: watch::channel(0).0,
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
        let now = Instant::now();
        let mut sessions = self.lock();
        if sessions.len() >= MAX_SESSIONS {
            sessions.pop_front();
            self.bump();
        }
        sessions.push_back(Session {
            id: id.clone(),
            created: now,
            seen: now,
        });
        Some(id)
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, VecDeque<Session>> {
        self.sessions.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Tells the streams that some session ended.
    fn bump(&self) {
        self.ended.send_modify(|g| *g += 1);
    }

    /// Drops the sessions past their idle or absolute limit (and tells the streams).
    fn expire(&self, sessions: &mut VecDeque<Session>, now: Instant) {
        let before = sessions.len();
        let p = self.policy;
        sessions.retain(|s| {
            now.duration_since(s.seen) < p.idle && now.duration_since(s.created) < p.absolute
        });
        if sessions.len() != before {
            self.bump();
        }
    }

    /// Whether `id` is an open session (each stored id compared in constant time); a valid
    /// session counts as used now.
    pub fn session_valid(&self, id: &str) -> bool {
        let now = Instant::now();
        let mut sessions = self.lock();
        self.expire(&mut sessions, now);
        let mut found = false;
        for s in sessions.iter_mut() {
            let hit = bool::from(s.id.as_bytes().ct_eq(id.as_bytes()));
            if hit {
                s.seen = now;
            }
            found |= hit;
        }
        found
    }

    /// Closes a session (its streams close too); unknown ids are ignored.
    pub fn logout(&self, id: &str) {
        let mut sessions = self.lock();
        let before = sessions.len();
        sessions.retain(|s| !bool::from(s.id.as_bytes().ct_eq(id.as_bytes())));
        if sessions.len() != before {
            self.bump();
        }
    }

    /// Who sends this bearer token and/or session cookie, `None` when neither is valid.
    pub fn identify(&self, bearer: Option<&str>, session: Option<&str>) -> Option<Client> {
        if bearer.is_some_and(|t| self.token_matches(t)) {
            return Some(Client::Bearer);
        }
        let id = session.filter(|s| self.session_valid(s))?;
        Some(Client::Session(id.to_owned()))
    }

    /// Whether a request carrying this bearer token and/or session cookie is authenticated.
    pub fn allows(&self, bearer: Option<&str>, session: Option<&str>) -> bool {
        self.identify(bearer, session).is_some()
    }

    /// Whether `client` may still use its open stream (a bearer client always may).
    pub fn still_valid(&self, client: &Client) -> bool {
        match client {
            Client::Bearer | Client::Mail(_) => true,
            Client::Session(id) => self.session_valid(id),
        }
    }

    /// Resolves when `client`'s session has ended (logout or expiry); never for a bearer
    /// client. Checked at every session end and once a second (expiry needs no event).
    pub async fn ended(&self, client: &Client) {
        let mut generation = self.ended.subscribe();
        let mut tick = tokio::time::interval(Duration::from_secs(1));
        loop {
            tokio::select! {
                _ = generation.changed() => {}
                _ = tick.tick() => {}
            }
            if !self.still_valid(client) {
                return;
            }
        }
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
        let given = resolve_token(Some("correct-horse-battery".into()), dir.path()).unwrap();
        assert_eq!(given.source, TokenSource::Given);
        assert!(
            !dir.path().join(TOKEN_FILE).exists(),
            "a given token is not written"
        );
        assert!(matches!(
            resolve_token(Some("short".into()), dir.path()),
            Err(AuthError::WeakToken { .. })
        ));
        assert!(
            resolve_token(Some("fifteen-chars-x".into()), dir.path()).is_err(),
            "15 characters are too few"
        );
        assert!(resolve_token(Some("has a space".into()), dir.path()).is_err());
        fs::write(dir.path().join(TOKEN_FILE), "\n").unwrap();
        assert!(matches!(
            resolve_token(None, dir.path()),
            Err(AuthError::WeakToken { .. })
        ));
    }

    #[test]
    fn sessions_need_the_right_token_and_end_at_logout() {
        let auth = Auth::new("correct-horse-battery".into());
        assert!(auth.login("correct-horse-batter").is_none());
        assert!(auth.login("").is_none());
        let id = auth.login("correct-horse-battery").unwrap();
        assert!(auth.allows(None, Some(&id)));
        assert!(auth.allows(Some("correct-horse-battery"), None));
        assert!(!auth.allows(Some("wrong-horse-battery!"), Some("nonsense")));
        assert_eq!(
            auth.identify(None, Some(&id)),
            Some(Client::Session(id.clone()))
        );
        assert_eq!(
            auth.identify(Some("correct-horse-battery"), None),
            Some(Client::Bearer)
        );
        let generation = auth.ended.subscribe();
        auth.logout(&id);
        assert!(!auth.session_valid(&id));
        assert!(generation.has_changed().unwrap(), "streams are told");
    }

    #[test]
    fn sessions_expire_when_idle_and_at_their_absolute_limit() {
        let policy = SessionPolicy {
            idle: Duration::from_millis(300),
            absolute: Duration::from_millis(600),
        };
        let auth = Auth::with_policy("correct-horse-battery".into(), policy);
        let idle = auth.login("correct-horse-battery").unwrap();
        std::thread::sleep(Duration::from_millis(350));
        assert!(!auth.session_valid(&idle), "idle too long");
        let busy = auth.login("correct-horse-battery").unwrap();
        let born = Instant::now();
        // Used every 50 ms (never idle): valid until the absolute limit, then never again.
        while auth.session_valid(&busy) {
            assert!(born.elapsed() < Duration::from_secs(5), "never ended");
            std::thread::sleep(Duration::from_millis(50));
        }
        assert!(
            born.elapsed() >= policy.absolute,
            "ended before its absolute limit"
        );
        assert!(!auth.session_valid(&busy));
    }

    #[tokio::test]
    async fn ended_resolves_at_logout_but_never_for_the_bearer() {
        let auth = std::sync::Arc::new(Auth::new("correct-horse-battery".into()));
        let id = auth.login("correct-horse-battery").unwrap();
        let waiter = {
            let auth = auth.clone();
            let client = Client::Session(id.clone());
            tokio::spawn(async move { auth.ended(&client).await })
        };
        let bearer = {
            let auth = auth.clone();
            tokio::spawn(async move { auth.ended(&Client::Bearer).await })
        };
        auth.logout(&id);
        tokio::time::timeout(Duration::from_secs(5), waiter)
            .await
            .expect("the session's wait ends")
            .unwrap();
        tokio::time::sleep(Duration::from_millis(50)).await;
        assert!(!bearer.is_finished());
        bearer.abort();
    }

    #[test]
    fn the_oldest_session_is_forgotten_first() {
        let auth = Auth::new("correct-horse-battery".into());
        let first = auth.login("correct-horse-battery").unwrap();
        let ids: Vec<_> = (0..MAX_SESSIONS)
            .map(|_| auth.login("correct-horse-battery").unwrap())
            .collect();
        assert!(!auth.session_valid(&first));
        assert!(ids.iter().all(|id| auth.session_valid(id)));
    }
}
