//! Fuzz the email trigger's parser and authorisation (gcs.md §3): any bytes from the mailbox
//! must never panic, and what the parser returns must respect the limits (images counted and
//! sized, each a JPEG or PNG by its bytes). The station's own files are built by path, so the
//! fuzzer needs neither OpenCV nor tokio.
#![no_main]

use libfuzzer_sys::fuzz_target;

// Siblings at the crate root, as in server/src/mail/ (authorise.rs uses `super::parse`).
#[path = "../../server/src/mail/authorise.rs"]
mod authorise;
#[path = "../../server/src/mail/parse.rs"]
mod parse;

use authorise::{authorise, Policy};
use parse::{command_line, is_jpeg_or_png, parse, parse_headers, Limits};

fuzz_target!(|data: &[u8]| {
    let limits = Limits {
        max_message_bytes: 1 << 20,
        max_attachment_bytes: 4096,
        max_attachments: 2,
    };
    let _ = parse_headers(data);
    let Ok(msg) = parse(data, &limits) else {
        return;
    };
    assert!(msg.images.len() <= limits.max_attachments);
    for image in &msg.images {
        assert!(image.bytes.len() as u64 <= limits.max_attachment_bytes);
        assert!(is_jpeg_or_png(&image.bytes));
    }
    let allow = vec!["alice@example.org".to_owned(), "@example.net".to_owned()];
    let policy = Policy {
        allow_from: &allow,
        secret: "sesame",
        trust_auth_results: "mx.example.org",
    };
    if let Ok(sender) = authorise(&msg, &policy) {
        assert!(sender.ends_with("@example.org") || sender.ends_with("@example.net"));
        assert!(msg.subject.contains("sesame") || msg.text.contains("sesame"));
    }
    if let Some(line) = command_line(&msg.text, "sesame") {
        assert!(!line.contains("sesame"));
    }
});
