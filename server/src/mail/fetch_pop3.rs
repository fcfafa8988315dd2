//! Reading the mailbox over POP3 (gcs.md §3, what the source used): one session per poll —
//! log in, list messages with their UIDL and size, fetch each (`RETR`, or only the header with
//! `TOP n 0` for a message over the size limit), `DELE` the processed ones, `QUIT` (which is
//! when the server really deletes them: a session cut short deletes nothing, RFC 1939 §6).
//! Implicit TLS (port 995) or plain on loopback; async-pop has no STLS.

use std::time::Duration;

use async_pop::response::list::ListResponse;
use async_pop::response::types::DataType;
use async_pop::response::uidl::UidlResponse;

use super::config::MailConfig;
use super::context::Fetched;
use super::tls::{bounded, connect, MailStream, Tls};

/// One message in the drop.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Listed {
    /// Message number in this session.
    pub number: usize,
    /// Its unique id (stable across sessions).
    pub uidl: String,
    /// Size, bytes.
    pub size: u64,
}

/// A logged-in POP3 session.
pub struct Pop3 {
    client: async_pop::Client<MailStream>,
    timeout: Duration,
}

impl Pop3 {
    /// Connects and logs in per `cfg`.
    pub async fn connect(
        cfg: &MailConfig,
        password: &str,
        tls: Option<&Tls>,
    ) -> Result<Pop3, String> {
        let timeout = Duration::from_secs(cfg.timeout_s);
        let stream = connect(cfg, tls, no_stls).await?;
        let mut client = bounded(timeout, async_pop::new(stream)).await?;
        bounded(timeout, client.login(&cfg.username, password))
            .await
            .map_err(|e| format!("POP3 login as {}: {e}", cfg.username))?;
        Ok(Pop3 { client, timeout })
    }

    /// The messages in the drop, in order.
    pub async fn list(&mut self) -> Result<Vec<Listed>, String> {
        let uidl = bounded(self.timeout, self.client.uidl(None)).await?;
        let list = bounded(self.timeout, self.client.list(None)).await?;
        let UidlResponse::Multiple(uidl) = uidl else {
            return Err("POP3 UIDL: expected a listing".into());
        };
        let sizes: Vec<(usize, u64)> = match list {
            ListResponse::Multiple(l) => l
                .items()
                .iter()
                .filter_map(|s| Some((s.counter().value().ok()?, s.size().value().ok()? as u64)))
                .collect(),
            ListResponse::Single(s) => s
                .counter()
                .value()
                .ok()
                .zip(s.size().value().ok())
                .map(|(n, z)| (n, z as u64))
                .into_iter()
                .collect(),
        };
        let mut out = Vec::new();
        for item in uidl.items() {
            let Ok(number) = item.index().value() else {
                continue;
            };
            let Some(&(_, size)) = sizes.iter().find(|(n, _)| *n == number) else {
                continue;
            };
            out.push(Listed {
                number,
                uidl: item.id().as_str_lossy().into_owned(),
                size,
            });
        }
        out.sort_by_key(|l| l.number);
        Ok(out)
    }

    /// The message, whole when it is at most `max` bytes, else only its header.
    pub async fn fetch(&mut self, m: &Listed, max: u64) -> Result<Fetched, String> {
        let whole = m.size <= max;
        let raw = if whole {
            bounded(self.timeout, self.client.retr(m.number)).await?
        } else {
            bounded(self.timeout, self.client.top(m.number, 0)).await?
        };
        Ok(Fetched {
            raw: raw.to_vec(),
            size: m.size,
            whole,
        })
    }

    /// Marks a message for deletion at [`Pop3::quit`].
    pub async fn dele(&mut self, number: usize) -> Result<(), String> {
        bounded(self.timeout, self.client.dele(number))
            .await
            .map(drop)
    }

    /// Ends the session; the server deletes the `DELE`d messages now.
    pub async fn quit(mut self) -> Result<(), String> {
        bounded(self.timeout, self.client.quit()).await.map(drop)
    }
}

/// POP3's STARTTLS step: there is none here (the config refuses `starttls` for POP3, see
/// [`super::config`]), so a connection never goes on in plain text by mistake.
async fn no_stls(_: tokio::net::TcpStream) -> Result<tokio::net::TcpStream, String> {
    Err("POP3 has no STARTTLS here: use tls = \"implicit\"".into())
}
