//! One fetched message, start to finish (gcs.md §3): parse → authorise (a refusal is logged
//! with the sender and gets no reply) → duplicate check → the images tried in order until
//! one becomes the target → the body's text commands → the reply → the Message-ID recorded.
//! Returns what the fetcher does with the message on the server.
//!
//! Commands run only after a photo was accepted, or when the message carries no image at
//! all: `ACTD AUTO1` with a photo GHD refused must not arm the autopilot on an older target.

use super::authorise::{authorise, Policy};
use super::context::{Context, Fetched};
use super::parse::{self, Inbound, ParseError};
use super::reply::{Attached, Outgoing};
use super::status::{now_s, LastTrigger};
use super::store::message_key;
use super::target::{self, Accepted};

/// What the fetcher does with a message after [`handle`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Disposition {
    /// Processed: delete (POP3) / flag seen (IMAP).
    Done,
    /// Refused or unreadable: leave it (or delete it when `keep_rejected = false`).
    Rejected,
    /// Not processed (the station could not record it): leave it for the next check.
    Retry,
}

/// What the photo and commands of an allowed message came to.
#[derive(Debug, Default)]
struct Report {
    accepted: Option<(String, Accepted)>,
    photo_errors: Vec<String>,
    commands: Option<Result<String, String>>,
    problems: Vec<String>,
}

impl Report {
    fn outcome(&self) -> String {
        if self.accepted.is_some() {
            return "target".into();
        }
        match (&self.commands, self.first_problem()) {
            (Some(Ok(_)), None) => "commands".into(),
            (_, Some(p)) => format!("error: {p}"),
            (Some(Err(e)), None) => format!("error: {e}"),
            (None, None) => "error: nothing to do".into(),
        }
    }

    fn first_problem(&self) -> Option<&String> {
        self.problems.first().or(self.photo_errors.first())
    }

    fn triggered(&self) -> bool {
        self.accepted.is_some() || matches!(self.commands, Some(Ok(_)))
    }
}

/// Handles one message.
pub async fn handle(ctx: &Context, fetched: Fetched) -> Disposition {
    let limits = ctx.limits();
    let Fetched { raw, size, whole } = fetched;
    // Decoding up to `max_message_bytes` of MIME (base64 of every part) is CPU work: it runs
    // on a blocking thread, not on the executor the HTTP server and the streams share.
    let parsing = tokio::task::spawn_blocking(move || {
        let parsed = if whole {
            parse::parse(&raw, &limits)
        } else {
            parse::parse_headers(&raw).ok_or(ParseError::Malformed)
        };
        parsed.map(|m| (m, raw))
    });
    let parsed = match parsing.await {
        Ok(parsed) => parsed,
        // A parser panic on a hostile message is one more unreadable message.
        Err(e) if e.is_panic() => {
            tracing::warn!("mail: the parser panicked");
            Err(ParseError::Malformed)
        }
        // Cancelled: the runtime is stopping; the message stays for the next start.
        Err(_) => return Disposition::Retry,
    };
    let (msg, raw) = match parsed {
        Ok(parsed) => parsed,
        Err(e) => {
            tracing::warn!("mail: unreadable message ({size} bytes) dropped: {e}");
            ctx.count(|s| s.processed += 1);
            return Disposition::Rejected;
        }
    };
    let policy = Policy {
        allow_from: &ctx.cfg.allow_from,
        secret: &ctx.cfg.secret,
        trust_auth_results: &ctx.cfg.trust_auth_results,
    };
    let sender = match authorise(&msg, &policy) {
        Ok(s) => s,
        Err(refusal) => {
            tracing::warn!(
                "mail: refused, no reply: {refusal} (subject {:?})",
                msg.subject
            );
            ctx.count(|s| {
                s.processed += 1;
                s.refused += 1;
            });
            return Disposition::Rejected;
        }
    };
    // Keyed only once authorised: a refused message is never recorded, so a stranger's mail
    // without a Message-ID is not hashed whole. A Message-ID is the key as it is; hashing
    // the whole message is CPU work like the parse, on a blocking thread.
    let key = match msg.message_id.as_deref() {
        Some(id) => message_key(Some(id), &raw),
        None => match tokio::task::spawn_blocking(move || message_key(None, &raw)).await {
            Ok(key) => key,
            // Cancelled: the runtime is stopping; the message stays for the next start.
            Err(_) => return Disposition::Retry,
        },
    };
    if ctx.seen(&key) {
        tracing::info!("mail: {key} from {sender} already handled, not again");
        ctx.count(|s| {
            s.processed += 1;
            s.duplicates += 1;
        });
        return Disposition::Done;
    }
    let report = if whole {
        run(ctx, &msg, &sender).await
    } else {
        Report {
            problems: vec![ParseError::TooLarge {
                bytes: size,
                max: limits.max_message_bytes,
            }
            .to_string()],
            ..Report::default()
        }
    };
    let outcome = report.outcome();
    tracing::info!("mail from {sender} ({:?}): {outcome}", msg.subject);
    // Recorded before the reply and before the server is told: a crash after this point
    // never triggers twice; one before it leaves the message on the server.
    if let Err(e) = ctx.record(&key) {
        tracing::error!("mail: cannot record {key}: {e}; leaving the message on the server");
        return Disposition::Retry;
    }
    ctx.count(|s| {
        s.processed += 1;
        if report.triggered() {
            s.triggers += 1;
        }
        s.last_trigger = Some(LastTrigger {
            from: sender.clone(),
            subject: msg.subject.clone(),
            t: now_s(),
            outcome: outcome.clone(),
        });
    });
    if report.triggered() {
        ctx.set_notify_to(&sender);
    }
    ctx.send(compose(&msg, &sender, &report, &outcome)).await;
    if report.triggered() {
        Disposition::Done
    } else {
        Disposition::Rejected
    }
}

async fn run(ctx: &Context, msg: &Inbound, sender: &str) -> Report {
    let mut report = Report::default();
    if msg.encoding_problem && msg.images.is_empty() {
        report
            .problems
            .push("a part of the message is damaged (bad transfer encoding)".into());
    }
    for image in &msg.images {
        match target::apply(&ctx.app, image.bytes.clone(), sender).await {
            Ok(acc) => {
                report.accepted = Some((image.name.clone(), acc));
                break;
            }
            Err(e) => {
                let photo = e.is_photo_problem();
                report.photo_errors.push(format!("{}: {}", image.name, e));
                if !photo {
                    break;
                }
            }
        }
    }
    let had_images = !msg.images.is_empty();
    if let Some(line) = parse::command_line(&msg.text, &ctx.cfg.secret) {
        report.commands = Some(if had_images && report.accepted.is_none() {
            Err("not run: no photo of this message was accepted".into())
        } else {
            ctx.commands(&line, sender)
        });
    }
    if !had_images && report.commands.is_none() {
        let why = if msg.skipped.is_empty() {
            "no JPEG or PNG photo and no command in the message".to_owned()
        } else {
            let list: Vec<String> = msg.skipped.iter().map(ToString::to_string).collect();
            format!("no usable photo: {}", list.join("; "))
        };
        report.problems.push(why);
    }
    report
}

fn compose(msg: &Inbound, sender: &str, r: &Report, outcome: &str) -> Outgoing {
    let mut body = String::new();
    let mut attachments = Vec::new();
    let subject = match &r.accepted {
        Some((name, acc)) => {
            body.push_str(&format!(
                "Target accepted from {name}.\nConfidence: {:.2}\nTemplate: {}x{} px (attached: template.png).\n\
                 Part boxes [x, y, w, h] in the photo (attached: parts.jpg):\n  head {:?}\n  \
                 shoulders {:?}\n  upper body {:?}\n  lower body {:?}\n  person {:?}\n",
                acc.info.confidence,
                acc.info.template.width,
                acc.info.template.height,
                acc.info.parts.head,
                acc.info.parts.shoulders,
                acc.info.parts.upper_body,
                acc.info.parts.lower_body,
                acc.info.parts.person,
            ));
            attachments.push(Attached {
                name: "template.png".into(),
                content_type: "image/png",
                bytes: acc.template_png.clone(),
            });
            attachments.push(Attached {
                name: "parts.jpg".into(),
                content_type: "image/jpeg",
                bytes: acc.annotated_jpeg.clone(),
            });
            "Target accepted".to_owned()
        }
        None if outcome == "commands" => "Commands accepted".to_owned(),
        None => "Not accepted".to_owned(),
    };
    for e in &r.photo_errors {
        body.push_str(&format!("Photo refused: {e}\n"));
    }
    for p in &r.problems {
        body.push_str(&format!("Problem: {p}\n"));
    }
    match &r.commands {
        Some(Ok(done)) => body.push_str(&format!("Commands: {done}\n")),
        Some(Err(e)) => body.push_str(&format!("Commands refused: {e}\n")),
        None => {}
    }
    body.push_str(&format!("\nOutcome: {outcome}\n-- \nPursuit GCS\n"));
    let orig = if msg.subject.is_empty() {
        String::new()
    } else {
        format!(" (Re: {})", msg.subject)
    };
    Outgoing {
        to: sender.to_owned(),
        subject: format!("[pursuit] {subject}{orig}"),
        body,
        in_reply_to: msg.message_id.clone(),
        attachments,
    }
}
