//! `[mail]`, `[mail.smtp]`, `[mail.notify]`: the email trigger's configuration (gcs.md §3).
//!
//! The key names are fixed by the spec (scripts set `PURSUIT_MAIL__HOST`,
//! `PURSUIT_MAIL__SMTP__HOST`, ...). [`MailConfig::validate`] runs once at start, so a
//! plaintext login to a remote host or a missing password file is a clear error before the
//! station connects anywhere.

use std::net::IpAddr;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// How the mailbox is read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Protocol {
    /// IMAP4rev1, with IDLE when the server offers it.
    #[default]
    Imap,
    /// POP3 (what the source used), polled every `poll_s`.
    Pop3,
}

/// How the connection is secured.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum TlsMode {
    /// TLS from the first byte (IMAPS 993, POP3S 995, SMTPS 465).
    #[default]
    Implicit,
    /// Plain greeting, then STARTTLS (IMAP 143, SMTP 587); not offered by POP3 here.
    Starttls,
    /// No TLS: only to a loopback host, or with `allow_plaintext = true`.
    None,
}

/// `[mail]`: the mailbox the station reads.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct MailConfig {
    /// Start the mail poller with `pursuit serve`.
    pub enabled: bool,
    /// `imap` or `pop3`.
    pub protocol: Protocol,
    /// Mail server host name (also the name its TLS certificate must carry).
    pub host: String,
    /// Mail server port.
    pub port: u16,
    /// `implicit`, `starttls` or `none`.
    pub tls: TlsMode,
    /// Allow `tls = "none"` to a host that is not loopback (the password travels in clear).
    pub allow_plaintext: bool,
    /// Login name.
    pub username: String,
    /// Password (prefer `password_file`); `pursuit config --print` shows it redacted.
    #[serde(serialize_with = "redacted")]
    pub password: String,
    /// File whose first line is the password.
    pub password_file: PathBuf,
    /// IMAP mailbox to watch.
    pub mailbox: String,
    /// Seconds between checks when IDLE is not available (and for POP3).
    pub poll_s: u64,
    /// Use IMAP IDLE when the server offers it (`false`: poll every `poll_s` anyway).
    pub idle: bool,
    /// Seconds an IMAP IDLE lasts before it is renewed (RFC 2177: under 29 minutes).
    pub idle_renew_s: u64,
    /// Senders allowed to trigger: exact addresses or `@domain`, case-insensitive.
    pub allow_from: Vec<String>,
    /// When set, must appear in the subject or the body (printed redacted).
    #[serde(serialize_with = "redacted")]
    pub secret: String,
    /// When set, an `Authentication-Results` header of this authserv-id with `dmarc=pass`
    /// is required.
    pub trust_auth_results: String,
    /// Extra CA certificates (PEM) trusted besides the system roots.
    pub ca_file: PathBuf,
    /// Largest message fetched, bytes (gcs.md §3).
    pub max_message_bytes: u64,
    /// Largest image attachment, bytes (gcs.md §3: 20 MB).
    pub max_attachment_bytes: u64,
    /// Images of one message tried as the target photo, at most.
    pub max_attachments: usize,
    /// Seconds one server command may take before the connection counts as dead.
    pub timeout_s: u64,
    /// Longest wait between reconnection attempts, s (the backoff doubles up to this).
    pub backoff_max_s: u64,
    /// Leave refused and bad mail on the server (POP3: not deleted; IMAP: flagged seen).
    /// `false` deletes them too (POP3 DELE; IMAP \Seen and \Deleted).
    pub keep_rejected: bool,
    /// The SMTP server replies go through.
    pub smtp: SmtpConfig,
    /// Optional notifications.
    pub notify: NotifyConfig,
}

impl Default for MailConfig {
    fn default() -> Self {
        Self {
            enabled: false,
            protocol: Protocol::Imap,
            host: String::new(),
            port: 993,
            tls: TlsMode::Implicit,
            allow_plaintext: false,
            username: String::new(),
            password: String::new(),
            password_file: PathBuf::new(),
            mailbox: "INBOX".into(),
            poll_s: 30,
            idle: true,
            idle_renew_s: 25 * 60,
            allow_from: Vec::new(),
            secret: String::new(),
            trust_auth_results: String::new(),
            ca_file: PathBuf::new(),
            max_message_bytes: 30 * 1024 * 1024,
            max_attachment_bytes: 20 * 1024 * 1024,
            max_attachments: 8,
            timeout_s: 60,
            backoff_max_s: 60,
            keep_rejected: true,
            smtp: SmtpConfig::default(),
            notify: NotifyConfig::default(),
        }
    }
}

/// `[mail.smtp]`: where replies and notifications are sent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SmtpConfig {
    /// SMTP host; empty = no replies at all.
    pub host: String,
    /// SMTP port.
    pub port: u16,
    /// `implicit`, `starttls` or `none`.
    pub tls: TlsMode,
    /// Login name; empty = no SMTP authentication.
    pub username: String,
    /// Password (prefer `password_file`); `pursuit config --print` shows it redacted.
    #[serde(serialize_with = "redacted")]
    pub password: String,
    /// File whose first line is the password.
    pub password_file: PathBuf,
    /// The From address of replies.
    pub from: String,
}

impl Default for SmtpConfig {
    fn default() -> Self {
        Self {
            host: String::new(),
            port: 465,
            tls: TlsMode::Implicit,
            username: String::new(),
            password: String::new(),
            password_file: PathBuf::new(),
            from: String::new(),
        }
    }
}

/// `[mail.notify]`: mails to the last triggering sender when the target is acquired / lost.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct NotifyConfig {
    /// Mail a snapshot when the target is acquired.
    pub acquired: bool,
    /// Mail a snapshot when the target is lost.
    pub lost: bool,
    /// At most one notification per this many seconds.
    pub min_interval_s: u64,
}

impl Default for NotifyConfig {
    fn default() -> Self {
        Self {
            acquired: false,
            lost: false,
            min_interval_s: 60,
        }
    }
}

/// Why the mail configuration cannot be used.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum MailConfigError {
    /// A required key is empty.
    #[error("mail.{0} must be set when mail.enabled = true")]
    Missing(&'static str),
    /// Plain text to a host that is not loopback.
    #[error(
        "{what}: tls = \"none\" sends the password in clear to {host}; use TLS, or set \
         mail.allow_plaintext = true if you really mean it"
    )]
    Plaintext {
        /// `mail` or `mail.smtp`.
        what: &'static str,
        /// The host.
        host: String,
    },
    /// POP3 has no STARTTLS here.
    #[error("mail.tls = \"starttls\" is not supported for POP3: use \"implicit\" (port 995)")]
    Pop3Starttls,
    /// An `allow_from` entry is neither an address nor `@domain`.
    #[error("mail.allow_from entry {0:?} is neither an address nor @domain")]
    BadAllow(String),
    /// A password or CA file cannot be read.
    #[error("cannot read {path}: {err}")]
    File {
        /// The file.
        path: PathBuf,
        /// The OS error.
        err: String,
    },
    /// A limit is zero.
    #[error("mail.{0} must be greater than 0")]
    Zero(&'static str),
}

impl MailConfig {
    /// Checks the configuration before anything connects (called when `enabled`).
    pub fn validate(&self) -> Result<(), MailConfigError> {
        if self.host.trim().is_empty() {
            return Err(MailConfigError::Missing("host"));
        }
        if self.username.is_empty() {
            return Err(MailConfigError::Missing("username"));
        }
        if self.allow_from.is_empty() {
            return Err(MailConfigError::Missing("allow_from"));
        }
        for entry in &self.allow_from {
            if !allow_entry_ok(entry) {
                return Err(MailConfigError::BadAllow(entry.clone()));
            }
        }
        if self.protocol == Protocol::Pop3 && self.tls == TlsMode::Starttls {
            return Err(MailConfigError::Pop3Starttls);
        }
        plaintext_ok("mail", &self.host, self.tls, self.allow_plaintext)?;
        for (name, v) in [
            ("poll_s", self.poll_s),
            ("timeout_s", self.timeout_s),
            ("max_message_bytes", self.max_message_bytes),
            ("max_attachments", self.max_attachments as u64),
        ] {
            if v == 0 {
                return Err(MailConfigError::Zero(name));
            }
        }
        self.password()?;
        if !self.smtp.host.is_empty() {
            if self.smtp.from.is_empty() {
                return Err(MailConfigError::Missing("smtp.from"));
            }
            plaintext_ok(
                "mail.smtp",
                &self.smtp.host,
                self.smtp.tls,
                self.allow_plaintext,
            )?;
            self.smtp.password()?;
        }
        if !self.ca_file.as_os_str().is_empty() {
            read(&self.ca_file)?;
        }
        Ok(())
    }

    /// The mailbox password: `password_file`'s first line when set, else `password`.
    pub fn password(&self) -> Result<String, MailConfigError> {
        secret(&self.password, &self.password_file)
    }
}

impl SmtpConfig {
    /// The SMTP password: `password_file`'s first line when set, else `password`.
    pub fn password(&self) -> Result<String, MailConfigError> {
        secret(&self.password, &self.password_file)
    }
}

/// Serialises a secret as `""` when unset and `"<redacted>"` when set, so the printed
/// configuration never shows it (gcs.md §5: secrets are never printed).
fn redacted<S: serde::Serializer>(v: &str, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(if v.is_empty() { "" } else { "<redacted>" })
}

fn secret(inline: &str, file: &Path) -> Result<String, MailConfigError> {
    if file.as_os_str().is_empty() {
        return Ok(inline.to_owned());
    }
    let text = String::from_utf8_lossy(&read(file)?).into_owned();
    Ok(text.lines().next().unwrap_or("").to_owned())
}

fn read(path: &Path) -> Result<Vec<u8>, MailConfigError> {
    std::fs::read(path).map_err(|e| MailConfigError::File {
        path: path.to_path_buf(),
        err: e.to_string(),
    })
}

fn allow_entry_ok(entry: &str) -> bool {
    let e = entry.trim();
    match e.strip_prefix('@') {
        Some(domain) => !domain.is_empty() && !domain.contains('@'),
        None => e
            .split_once('@')
            .is_some_and(|(l, d)| !l.is_empty() && !d.is_empty() && !d.contains('@')),
    }
}

/// Whether `host` names this machine: an IP in 127.0.0.0/8 or ::1, or `localhost`.
pub fn is_loopback(host: &str) -> bool {
    let h = host.trim().trim_start_matches('[').trim_end_matches(']');
    h.eq_ignore_ascii_case("localhost") || h.parse::<IpAddr>().is_ok_and(|ip| ip.is_loopback())
}

fn plaintext_ok(
    what: &'static str,
    host: &str,
    tls: TlsMode,
    allow: bool,
) -> Result<(), MailConfigError> {
    if tls == TlsMode::None && !allow && !is_loopback(host) {
        return Err(MailConfigError::Plaintext {
            what,
            host: host.to_owned(),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ok() -> MailConfig {
        MailConfig {
            enabled: true,
            host: "mail.example.org".into(),
            username: "drone".into(),
            password: "pw".into(),
            allow_from: vec!["alice@example.org".into(), "@team.example".into()],
            ..MailConfig::default()
        }
    }

    #[test]
    fn a_complete_config_validates() {
        assert_eq!(ok().validate(), Ok(()));
    }

    #[test]
    fn plaintext_needs_loopback_or_explicit_consent() {
        let mut c = ok();
        c.tls = TlsMode::None;
        assert!(matches!(
            c.validate(),
            Err(MailConfigError::Plaintext { what: "mail", .. })
        ));
        c.host = "127.0.0.1".into();
        assert_eq!(c.validate(), Ok(()));
        c.host = "mail.example.org".into();
        c.allow_plaintext = true;
        assert_eq!(c.validate(), Ok(()));
        let mut s = ok();
        s.smtp = SmtpConfig {
            host: "smtp.example.org".into(),
            tls: TlsMode::None,
            from: "drone@example.org".into(),
            ..SmtpConfig::default()
        };
        assert!(matches!(
            s.validate(),
            Err(MailConfigError::Plaintext {
                what: "mail.smtp",
                ..
            })
        ));
    }

    #[test]
    fn missing_and_bad_values_are_named() {
        let mut c = ok();
        c.allow_from = vec![];
        assert_eq!(c.validate(), Err(MailConfigError::Missing("allow_from")));
        c.allow_from = vec!["not-an-address".into()];
        assert!(matches!(c.validate(), Err(MailConfigError::BadAllow(_))));
        let mut p = ok();
        p.protocol = Protocol::Pop3;
        p.tls = TlsMode::Starttls;
        assert_eq!(p.validate(), Err(MailConfigError::Pop3Starttls));
        let mut f = ok();
        f.password_file = "/nonexistent/pw".into();
        assert!(matches!(f.validate(), Err(MailConfigError::File { .. })));
        let mut z = ok();
        z.poll_s = 0;
        assert_eq!(z.validate(), Err(MailConfigError::Zero("poll_s")));
    }

    #[test]
    fn password_file_wins_and_loopback_is_recognised() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("pw");
        std::fs::write(&path, "s3cret\nignored\n").unwrap();
        let c = MailConfig {
            password_file: path,
            ..ok()
        };
        assert_eq!(c.password().unwrap(), "s3cret");
        for h in ["127.0.0.1", "127.0.0.5", "::1", "[::1]", "localhost"] {
            assert!(is_loopback(h), "{h}");
        }
        assert!(!is_loopback("10.0.0.1") && !is_loopback("example.org"));
    }

    #[test]
    fn serialised_names_are_the_spec_names() {
        let json = serde_json::to_value(MailConfig::default()).unwrap();
        for key in [
            "enabled",
            "protocol",
            "host",
            "port",
            "tls",
            "allow_plaintext",
            "username",
            "password",
            "password_file",
            "mailbox",
            "poll_s",
            "allow_from",
            "secret",
            "trust_auth_results",
            "ca_file",
        ] {
            assert!(json.get(key).is_some(), "{key}");
        }
        assert_eq!(json["protocol"], "imap");
        assert_eq!(json["tls"], "implicit");
        for key in [
            "host",
            "port",
            "tls",
            "username",
            "password",
            "password_file",
            "from",
        ] {
            assert!(json["smtp"].get(key).is_some(), "smtp.{key}");
        }
        assert_eq!(json["notify"]["acquired"], false);
        let set = MailConfig {
            password: "hunter2".into(),
            ..MailConfig::default()
        };
        let printed = serde_json::to_string(&set).unwrap();
        assert!(!printed.contains("hunter2"), "{printed}");
    }
}
