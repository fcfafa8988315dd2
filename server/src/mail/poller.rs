//! The mail poller task (gcs.md §3 "this station keeps both links and reads mail at any
//! time"): a tokio task beside the pursuit loop that connects, handles what is waiting, waits
//! for more (IMAP IDLE, else every `poll_s`), and on any failure reconnects after an
//! exponential backoff capped at `backoff_max_s`. A dead or slow server only ever delays the
//! mail: every exchange is bounded and the loop never waits on this task.

use std::sync::Arc;
use std::time::Duration;

use tokio::sync::watch;

use super::config::Protocol;
use super::context::Context;
use super::fetch_imap::Imap;
use super::fetch_pop3::Pop3;
use super::process::{handle, Disposition};
use super::store::uidl_key;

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
