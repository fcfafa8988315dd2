//! One raw message → what the station needs from it (gcs.md §3): sender, subject, Message-ID,
//! plain-text body, the image parts to try as the target photo, and the attachments that were
//! skipped with the reason.
//!
//! MIME, base64, quoted-printable, charsets, nested multiparts and forwarded messages
//! (`message/rfc822` parts) are decoded by mail-parser; this file only walks the result under
//! the size limits. It is pure (no I/O, no OpenCV, no tokio) so the fuzz crate can build it by
//! path (`fuzz/fuzz_targets/mail_parse.rs`).

use mail_parser::{Message, MessageParser, MimeHeaders, PartType};

/// Size limits of gcs.md §3.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// Largest whole message, bytes.
    pub max_message_bytes: u64,
    /// Largest image attachment, bytes.
    pub max_attachment_bytes: u64,
    /// Images tried, at most.
    pub max_attachments: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_message_bytes: 30 * 1024 * 1024,
            max_attachment_bytes: 20 * 1024 * 1024,
            max_attachments: 8,
        }
    }
}

/// An image part to try as the target photo.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ImagePart {
    /// File name (or the content type when the part has none).
    pub name: String,
    /// Decoded bytes.
    pub bytes: Vec<u8>,
}

/// An attachment that was not tried, and why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Skipped {
    /// Not a JPEG or PNG.
    NotImage {
        /// File name or content type.
        name: String,
        /// Its content type.
        content_type: String,
    },
    /// Over `max_attachment_bytes`.
    TooLarge {
        /// File name or content type.
        name: String,
        /// Decoded size.
        bytes: u64,
    },
    /// Beyond `max_attachments` images.
    OverCount {
        /// File name or content type.
        name: String,
    },
}

impl std::fmt::Display for Skipped {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Skipped::NotImage { name, content_type } => {
                write!(f, "{name}: not a JPEG or PNG image ({content_type})")
            }
            Skipped::TooLarge { name, bytes } => {
                write!(f, "{name}: {bytes} bytes is over the attachment limit")
            }
            Skipped::OverCount { name } => write!(f, "{name}: too many images, not tried"),
        }
    }
}

/// What the station reads from one message.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Inbound {
    /// The first From address, lower-cased; `None` when absent or unparseable.
    pub from: Option<String>,
    /// Subject (empty when absent).
    pub subject: String,
    /// Message-ID without angle brackets.
    pub message_id: Option<String>,
    /// The plain-text body (HTML converted to text when there is no text part).
    pub text: String,
    /// Image parts to try, in message order.
    pub images: Vec<ImagePart>,
    /// Attachments not tried.
    pub skipped: Vec<Skipped>,
    /// Every `Authentication-Results` header value, as written.
    pub auth_results: Vec<String>,
    /// Some part's transfer encoding was damaged (e.g. truncated base64).
    pub encoding_problem: bool,
}

/// Why a message could not be read at all.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ParseError {
    /// No bytes, or only whitespace.
    Empty,
    /// Over `max_message_bytes`.
    TooLarge {
        /// Its size.
        bytes: u64,
        /// The limit.
        max: u64,
    },
    /// Not a message mail-parser can read.
    Malformed,
}

impl std::fmt::Display for ParseError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ParseError::Empty => write!(f, "the message is empty"),
            ParseError::TooLarge { bytes, max } => {
                write!(f, "the message is {bytes} bytes, over the {max}-byte limit")
            }
            ParseError::Malformed => write!(f, "the message cannot be parsed"),
        }
    }
}

impl std::error::Error for ParseError {}

/// Nested forwarded messages followed, at most (mail-parser has its own limit too).
const MAX_DEPTH: usize = 4;

/// Parses `raw` under `limits`.
pub fn parse(raw: &[u8], limits: &Limits) -> Result<Inbound, ParseError> {
    let size = raw.len() as u64;
    if size > limits.max_message_bytes {
        return Err(ParseError::TooLarge {
            bytes: size,
            max: limits.max_message_bytes,
        });
    }
    if raw.iter().all(u8::is_ascii_whitespace) {
        return Err(ParseError::Empty);
    }
    let msg = MessageParser::default()
        .parse(raw)
        .ok_or(ParseError::Malformed)?;
    Ok(headers_of(&msg).with_body(&msg, limits))
}

/// The header fields only (for a message too large to fetch whole: the header is enough to
/// decide whether its sender gets a reply).
pub fn parse_headers(raw: &[u8]) -> Option<Inbound> {
    let msg = MessageParser::default().parse_headers(raw)?;
    Some(headers_of(&msg))
}

fn headers_of(msg: &Message<'_>) -> Inbound {
    Inbound {
        from: msg
            .from()
            .and_then(|a| a.first())
            .and_then(|a| a.address())
            .map(|a| a.trim().to_ascii_lowercase())
            .filter(|a| !a.is_empty()),
        subject: msg.subject().unwrap_or("").to_owned(),
        message_id: msg
            .message_id()
            .map(str::trim)
            .filter(|id| !id.is_empty())
            .map(str::to_owned),
        auth_results: msg
            .header_values("Authentication-Results")
            .filter_map(|v| v.as_text().map(str::to_owned))
            .collect(),
        ..Inbound::default()
    }
}

impl Inbound {
    fn with_body(mut self, msg: &Message<'_>, limits: &Limits) -> Inbound {
        self.text = (0..msg.text_body_count())
            .filter_map(|i| msg.body_text(i))
            .collect::<Vec<_>>()
            .join("\n");
        self.walk(msg, limits, 0);
        self
    }

    fn walk(&mut self, msg: &Message<'_>, limits: &Limits, depth: usize) {
        for (i, part) in msg.parts.iter().enumerate() {
            self.encoding_problem |= part.is_encoding_problem;
            let bytes = match &part.body {
                PartType::Binary(b) | PartType::InlineBinary(b) => b.as_ref(),
                PartType::Message(inner) if depth < MAX_DEPTH => {
                    self.walk(inner, limits, depth + 1);
                    continue;
                }
                _ => continue,
            };
            let ctype = part
                .content_type()
                .map(|c| match c.subtype() {
                    Some(sub) => format!("{}/{}", c.ctype(), sub),
                    None => c.ctype().to_owned(),
                })
                .unwrap_or_else(|| "application/octet-stream".to_owned())
                .to_ascii_lowercase();
            let name = part
                .attachment_name()
                .map(str::to_owned)
                .unwrap_or_else(|| format!("part {} ({ctype})", i + 1));
            self.consider(name, ctype, bytes, limits);
        }
    }

    fn consider(&mut self, name: String, content_type: String, bytes: &[u8], limits: &Limits) {
        if !is_jpeg_or_png(bytes) {
            self.skipped.push(Skipped::NotImage { name, content_type });
        } else if bytes.len() as u64 > limits.max_attachment_bytes {
            self.skipped.push(Skipped::TooLarge {
                name,
                bytes: bytes.len() as u64,
            });
        } else if self.images.len() >= limits.max_attachments {
            self.skipped.push(Skipped::OverCount { name });
        } else {
            self.images.push(ImagePart {
                name,
                bytes: bytes.to_vec(),
            });
        }
    }
}

/// Whether the bytes start like a JPEG or a PNG (the decoders the station has): the content
/// type a phone writes is not trusted either way.
pub fn is_jpeg_or_png(b: &[u8]) -> bool {
    b.starts_with(&[0xFF, 0xD8, 0xFF]) || b.starts_with(b"\x89PNG\r\n\x1a\n")
}

/// The command line of a body (drone.md §4.6): the first line whose first word is a command
/// keyword (`ACTD`, `AUTO…`, `MOVX…`, `RECV`, `RECB`), with `secret` removed. Quoted lines
/// (`>`) and everything after a signature delimiter (`-- `) are not read, so a reply quoting an
/// earlier command never repeats it; prose lines are ignored.
pub fn command_line(text: &str, secret: &str) -> Option<String> {
    for line in text.lines() {
        if line == "-- " || line.trim_end() == "--" {
            break;
        }
        let line = line.trim();
        if line.starts_with('>') {
            continue;
        }
        let cleaned = if secret.is_empty() {
            line.to_owned()
        } else {
            line.replace(secret, " ")
        };
        let first = cleaned.split_whitespace().next().unwrap_or("");
        if is_command_word(first) {
            return Some(cleaned.split_whitespace().collect::<Vec<_>>().join(" "));
        }
    }
    None
}

/// A word that is meant as a command, well-formed or not: `ACTD`, `RECV`, `RECB`, `AUTO`
/// and digits, `MOVX` and a sign (so "Automobile" is prose, "AUTO7" a bad command).
fn is_command_word(w: &str) -> bool {
    let up = w.to_ascii_uppercase();
    if ["ACTD", "RECV", "RECB"].contains(&up.as_str()) {
        return true;
    }
    if let Some(rest) = up.strip_prefix("AUTO") {
        return !rest.is_empty() && rest.bytes().all(|b| b.is_ascii_digit());
    }
    up.strip_prefix("MOVX")
        .is_some_and(|rest| rest.starts_with('P') || rest.starts_with('N'))
}

#[cfg(test)]
mod tests {
    use super::*;

    const JPEG: &[u8] = &[0xFF, 0xD8, 0xFF, 0xE0, 1, 2, 3, 0xFF, 0xD9];

    fn b64(data: &[u8]) -> String {
        const T: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        let mut out = String::new();
        for c in data.chunks(3) {
            let n = (u32::from(c[0]) << 16)
                | (u32::from(*c.get(1).unwrap_or(&0)) << 8)
                | u32::from(*c.get(2).unwrap_or(&0));
            for i in 0..4 {
                if i <= c.len() {
                    out.push(T[(n >> (18 - 6 * i) & 63) as usize] as char);
                } else {
                    out.push('=');
                }
            }
        }
        out
    }

    fn with_attachment(ctype: &str, name: &str, data: &[u8]) -> Vec<u8> {
        format!(
            "From: Alice <Alice@Example.org>\r\nSubject: target\r\nMessage-ID: <m1@example.org>\r\n\
             MIME-Version: 1.0\r\nContent-Type: multipart/mixed; boundary=\"XX\"\r\n\r\n\
             --XX\r\nContent-Type: text/plain; charset=utf-8\r\n\r\nHello\r\nACTD AUTO1\r\n\
             --XX\r\nContent-Type: {ctype}; name=\"{name}\"\r\nContent-Transfer-Encoding: base64\r\n\
             Content-Disposition: attachment; filename=\"{name}\"\r\n\r\n{}\r\n--XX--\r\n",
            b64(data)
        )
        .into_bytes()
    }

    #[test]
    fn a_photo_mail_yields_sender_text_and_image() {
        let raw = with_attachment("image/jpeg", "p.jpg", JPEG);
        let m = parse(&raw, &Limits::default()).unwrap();
        assert_eq!(m.from.as_deref(), Some("alice@example.org"));
        assert_eq!(m.subject, "target");
        assert_eq!(m.message_id.as_deref(), Some("m1@example.org"));
        assert!(m.text.contains("ACTD AUTO1"));
        assert_eq!(m.images.len(), 1);
        assert_eq!(m.images[0].bytes, JPEG);
        assert_eq!(m.images[0].name, "p.jpg");
        assert!(m.skipped.is_empty());
    }

    #[test]
    fn content_is_sniffed_not_trusted() {
        let zip = b"PK\x03\x04 a zip file";
        let m = parse(
            &with_attachment("image/jpeg", "x.jpg", zip),
            &Limits::default(),
        )
        .unwrap();
        assert!(m.images.is_empty());
        assert!(matches!(&m.skipped[0], Skipped::NotImage { name, .. } if name == "x.jpg"));
        let m = parse(
            &with_attachment("application/octet-stream", "y.bin", JPEG),
            &Limits::default(),
        )
        .unwrap();
        assert_eq!(
            m.images.len(),
            1,
            "a JPEG sent as octet-stream is still a JPEG"
        );
    }

    #[test]
    fn limits_apply() {
        let raw = with_attachment("image/jpeg", "p.jpg", JPEG);
        let small = Limits {
            max_attachment_bytes: 4,
            ..Limits::default()
        };
        let m = parse(&raw, &small).unwrap();
        assert!(matches!(m.skipped[0], Skipped::TooLarge { bytes: 9, .. }));
        let tiny = Limits {
            max_message_bytes: 10,
            ..Limits::default()
        };
        assert!(matches!(
            parse(&raw, &tiny),
            Err(ParseError::TooLarge { max: 10, .. })
        ));
        let none = Limits {
            max_attachments: 0,
            ..Limits::default()
        };
        assert!(matches!(
            parse(&raw, &none).unwrap().skipped[0],
            Skipped::OverCount { .. }
        ));
        assert_eq!(parse(b"", &Limits::default()), Err(ParseError::Empty));
        assert_eq!(parse(b" \r\n ", &Limits::default()), Err(ParseError::Empty));
    }

    #[test]
    fn forwarded_messages_are_searched() {
        let inner = String::from_utf8(with_attachment(
            "image/png",
            "fw.png",
            b"\x89PNG\r\n\x1a\nxx",
        ))
        .unwrap();
        let raw = format!(
            "From: bob@example.org\r\nSubject: Fwd\r\nMIME-Version: 1.0\r\n\
             Content-Type: multipart/mixed; boundary=\"OUT\"\r\n\r\n\
             --OUT\r\nContent-Type: text/plain\r\n\r\nsee below\r\n\
             --OUT\r\nContent-Type: message/rfc822\r\n\r\n{inner}\r\n--OUT--\r\n"
        );
        let m = parse(raw.as_bytes(), &Limits::default()).unwrap();
        assert_eq!(m.from.as_deref(), Some("bob@example.org"));
        assert_eq!(m.images.len(), 1, "{m:?}");
        assert_eq!(m.images[0].name, "fw.png");
        assert_eq!(m.message_id, None);
    }

    #[test]
    fn eight_bit_headers_and_auth_results_are_read() {
        let raw = b"From: J\xc3\xbcrgen <j@example.org>\r\nSubject: Gr\xfc\xdfe \xff\r\n\
            Authentication-Results: mx.example.org; dmarc=pass header.from=example.org\r\n\r\nbody\r\n";
        let m = parse(raw, &Limits::default()).unwrap();
        assert_eq!(m.from.as_deref(), Some("j@example.org"));
        assert!(m.subject.starts_with("Gr"));
        assert_eq!(m.auth_results.len(), 1);
        assert!(m.auth_results[0].contains("dmarc=pass"));
        let h = parse_headers(raw).unwrap();
        assert_eq!(h.from.as_deref(), Some("j@example.org"));
        assert!(h.text.is_empty());
    }

    #[test]
    fn the_command_line_is_found_in_prose() {
        let body = "Hi,\nplease find him.\n  actd auto1 \nthanks\n";
        assert_eq!(command_line(body, "").as_deref(), Some("actd auto1"));
        assert_eq!(
            command_line("ACTD sesame AUTO3", "sesame").as_deref(),
            Some("ACTD AUTO3")
        );
        assert_eq!(command_line("> ACTD AUTO1\nok", ""), None, "quoted");
        assert_eq!(
            command_line("hello\n-- \nACTD AUTO1", ""),
            None,
            "signature"
        );
        assert_eq!(
            command_line("AUTO9 now", "").as_deref(),
            Some("AUTO9 now"),
            "a bad command line is still returned (and then refused by name)"
        );
        assert_eq!(command_line("Automobile", ""), None, "prose");
        assert_eq!(command_line("movxp3yq2", "").as_deref(), Some("movxp3yq2"));
        assert_eq!(command_line("just a photo", ""), None);
    }
}
