//! Replies and notifications over SMTP (gcs.md §3 "The station replies to the sender (lettre,
//! SMTP with TLS/STARTTLS and credentials) with the outcome"). Implicit TLS (465), STARTTLS
//! required (587; never an opportunistic downgrade) or plain on loopback; the roots are
//! lettre's webpki roots plus `mail.ca_file`.

use std::time::Duration;

use lettre::message::header::ContentType;
use lettre::message::{Attachment, Mailbox, MultiPart, SinglePart};
use lettre::transport::smtp::authentication::Credentials;
use lettre::transport::smtp::client::{Certificate, Tls, TlsParameters};
use lettre::{AsyncSmtpTransport, AsyncTransport, Message, Tokio1Executor};

use super::config::{MailConfig, TlsMode};

/// A file attached to a reply.
#[derive(Debug, Clone)]
pub struct Attached {
    /// File name.
    pub name: String,
    /// MIME type, e.g. `image/png`.
    pub content_type: &'static str,
    /// The bytes.
    pub bytes: Vec<u8>,
}

/// One outgoing mail.
#[derive(Debug, Clone)]
pub struct Outgoing {
    /// Recipient.
    pub to: String,
    /// Subject.
    pub subject: String,
    /// Plain-text body.
    pub body: String,
    /// The Message-ID this answers, if any (threads the reply).
    pub in_reply_to: Option<String>,
    /// Attachments.
    pub attachments: Vec<Attached>,
}

/// The SMTP client of the station.
#[derive(Clone)]
pub struct Replier {
    transport: AsyncSmtpTransport<Tokio1Executor>,
    from: Mailbox,
}

impl Replier {
    /// The client per `[mail.smtp]`; `None` when no SMTP host is configured.
    pub fn new(cfg: &MailConfig) -> Result<Option<Replier>, String> {
        let smtp = &cfg.smtp;
        if smtp.host.is_empty() {
            return Ok(None);
        }
        let from: Mailbox = smtp
            .from
            .parse()
            .map_err(|e| format!("mail.smtp.from {:?}: {e}", smtp.from))?;
        let tls = match smtp.tls {
            TlsMode::None => Tls::None,
            TlsMode::Implicit => Tls::Wrapper(params(&smtp.host, cfg)?),
            TlsMode::Starttls => Tls::Required(params(&smtp.host, cfg)?),
        };
        let mut builder = AsyncSmtpTransport::<Tokio1Executor>::builder_dangerous(&smtp.host)
            .port(smtp.port)
            .tls(tls)
            .timeout(Some(Duration::from_secs(cfg.timeout_s)));
        if !smtp.username.is_empty() {
            let pw = smtp.password().map_err(|e| e.to_string())?;
            builder = builder.credentials(Credentials::new(smtp.username.clone(), pw));
        }
        Ok(Some(Replier {
            transport: builder.build(),
            from,
        }))
    }

    /// Sends one mail.
    pub async fn send(&self, out: Outgoing) -> Result<(), String> {
        let to: Mailbox = out
            .to
            .parse()
            .map_err(|e| format!("recipient {:?}: {e}", out.to))?;
        let mut builder = Message::builder()
            .from(self.from.clone())
            .to(to)
            .subject(out.subject)
            .date_now();
        if let Some(id) = out.in_reply_to {
            let id = format!("<{id}>");
            builder = builder.in_reply_to(id.clone()).references(id);
        }
        // Mark it automatic (RFC 3834) so vacation responders do not answer it.
        builder = builder.raw_header(lettre::message::header::HeaderValue::new(
            lettre::message::header::HeaderName::new_from_ascii_str("Auto-Submitted"),
            "auto-replied".into(),
        ));
        let mut parts = MultiPart::mixed().singlepart(SinglePart::plain(out.body));
        for a in out.attachments {
            let ctype = ContentType::parse(a.content_type).map_err(|e| e.to_string())?;
            parts = parts.singlepart(Attachment::new(a.name).body(a.bytes, ctype));
        }
        let msg = builder.multipart(parts).map_err(|e| e.to_string())?;
        self.transport
            .send(msg)
            .await
            .map(drop)
            .map_err(|e| format!("SMTP: {e}"))
    }
}

fn params(host: &str, cfg: &MailConfig) -> Result<TlsParameters, String> {
    let mut b = TlsParameters::builder(host.to_owned());
    if !cfg.ca_file.as_os_str().is_empty() {
        let pem = std::fs::read(&cfg.ca_file)
            .map_err(|e| format!("ca_file {}: {e}", cfg.ca_file.display()))?;
        for cert in split_pem(&pem) {
            b = b.add_root_certificate(Certificate::from_pem(&cert).map_err(|e| e.to_string())?);
        }
    }
    b.build_rustls().map_err(|e| e.to_string())
}

/// Each `BEGIN CERTIFICATE` block of a PEM bundle (lettre takes one certificate at a time).
fn split_pem(pem: &[u8]) -> Vec<Vec<u8>> {
    let text = String::from_utf8_lossy(pem);
    let mut out = Vec::new();
    let mut cur = String::new();
    for line in text.lines() {
        if line.starts_with("-----BEGIN CERTIFICATE") {
            cur.clear();
        }
        cur.push_str(line);
        cur.push('\n');
        if line.starts_with("-----END CERTIFICATE") {
            out.push(std::mem::take(&mut cur).into_bytes());
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pem_bundles_are_split() {
        let pem = b"junk\n-----BEGIN CERTIFICATE-----\nAAA\n-----END CERTIFICATE-----\n\
            -----BEGIN CERTIFICATE-----\nBBB\n-----END CERTIFICATE-----\n";
        let certs = split_pem(pem);
        assert_eq!(certs.len(), 2);
        assert!(String::from_utf8_lossy(&certs[1]).contains("BBB"));
    }

    #[test]
    fn no_smtp_host_means_no_replies() {
        assert!(Replier::new(&MailConfig::default()).unwrap().is_none());
        let bad = MailConfig {
            smtp: super::super::config::SmtpConfig {
                host: "127.0.0.1".into(),
                from: "not an address".into(),
                tls: TlsMode::None,
                ..Default::default()
            },
            ..MailConfig::default()
        };
        assert!(Replier::new(&bad).is_err());
    }
}
