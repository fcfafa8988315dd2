//! The email photo trigger (gcs.md §3): a user mails a photo of the person (and/or text
//! commands, drone.md §4.6) to the station's mailbox; the station makes the photo the target
//! through the same GHD path as an upload, runs the commands and replies with the outcome.
//!
//! Files: [`config`] (`[mail]`), [`tls`] (the connection), [`context`] (what the tasks share:
//! a fetched message and the processing context), [`fetch_imap`] / [`fetch_pop3`] (the two ways in),
//! [`parse`] and [`authorise`] (pure, fuzzed), [`store`] (handled Message-IDs), [`process`]
//! (one message), [`target`] (photo → target), [`reply`] (SMTP), [`notify`], [`poller`] (the
//! task), [`status`] (the telemetry's `mail` object). No HTTP here: photos and commands go
//! through the app's state ([`crate::app::AppState`]) exactly as an upload or a REST command
//! does, with the sender as the client.

pub mod authorise;
pub mod config;
pub mod context;
pub mod fetch_imap;
pub mod fetch_pop3;
pub mod notify;
pub mod parse;
pub mod poller;
pub mod process;
pub mod reply;
pub mod status;
pub mod store;
pub mod target;
pub mod tls;

use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

use tokio::sync::watch;
use tokio::task::JoinHandle;

pub use config::{MailConfig, MailConfigError};
pub use status::MailTelemetry;

use crate::app::AppState;

/// Why the mail trigger could not start (a configuration problem: the station refuses to
/// start rather than silently not reading mail).
#[derive(Debug, thiserror::Error)]
pub enum MailError {
    /// The configuration is unusable.
    #[error(transparent)]
    Config(#[from] MailConfigError),
    /// TLS or SMTP set-up failed.
    #[error("mail: {0}")]
    Setup(String),
    /// The seen-message store cannot be opened.
    #[error("mail: cannot open the seen-message store in {dir}: {err}")]
    Store {
        /// The data directory.
        dir: String,
        /// The OS error.
        err: std::io::Error,
    },
}

/// The running mail trigger.
pub struct MailHandle {
    stop: watch::Sender<bool>,
    tasks: Vec<JoinHandle<()>>,
}

/// Starts the poller (and the notifier when asked for); `status` is published into the
/// telemetry. Blocking set-up (reading the store, CA file) is small and done here once.
pub fn spawn(
    cfg: MailConfig,
    data_dir: &Path,
    app: AppState,
    status: watch::Sender<MailTelemetry>,
) -> Result<MailHandle, MailError> {
    cfg.validate()?;
    let password = cfg.password()?;
    let tls = tls::client_for(&cfg).map_err(MailError::Setup)?;
    let replier = reply::Replier::new(&cfg).map_err(MailError::Setup)?;
    let store = store::SeenStore::open(data_dir).map_err(|err| MailError::Store {
        dir: data_dir.display().to_string(),
        err,
    })?;
    status.send_modify(|s| s.enabled = true);
    let notify = cfg.notify.acquired || cfg.notify.lost;
    let ctx = Arc::new(context::Context::new(
        cfg, app, replier, password, tls, store, status,
    ));
    let (stop, stopped) = watch::channel(false);
    let mut tasks = vec![tokio::spawn(poller::run(ctx.clone(), stopped.clone()))];
    if notify {
        tasks.push(tokio::spawn(notify::run(ctx, stopped)));
    }
    Ok(MailHandle { stop, tasks })
}

impl MailHandle {
    /// Stops the tasks: a message being processed finishes (bounded by the timeouts), at
    /// most 5 s, then the tasks are aborted.
    pub async fn shutdown(self) {
        self.stop.send_replace(true);
        for mut task in self.tasks {
            if tokio::time::timeout(Duration::from_secs(5), &mut task)
                .await
                .is_err()
            {
                task.abort();
            }
        }
    }
}
