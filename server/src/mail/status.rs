//! The `mail` object of the telemetry (gcs.md §3: `{enabled, connected, last_check_t,
//! last_trigger: {from, subject, t, outcome} | null, errors}`), published by the poller on a
//! `watch` and copied into every telemetry message by the publisher.

use serde::Serialize;
use tokio::sync::watch;

/// The mail trigger as the UI sees it. Times are Unix seconds.
#[derive(Debug, Clone, PartialEq, Default, Serialize, utoipa::ToSchema)]
pub struct MailTelemetry {
    /// `mail.enabled`.
    pub enabled: bool,
    /// Logged in to the mailbox right now (POP3: the last poll succeeded).
    pub connected: bool,
    /// The server offers IMAP IDLE and the poller uses it.
    pub idle: bool,
    /// When the mailbox was last checked.
    pub last_check_t: Option<f64>,
    /// The last message from an allowed sender and what became of it.
    pub last_trigger: Option<LastTrigger>,
    /// Connection and protocol errors so far.
    pub errors: u64,
    /// The last of them.
    pub last_error: Option<String>,
    /// Messages handled (any outcome).
    pub processed: u64,
    /// Messages whose photo became the target or whose commands ran.
    pub triggers: u64,
    /// Messages refused (stranger, no secret, no DMARC pass): no reply was sent.
    pub refused: u64,
    /// Messages skipped as already handled (same Message-ID).
    pub duplicates: u64,
    /// Replies and notifications sent.
    pub replies: u64,
}

/// One entry of [`MailTelemetry::last_trigger`].
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct LastTrigger {
    /// The sender.
    pub from: String,
    /// The subject.
    pub subject: String,
    /// When it was handled.
    pub t: f64,
    /// `target` (photo accepted), `commands` (only commands ran) or `error: <reason>`.
    pub outcome: String,
}

/// The poller's end of the status.
pub type StatusTx = watch::Sender<MailTelemetry>;

/// Unix time now, s.
pub fn now_s() -> f64 {
    crate::clock::unix_now().as_secs_f64()
}
