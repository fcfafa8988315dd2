//! Reading the mailbox over IMAP (gcs.md §3: "IMAP with IDLE for instant triggering is the
//! better default when the server offers it").
//!
//! One session: connect (implicit TLS, STARTTLS or plain on loopback), log in, select the
//! mailbox, then repeatedly list the unseen messages, fetch each with `BODY.PEEK[]` (so a
//! message that was not fully processed stays unseen), and wait — IDLE when the server has
//! it, else a sleep of `poll_s`. A message is flagged `\Seen` only after processing
//! ([`Imap::finish`]). Every exchange is bounded by `timeout_s`.

use std::time::Duration;

use async_imap::extensions::idle::IdleResponse;
use async_imap::Session;
use futures::TryStreamExt;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::sync::watch;

use super::config::{MailConfig, TlsMode};
use super::context::Fetched;
use super::tls::{bounded, connect, MailStream, Tls};

/// A logged-in IMAP session on the selected mailbox.
pub struct Imap {
    session: Session<MailStream>,
    /// The server offers IDLE (RFC 2177).
    pub idle: bool,
    timeout: Duration,
}

impl Imap {
    /// Connects and logs in per `cfg`.
    pub async fn connect(
        cfg: &MailConfig,
        password: &str,
        tls: Option<&Tls>,
    ) -> Result<Imap, String> {
        let timeout = Duration::from_secs(cfg.timeout_s);
        let stream = connect(cfg, tls, starttls).await?;
        let mut client = async_imap::Client::new(stream);
        if cfg.tls != TlsMode::Starttls {
            // The greeting (after STARTTLS there is none).
            bounded(timeout, client.read_response()).await?;
        }
        let mut session = bounded(timeout, async {
            client
                .login(&cfg.username, password)
                .await
                .map_err(|(e, _)| e)
        })
        .await
        .map_err(|e| format!("IMAP login as {}: {e}", cfg.username))?;
        bounded(timeout, session.select(&cfg.mailbox))
            .await
            .map_err(|e| format!("IMAP select {}: {e}", cfg.mailbox))?;
        let caps = bounded(timeout, session.capabilities()).await?;
        Ok(Imap {
            idle: cfg.idle && caps.has_str("IDLE"),
            session,
            timeout,
        })
    }

    /// UIDs of the unseen messages, oldest first. The server's unsolicited news so far is
    /// dropped first: the search sees everything it announced, and anything announced after
    /// this point wakes the next [`Imap::wait`] at once.
    pub async fn pending(&mut self) -> Result<Vec<u32>, String> {
        // NOOP is IMAP's poll (RFC 3501 §6.1.2): it lets the server sync the selected mailbox,
        // so mail delivered since the last command is in the search below, not the next one.
        bounded(self.timeout, self.session.noop()).await?;
        while self.session.unsolicited_responses.try_recv().is_ok() {}
        let uids = bounded(self.timeout, self.session.uid_search("UNSEEN")).await?;
        let mut uids: Vec<u32> = uids.into_iter().collect();
        uids.sort_unstable();
        Ok(uids)
    }

    /// The message `uid`, whole when it is at most `max` bytes, else only its header.
    pub async fn fetch(&mut self, uid: u32, max: u64) -> Result<Fetched, String> {
        let size = self
            .one(uid, "(UID RFC822.SIZE)")
            .await?
            .and_then(|f| f.size)
            .map(u64::from)
            .ok_or_else(|| format!("no RFC822.SIZE for UID {uid}"))?;
        let whole = size <= max;
        let query = if whole {
            "(UID BODY.PEEK[])"
        } else {
            "(UID BODY.PEEK[HEADER])"
        };
        let fetch = self
            .one(uid, query)
            .await?
            .ok_or_else(|| format!("UID {uid} vanished"))?;
        let raw = if whole { fetch.body() } else { fetch.header() };
        Ok(Fetched {
            raw: raw.unwrap_or_default().to_vec(),
            size,
            whole,
        })
    }

    async fn one(
        &mut self,
        uid: u32,
        query: &str,
    ) -> Result<Option<async_imap::types::Fetch>, String> {
        let timeout = self.timeout;
        bounded(timeout, async {
            let stream = self.session.uid_fetch(uid.to_string(), query).await?;
            let all: Vec<_> = stream.try_collect().await?;
            Ok::<_, async_imap::error::Error>(all.into_iter().find(|f| f.uid == Some(uid)))
        })
        .await
    }

    /// Marks `uid` processed: `\Seen`, and with `delete` also `\Deleted` + EXPUNGE.
    pub async fn finish(&mut self, uid: u32, delete: bool) -> Result<(), String> {
        let flags = if delete {
            "+FLAGS (\\Seen \\Deleted)"
        } else {
            "+FLAGS (\\Seen)"
        };
        let timeout = self.timeout;
        bounded(timeout, async {
            let stream = self.session.uid_store(uid.to_string(), flags).await?;
            let _: Vec<_> = stream.try_collect().await?;
            Ok::<_, async_imap::error::Error>(())
        })
        .await?;
        if delete {
            bounded(timeout, async {
                let stream = self.session.expunge().await?;
                let _: Vec<_> = stream.try_collect().await?;
                Ok::<_, async_imap::error::Error>(())
            })
            .await?;
        }
        Ok(())
    }

    /// Waits for new mail: IDLE (renewed every `renew`) when offered, else `poll`. Returns
    /// `None` when `stop` was raised.
    pub async fn wait(
        self,
        poll: Duration,
        renew: Duration,
        stop: &mut watch::Receiver<bool>,
    ) -> Result<Option<Imap>, String> {
        if !self.idle {
            tokio::select! {
                _ = stop.wait_for(|s| *s) => return Ok(None),
                _ = tokio::time::sleep(poll) => {}
            }
            return Ok(Some(self));
        }
        let Imap {
            session, timeout, ..
        } = self;
        let news = session.unsolicited_responses.clone();
        let mut handle = session.idle();
        bounded(timeout, handle.init()).await?;
        // Mail that arrived since the last search (announced before IDLE began) must not wait
        // for the next renewal.
        let woke = if news.try_recv().is_ok() {
            Some(Ok(IdleResponse::Timeout))
        } else {
            let (wait, _interrupt) = handle.wait_with_timeout(renew);
            tokio::select! {
                r = wait => Some(r),
                _ = stop.wait_for(|s| *s) => None,
            }
        };
        match woke {
            None => Ok(None),
            Some(Err(e)) => Err(format!("IMAP IDLE: {e}")),
            Some(Ok(r)) => {
                if r == IdleResponse::ManualInterrupt {
                    // The stream ended: the server closed the connection.
                    return Err("IMAP connection closed during IDLE".into());
                }
                let session = bounded(timeout, handle.done()).await?;
                Ok(Some(Imap {
                    session,
                    idle: true,
                    timeout,
                }))
            }
        }
    }

    /// Logs out (best effort).
    pub async fn logout(mut self) {
        let _ = bounded(self.timeout, self.session.logout()).await;
    }
}

/// The STARTTLS exchange (RFC 3501 §6.2.1) on the plain connection; returns it ready for the
/// TLS handshake. Read byte by byte so nothing of the handshake is consumed.
async fn starttls(mut tcp: tokio::net::TcpStream) -> Result<tokio::net::TcpStream, String> {
    let greeting = read_line(&mut tcp).await?;
    if !greeting.starts_with("* OK") {
        return Err(format!("unexpected IMAP greeting {greeting:?}"));
    }
    tcp.write_all(b"s1 STARTTLS\r\n")
        .await
        .map_err(|e| e.to_string())?;
    loop {
        let line = read_line(&mut tcp).await?;
        if line.starts_with("s1 OK") {
            return Ok(tcp);
        }
        if line.starts_with("s1 ") {
            return Err(format!("the server refused STARTTLS: {line}"));
        }
    }
}

async fn read_line(tcp: &mut tokio::net::TcpStream) -> Result<String, String> {
    let mut line = Vec::new();
    while line.len() < 8192 {
        let b = tcp.read_u8().await.map_err(|e| e.to_string())?;
        if b == b'\n' {
            return Ok(String::from_utf8_lossy(&line).trim_end().to_owned());
        }
        line.push(b);
    }
    Err("IMAP line too long".into())
}
