//! What the mail tasks share (a leaf of the mail module: the fetchers, [`super::process`],
//! [`super::poller`] and [`super::notify`] all take these and none of them is imported
//! here): a fetched message, and the context one message is processed in.

use std::sync::{Mutex, PoisonError};

use super::config::MailConfig;
use super::parse::Limits;
use super::reply::{Outgoing, Replier};
use super::status::{now_s, MailTelemetry, StatusTx};
use super::store::SeenStore;
use super::tls::Tls;
use crate::app::AppState;
use crate::auth::Client;
use crate::channels::AppSide;

/// A message as fetched from the server.
#[derive(Debug, Clone)]
pub struct Fetched {
    /// The whole message, or only its header when it is over the size limit.
    pub raw: Vec<u8>,
    /// Its size on the server, bytes.
    pub size: u64,
    /// Whether `raw` is the whole message.
    pub whole: bool,
}

/// What processing a message needs; shared by the poller and the notifier.
pub struct Context {
    /// `[mail]`.
    pub cfg: MailConfig,
    /// The app's state: the same target and command paths as the HTTP clients.
    pub app: AppState,
    /// The loop's ends (telemetry and video for the notifications).
    pub station: AppSide,
    /// The SMTP client, when configured.
    pub replier: Option<Replier>,
    /// The mailbox password.
    pub password: String,
    /// TLS client for the mailbox (`None` with `tls = "none"`).
    pub tls: Option<Tls>,
    store: Mutex<SeenStore>,
    status: StatusTx,
    notify_to: Mutex<Option<String>>,
}

impl Context {
    /// A context over an opened store.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        cfg: MailConfig,
        app: AppState,
        replier: Option<Replier>,
        password: String,
        tls: Option<Tls>,
        store: SeenStore,
        status: StatusTx,
    ) -> Context {
        Context {
            cfg,
            station: app.station.clone(),
            app,
            replier,
            password,
            tls,
            store: Mutex::new(store),
            status,
            notify_to: Mutex::new(None),
        }
    }

    /// Parse limits.
    pub fn limits(&self) -> Limits {
        Limits {
            max_message_bytes: self.cfg.max_message_bytes,
            max_attachment_bytes: self.cfg.max_attachment_bytes,
            max_attachments: self.cfg.max_attachments,
        }
    }

    /// Updates the telemetry.
    pub fn count(&self, f: impl FnOnce(&mut MailTelemetry)) {
        self.status.send_modify(f);
    }

    /// Whether `key` was handled before.
    pub fn seen(&self, key: &str) -> bool {
        self.store
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .contains(key)
    }

    /// Records `key` durably (a few hundred bytes and one fsync).
    pub fn record(&self, key: &str) -> std::io::Result<()> {
        self.store
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .record(key)
    }

    /// Remembers who gets the acquired / lost notifications.
    pub fn set_notify_to(&self, sender: &str) {
        *self
            .notify_to
            .lock()
            .unwrap_or_else(PoisonError::into_inner) = Some(sender.to_owned());
    }

    /// The sender of the last trigger.
    pub fn notify_to(&self) -> Option<String> {
        self.notify_to
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .clone()
    }

    /// Text commands from mail go the REST path's way (`command::text_commands`, then
    /// [`AppState::submit`] as a [`Client::Mail`] with its own rate-limit bucket), logged
    /// with the sender. The answer says what was queued.
    pub fn commands(&self, line: &str, sender: &str) -> Result<String, String> {
        let cmds = crate::command::text_commands(line).map_err(|e| e.to_string())?;
        for c in &cmds {
            crate::command::validate(c).map_err(|e| e.to_string())?;
        }
        tracing::info!("mail commands from {sender}: {line:?} → {cmds:?}");
        let done = if cmds.is_empty() {
            format!("{line} (activation only, nothing to do)")
        } else {
            let list: Vec<String> = cmds.iter().map(|c| format!("{c:?}")).collect();
            format!("{line} → {}", list.join(", "))
        };
        self.app
            .submit(&Client::Mail(sender.to_owned()), cmds)
            .map_err(|e| e.detail)?;
        Ok(done)
    }

    /// Sends a reply when SMTP is configured; failures are logged, never retried (a reply
    /// is a courtesy: the trigger already happened).
    pub async fn send(&self, out: Outgoing) {
        let Some(r) = &self.replier else {
            return;
        };
        let to = out.to.clone();
        match r.send(out).await {
            Ok(()) => self.count(|s| s.replies += 1),
            Err(e) => {
                tracing::warn!("mail: reply to {to} failed: {e}");
                self.count(|s| {
                    s.errors += 1;
                    s.last_error = Some(e);
                });
            }
        }
    }

    /// A failed session: disconnected, counted, the error kept for the telemetry.
    pub(super) fn failed(&self, e: &str) {
        tracing::warn!("mail: {e}");
        self.count(|s| {
            s.connected = false;
            s.idle = false;
            s.errors += 1;
            s.last_error = Some(e.to_owned());
        });
    }

    /// A finished check: connected, its time kept for the telemetry.
    pub(super) fn checked(&self) {
        self.count(|s| {
            s.connected = true;
            s.last_check_t = Some(now_s());
        });
    }
}
