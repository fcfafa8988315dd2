//! The mail poller task (gcs.md §3 "this station keeps both links and reads mail at any
//! time"): a tokio task beside the pursuit loop that connects, handles what is waiting, waits
//! for more (IMAP IDLE, else every `poll_s`), and on any failure reconnects after an
//! exponential backoff capped at `backoff_max_s`. A dead or slow server only ever delays the
//! mail: every exchange is bounded and the loop never waits on this task.

use std::sync::{Arc, Mutex, PoisonError};
use std::time::Duration;

use tokio::sync::watch;

use super::config::{MailConfig, Protocol, TlsMode};
use super::fetch_imap::Imap;
use super::fetch_pop3::Pop3;
use super::parse::Limits;
use super::process::{handle, limits_of, Disposition};
use super::reply::{Outgoing, Replier};
use super::status::{now_s, MailTelemetry, StatusTx};
use super::store::{uidl_key, SeenStore};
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
        limits_of(&self.cfg)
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

    fn failed(&self, e: &str) {
        tracing::warn!("mail: {e}");
        self.count(|s| {
            s.connected = false;
            s.idle = false;
            s.errors += 1;
            s.last_error = Some(e.to_owned());
        });
    }

    fn checked(&self) {
        self.count(|s| {
            s.connected = true;
            s.last_check_t = Some(now_s());
        });
    }
}

/// Runs until `stop` is raised.
pub async fn run(ctx: Arc<Context>, mut stop: watch::Receiver<bool>) {
    let max = Duration::from_secs(ctx.cfg.backoff_max_s.max(1));
    let mut backoff = Duration::from_millis(250);
    loop {
        let r = match ctx.cfg.protocol {
            Protocol::Imap => imap_session(&ctx, &mut stop).await,
            Protocol::Pop3 => pop3_cycle(&ctx).await,
        };
        let wait = match r {
            Ok(()) if *stop.borrow() => return,
            Ok(()) => {
                backoff = Duration::from_millis(250);
                Duration::from_secs(ctx.cfg.poll_s)
            }
            Err(e) => {
                ctx.failed(&e);
                let w = backoff;
                backoff = (backoff * 2).min(max);
                w
            }
        };
        tokio::select! {
            _ = stop.wait_for(|s| *s) => return,
            _ = tokio::time::sleep(wait) => {}
        }
    }
}

/// One IMAP connection: handle, wait, handle, ... until an error or `stop`.
async fn imap_session(ctx: &Context, stop: &mut watch::Receiver<bool>) -> Result<(), String> {
    let mut imap = Imap::connect(&ctx.cfg, &ctx.password, ctx.tls.as_ref()).await?;
    let idle = imap.idle;
    ctx.count(|s| s.idle = idle);
    tracing::info!(
        "mail: connected to imap {}:{} ({})",
        ctx.cfg.host,
        ctx.cfg.port,
        if idle { "IDLE" } else { "polling" }
    );
    let poll = Duration::from_secs(ctx.cfg.poll_s);
    let renew = Duration::from_secs(ctx.cfg.idle_renew_s.max(1));
    loop {
        for uid in imap.pending().await? {
            let fetched = imap.fetch(uid, ctx.cfg.max_message_bytes).await?;
            match handle(ctx, fetched).await {
                Disposition::Done => imap.finish(uid, false).await?,
                Disposition::Rejected => imap.finish(uid, !ctx.cfg.keep_rejected).await?,
                Disposition::Retry => {}
            }
        }
        ctx.checked();
        if *stop.borrow() {
            imap.logout().await;
            return Ok(());
        }
        match imap.wait(poll, renew, stop).await? {
            Some(next) => imap = next,
            None => return Ok(()),
        }
    }
}

/// One POP3 session: list, handle what is new, DELE the processed ones, QUIT.
async fn pop3_cycle(ctx: &Context) -> Result<(), String> {
    let mut pop = Pop3::connect(&ctx.cfg, &ctx.password, ctx.tls.as_ref()).await?;
    // Logged in: the server is reachable now, before this cycle's mail is handled (a trigger
    // in it must not show a station that looks disconnected).
    ctx.count(|s| s.connected = true);
    for m in pop.list().await? {
        let kept = uidl_key(&m.uidl);
        if ctx.seen(&kept) {
            continue; // refused earlier and left on the server
        }
        let fetched = pop.fetch(&m, ctx.cfg.max_message_bytes).await?;
        match handle(ctx, fetched).await {
            Disposition::Done => pop.dele(m.number).await?,
            Disposition::Rejected if !ctx.cfg.keep_rejected => pop.dele(m.number).await?,
            Disposition::Rejected => {
                if let Err(e) = ctx.record(&kept) {
                    tracing::error!("mail: cannot record {kept}: {e}");
                }
            }
            Disposition::Retry => {}
        }
    }
    pop.quit().await?;
    ctx.checked();
    Ok(())
}

/// Builds the TLS client the config asks for.
pub fn tls_for(cfg: &MailConfig) -> Result<Option<Tls>, String> {
    if cfg.tls == TlsMode::None {
        return Ok(None);
    }
    Tls::new(&cfg.host, &cfg.ca_file)
        .map(Some)
        .map_err(|e| e.to_string())
}
