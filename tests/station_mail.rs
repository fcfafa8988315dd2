//! The email photo trigger end to end (gcs.md §3, issue 22): a real station with the
//! simulator reads a real mailbox — OpenSMTPD + Dovecot on loopback (tests/support/mail.rs) —
//! over IMAP (IDLE and polling, plain, implicit TLS, STARTTLS) and POP3 (plain and TLS), makes
//! a mailed CCP photo the target (`source: "email"`), runs `ACTD AUTO1`, and replies over SMTP
//! with the template attached. Strangers and forged senders trigger nothing and get no reply;
//! the same Message-ID never triggers twice, also across a restart; a corpus of bad mails each
//! gets its documented outcome while the loop keeps running; the station reconnects by itself
//! when the mail server comes back.
//!
//! The mail chains share OpenSMTPD's one queue directory, so the tests run one at a time
//! ([`serial`]).

use std::path::PathBuf;
use std::time::Duration;

use pursuit_gcs::images::png_bomb;
use pursuit_gcs::mail::{serial, Mail, MailServer, USERS};
use pursuit_gcs::station::{start_in, start_with, TestStation};
use pursuit_server::config::Config;
use pursuit_server::mail::config::{MailConfig, Protocol, SmtpConfig, TlsMode};

const STATION: &str = "station@test.local";
const ALICE: &str = "alice@test.local";
const MALLORY: &str = "mallory@test.local";

fn password(user: &str) -> &'static str {
    USERS
        .iter()
        .find(|(u, _)| *u == user)
        .map(|(_, p)| *p)
        .expect("a test user")
}

/// The first CCP photos, read at run time; GHD accepts at least one of them.
fn photos() -> Vec<(String, Vec<u8>)> {
    let dir = pursuit_gcs::shared::shared_data("persons/ccp/photos");
    let photos: Vec<_> = (1..=5)
        .filter_map(|i| {
            let name = format!("{i:04}.jpg");
            std::fs::read(dir.join(&name)).ok().map(|b| (name, b))
        })
        .collect();
    assert!(!photos.is_empty(), "no CCP photos in {}", dir.display());
    photos
}

fn attachments(photos: &[(String, Vec<u8>)]) -> Vec<(&str, &str, Vec<u8>)> {
    photos
        .iter()
        .map(|(n, b)| (n.as_str(), "image/jpeg", b.clone()))
        .collect()
}

/// `[mail]` for the station's mailbox on `server`; SMTP replies over plain loopback.
fn mail_cfg(server: &MailServer, protocol: Protocol, tls: TlsMode, port: u16) -> MailConfig {
    MailConfig {
        enabled: true,
        protocol,
        host: "127.0.0.1".into(),
        port,
        tls,
        username: STATION.into(),
        password: password(STATION).into(),
        poll_s: 1,
        allow_from: vec![ALICE.into()],
        ca_file: server.ca_file(),
        backoff_max_s: 2,
        timeout_s: 20,
        smtp: SmtpConfig {
            host: "127.0.0.1".into(),
            port: server.ports.smtp,
            tls: TlsMode::None,
            from: STATION.into(),
            ..SmtpConfig::default()
        },
        ..MailConfig::default()
    }
}

async fn station(mail: MailConfig) -> TestStation {
    start_with(move |cfg: &mut Config| cfg.mail = mail).await
}

async fn mail_state(st: &TestStation) -> serde_json::Value {
    st.get_json("/api/state").await["mail"].clone()
}

async fn wait_mail(
    st: &TestStation,
    what: &str,
    pred: impl Fn(&serde_json::Value) -> bool,
) -> serde_json::Value {
    st.wait_state(what, |s| pred(&s["mail"])).await["mail"].clone()
}

fn n(v: &serde_json::Value, key: &str) -> u64 {
    v[key].as_u64().unwrap_or(0)
}

fn text(raw: &[u8]) -> String {
    String::from_utf8_lossy(raw).into_owned()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn imap_idle_photo_and_commands_from_an_allowed_sender_only() {
    let _serial = serial().await;
    let server = MailServer::start();
    let mut cfg = mail_cfg(&server, Protocol::Imap, TlsMode::None, server.ports.imap);
    cfg.secret = "sesame".into();
    let st = station(cfg).await;
    let m = wait_mail(&st, "logged in with IDLE", |m| {
        m["connected"] == true && m["idle"] == true
    })
    .await;
    assert_eq!(m["enabled"], true);
    assert!(m["last_trigger"].is_null());
    let photos = photos();

    // A stranger who knows the secret, then Alice's address forged without the secret.
    for (from, subject) in [(MALLORY, "sesame target"), (ALICE, "target")] {
        server
            .send(&Mail {
                from,
                to: STATION,
                subject,
                body: "ACTD AUTO1\n",
                message_id: None,
                attachments: attachments(&photos),
            })
            .await;
    }
    let m = wait_mail(&st, "both refused", |m| n(m, "refused") == 2).await;
    assert_eq!(n(&m, "triggers"), 0, "{m}");
    assert!(m["last_trigger"].is_null(), "{m}");
    let s = st.get_json("/api/state").await;
    assert_eq!(s["armed"], false, "nothing armed by a refused mail");
    assert_eq!(s["loop"]["has_target"], false);

    server
        .send(&Mail {
            from: ALICE,
            to: STATION,
            subject: "target sesame",
            body: "Hi station,\nthis is him.\nACTD AUTO1\n-- \nAlice\n",
            message_id: Some("photo-1@test.local"),
            attachments: attachments(&photos),
        })
        .await;
    let m = wait_mail(&st, "Alice's photo triggers", |m| n(m, "triggers") == 1).await;
    assert_eq!(m["last_trigger"]["from"], ALICE);
    assert_eq!(m["last_trigger"]["outcome"], "target", "{m}");
    let target = st.get_json("/api/target").await;
    assert_eq!(target["source"], "email", "{target}");
    assert_eq!(target["source_from"], ALICE);
    assert!(target["confidence"].as_f64().is_some_and(|p| p > 0.0));
    let s = st
        .wait_state("ACTD AUTO1 arms standby", |s| {
            s["armed"] == true && s["mode"] == "standby"
        })
        .await;
    assert_eq!(s["loop"]["has_target"], true);

    let replies = server.wait_messages(ALICE, password(ALICE), 1).await;
    assert_eq!(replies.len(), 1, "one reply, to the allowed sender only");
    let reply = text(&replies[0]);
    assert!(reply.contains("Target accepted"), "{reply}");
    assert!(
        reply.contains("template.png") && reply.contains("image/png"),
        "{reply}"
    );
    assert!(reply.contains("parts.jpg"), "{reply}");
    assert!(reply.contains("<photo-1@test.local>"), "threaded: {reply}");
    assert!(reply.contains("Auto-Submitted: auto-replied"));
    assert!(
        server
            .fetch_all(MALLORY, password(MALLORY))
            .await
            .is_empty(),
        "no backscatter to the stranger"
    );
    let inbox = server.maildir(STATION);
    assert_eq!(inbox.len(), 3);
    assert!(
        inbox.iter().all(|(_, seen)| *seen),
        "all three flagged seen: {inbox:?}"
    );
    st.stop().await;
    server.stop();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn pop3_over_tls_triggers_once_per_message_id_across_a_restart() {
    let _serial = serial().await;
    let server = MailServer::start();
    let cfg = mail_cfg(
        &server,
        Protocol::Pop3,
        TlsMode::Implicit,
        server.ports.pop3s,
    );
    let st = station(cfg.clone()).await;
    let photos = photos();
    let mail = Mail {
        from: ALICE,
        to: STATION,
        subject: "target",
        body: "photo attached",
        message_id: Some("same-id@test.local"),
        attachments: attachments(&photos),
    };
    server.send(&mail).await;
    let m = wait_mail(&st, "the photo triggers over POP3S", |m| {
        n(m, "triggers") == 1
    })
    .await;
    assert_eq!(m["connected"], true);
    assert_eq!(st.get_json("/api/target").await["source"], "email");
    server.wait_messages(ALICE, password(ALICE), 1).await;
    wait_until("the message is deleted after processing", || {
        server.maildir(STATION).is_empty()
    })
    .await;

    server.send(&mail).await;
    let m = wait_mail(&st, "the second delivery is a duplicate", |m| {
        n(m, "duplicates") == 1
    })
    .await;
    assert_eq!(n(&m, "triggers"), 1, "{m}");
    wait_until("the duplicate is deleted too", || {
        server.maildir(STATION).is_empty()
    })
    .await;

    // A third copy arrives while the station is down; the restarted station finds the
    // Message-ID in its store and only deletes it.
    let data = st.stop_keep_data().await;
    server.send(&mail).await;
    wait_until("delivered", || server.maildir(STATION).len() == 1).await;
    let st = start_in(data, move |c: &mut Config| c.mail = cfg).await;
    let m = wait_mail(&st, "the restarted station skips it", |m| {
        n(m, "duplicates") == 1
    })
    .await;
    assert_eq!(n(&m, "triggers"), 0, "{m}");
    wait_until("and deletes it", || server.maildir(STATION).is_empty()).await;
    tokio::time::sleep(Duration::from_millis(500)).await;
    assert_eq!(
        server.fetch_all(ALICE, password(ALICE)).await.len(),
        1,
        "exactly one reply for three deliveries"
    );
    assert_eq!(
        st.get_json("/api/state").await["loop"]["has_target"],
        false,
        "the restarted station was not re-targeted"
    );
    st.stop().await;
    server.stop();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn imaps_polling_and_starttls_idle_with_the_test_ca() {
    let _serial = serial().await;
    let server = MailServer::start();
    let mut cfg = mail_cfg(
        &server,
        Protocol::Imap,
        TlsMode::Implicit,
        server.ports.imaps,
    );
    cfg.idle = false;
    let st = station(cfg).await;
    let m = wait_mail(&st, "IMAPS logged in, polling", |m| m["connected"] == true).await;
    assert_eq!(m["idle"], false);
    let photos = photos();
    server
        .send(&Mail {
            from: ALICE,
            to: STATION,
            subject: "target over imaps",
            body: "",
            message_id: None,
            attachments: attachments(&photos),
        })
        .await;
    wait_mail(&st, "photo over IMAPS", |m| n(m, "triggers") == 1).await;
    assert_eq!(st.get_json("/api/target").await["source"], "email");
    st.stop().await;

    let mut cfg = mail_cfg(
        &server,
        Protocol::Imap,
        TlsMode::Starttls,
        server.ports.imap,
    );
    cfg.idle = true;
    let st = station(cfg).await;
    wait_mail(&st, "STARTTLS logged in with IDLE", |m| {
        m["connected"] == true && m["idle"] == true
    })
    .await;
    server
        .send(&Mail {
            from: ALICE,
            to: STATION,
            subject: "search",
            body: "actd auto3",
            message_id: None,
            attachments: vec![],
        })
        .await;
    let m = wait_mail(&st, "commands over STARTTLS", |m| n(m, "triggers") == 1).await;
    assert_eq!(m["last_trigger"]["outcome"], "commands", "{m}");
    st.wait_state("AUTO3 arms search", |s| {
        s["armed"] == true && s["mode"] == "search"
    })
    .await;
    st.stop().await;

    // Without the test CA the server's certificate is not trusted: no login, an error shown.
    let mut cfg = mail_cfg(
        &server,
        Protocol::Imap,
        TlsMode::Implicit,
        server.ports.imaps,
    );
    cfg.ca_file = PathBuf::new();
    let st = station(cfg).await;
    let m = wait_mail(&st, "an untrusted certificate is an error", |m| {
        n(m, "errors") >= 1
    })
    .await;
    assert_eq!(m["connected"], false);
    let err = m["last_error"].as_str().unwrap_or("").to_ascii_lowercase();
    assert!(err.contains("certificate"), "{err}");
    st.stop().await;
    server.stop();
}

fn b64(data: &[u8]) -> String {
    const T: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::new();
    for (i, c) in data.chunks(3).enumerate() {
        if i > 0 && i % 19 == 0 {
            out.push_str("\r\n");
        }
        let v = (u32::from(c[0]) << 16)
            | (u32::from(*c.get(1).unwrap_or(&0)) << 8)
            | u32::from(*c.get(2).unwrap_or(&0));
        for k in 0..4 {
            if k <= c.len() {
                out.push(T[(v >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// A raw message from Alice with one base64 attachment (its encoded text as given).
fn raw_with(subject: &str, ctype: &str, name: &str, encoded: &str) -> Vec<u8> {
    format!(
        "From: {ALICE}\r\nTo: {STATION}\r\nSubject: {subject}\r\nMIME-Version: 1.0\r\n\
         Content-Type: multipart/mixed; boundary=\"B0\"\r\n\r\n--B0\r\n\
         Content-Type: text/plain\r\n\r\nsee attachment\r\n--B0\r\n\
         Content-Type: {ctype}; name=\"{name}\"\r\nContent-Transfer-Encoding: base64\r\n\
         Content-Disposition: attachment; filename=\"{name}\"\r\n\r\n{encoded}\r\n--B0--\r\n"
    )
    .into_bytes()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_mails_get_their_outcome_and_the_loop_keeps_running() {
    let _serial = serial().await;
    let server = MailServer::start();
    let st = station(mail_cfg(
        &server,
        Protocol::Imap,
        TlsMode::None,
        server.ports.imap,
    ))
    .await;
    wait_mail(&st, "connected", |m| m["connected"] == true).await;
    st.wait_state("frames flowing", |s| s["loop"]["frames"].as_u64() > Some(2))
        .await;
    let photo = photos().swap_remove(0).1;
    let enc = b64(&photo);
    let big = vec![0x5Au8; 30 * 1024 * 1024];
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        (
            "truncated base64",
            raw_with("truncated", "image/jpeg", "cut.jpg", &enc[..enc.len() / 2]),
            "damaged or truncated",
        ),
        (
            "30 MB attachment",
            raw_with("big", "application/octet-stream", "big.bin", &b64(&big)),
            "over the",
        ),
        (
            "20000x20000 PNG",
            raw_with("bomb", "image/png", "bomb.png", &b64(&png_bomb())),
            "over the limit",
        ),
        (
            "malformed MIME boundaries",
            format!(
                "From: {ALICE}\r\nSubject: boundaries\r\nMIME-Version: 1.0\r\n\
                 Content-Type: multipart/mixed; boundary=\"AAA\"\r\n\r\n--BBB\r\n\
                 Content-Type: image/jpeg\r\nContent-Transfer-Encoding: base64\r\n\r\n{}\r\n--CCC--\r\n",
                &enc[..200]
            )
            .into_bytes(),
            "no JPEG or PNG photo",
        ),
        (
            "a zip",
            raw_with("zip", "application/zip", "photo.zip", &b64(b"PK\x03\x04not a photo")),
            "photo.zip: not a JPEG or PNG",
        ),
        (
            "empty",
            format!("From: {ALICE}\r\nSubject: empty\r\n\r\n").into_bytes(),
            "no JPEG or PNG photo and no command",
        ),
        (
            "8-bit headers",
            [
                b"From: J\xc3\xbcrgen <alice@test.local>\r\nSubject: Gr\xfc\xdfe \xff\xfe\r\n\r\nACTD\r\n"
                    .as_slice(),
            ]
            .concat(),
            "commands",
        ),
    ];
    for (i, (what, raw, expect)) in cases.iter().enumerate() {
        let frames = st.get_json("/api/state").await["loop"]["frames"]
            .as_u64()
            .unwrap_or(0);
        server.send_raw(ALICE, STATION, raw).await;
        let m = wait_mail(&st, &format!("{what} processed"), |m| {
            n(m, "processed") == i as u64 + 1
        })
        .await;
        let outcome = m["last_trigger"]["outcome"].as_str().unwrap_or("");
        // The corpus with each outcome, for the closing note (`--nocapture`).
        eprintln!("bad mail: {what} -> {outcome}");
        assert!(
            outcome.contains(expect),
            "{what}: {outcome:?} lacks {expect:?}"
        );
        let replies = server.wait_messages(ALICE, password(ALICE), i + 1).await;
        let reply = replies.last().map(|r| text(r)).unwrap_or_default();
        assert!(
            reply.contains(expect),
            "{what}: the reply names the problem: {reply}"
        );
        st.wait_state(&format!("frames advance after the {what}"), |s| {
            s["loop"]["frames"].as_u64() > Some(frames)
        })
        .await;
    }
    let m = mail_state(&st).await;
    assert_eq!(m["connected"], true, "the poller is still up: {m}");
    assert_eq!(
        n(&m, "triggers"),
        1,
        "only the 8-bit mail's ACTD counted: {m}"
    );
    assert_eq!(st.get_json("/api/state").await["loop"]["has_target"], false);
    st.stop().await;
    server.stop();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_station_reconnects_when_the_mail_server_comes_back() {
    let _serial = serial().await;
    let mut server = MailServer::start();
    let st = station(mail_cfg(
        &server,
        Protocol::Imap,
        TlsMode::None,
        server.ports.imap,
    ))
    .await;
    wait_mail(&st, "connected", |m| {
        m["connected"] == true && m["idle"] == true
    })
    .await;
    server.stop_dovecot();
    let m = wait_mail(&st, "the outage is seen", |m| {
        m["connected"] == false && n(m, "errors") >= 1
    })
    .await;
    assert!(m["last_error"].is_string());
    st.wait_state("the loop runs meanwhile", |s| {
        s["loop"]["frames"].as_u64() > Some(2)
    })
    .await;
    server.start_dovecot();
    wait_mail(&st, "reconnected by itself", |m| m["connected"] == true).await;
    server
        .send(&Mail {
            from: ALICE,
            to: STATION,
            subject: "after the outage",
            body: "ACTD AUTO3",
            message_id: None,
            attachments: vec![],
        })
        .await;
    wait_mail(&st, "mail after the outage", |m| n(m, "triggers") == 1).await;
    st.wait_state("search armed", |s| s["mode"] == "search")
        .await;
    st.stop().await;
    server.stop();
}

async fn wait_until(what: &str, pred: impl Fn() -> bool) {
    let poll = async {
        while !pred() {
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    };
    tokio::time::timeout(Duration::from_secs(60), poll)
        .await
        .unwrap_or_else(|_| panic!("never: {what}"));
}

/// Percentile (nearest rank) of sorted values.
fn pct(sorted: &[f64], p: f64) -> f64 {
    let i = ((p / 100.0) * sorted.len() as f64).ceil() as usize;
    sorted[i.clamp(1, sorted.len()) - 1]
}

/// Process CPU time (user + system) so far, s, from /proc/self/stat.
fn cpu_s() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let after = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<&str> = after.split_whitespace().collect();
    let ticks = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    (ticks(11) + ticks(12)) / 100.0
}

/// Mail-to-target and reply latency over `count` photo mails; the station's mailbox is
/// read with IDLE or by polling every second.
async fn latencies(server: &MailServer, idle: bool, count: usize) -> (Vec<f64>, Vec<f64>) {
    let mut cfg = mail_cfg(server, Protocol::Imap, TlsMode::None, server.ports.imap);
    cfg.idle = idle;
    let st = station(cfg).await;
    wait_mail(&st, "connected", |m| m["connected"] == true).await;
    let photos = photos();
    let before = server.fetch_all(ALICE, password(ALICE)).await.len();
    let (mut to_target, mut to_reply) = (Vec::new(), Vec::new());
    for i in 0..count {
        let t0 = std::time::Instant::now();
        server
            .send(&Mail {
                from: ALICE,
                to: STATION,
                subject: "latency",
                body: "",
                message_id: None,
                attachments: attachments(&photos),
            })
            .await;
        wait_mail(&st, "trigger", |m| n(m, "triggers") == i as u64 + 1).await;
        to_target.push(t0.elapsed().as_secs_f64() * 1000.0);
        server
            .wait_messages(ALICE, password(ALICE), before + i + 1)
            .await;
        to_reply.push(t0.elapsed().as_secs_f64() * 1000.0);
    }
    st.stop().await;
    to_target.sort_by(f64::total_cmp);
    to_reply.sort_by(f64::total_cmp);
    (to_target, to_reply)
}

/// Measures (never asserts) the numbers of the report: `cargo test --release -p pursuit-gcs
/// --test station_mail -- --ignored measure --nocapture`.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "measurement, run by hand"]
async fn measure_mail_latency_and_idle_cpu() {
    let _serial = serial().await;
    let server = MailServer::start();
    for idle in [true, false] {
        let (target, reply) = latencies(&server, idle, 20).await;
        println!(
            "{}: mail→target ms p50 {:.0} p95 {:.0} (n={}); mail→reply in sender's inbox ms p50 {:.0} p95 {:.0}",
            if idle { "IDLE" } else { "polling 1 s" },
            pct(&target, 50.0),
            pct(&target, 95.0),
            target.len(),
            pct(&reply, 50.0),
            pct(&reply, 95.0),
        );
    }
    for enabled in [false, true] {
        let mut cfg = mail_cfg(&server, Protocol::Imap, TlsMode::None, server.ports.imap);
        cfg.enabled = enabled;
        let st = station(cfg).await;
        tokio::time::sleep(Duration::from_secs(3)).await;
        let c0 = cpu_s();
        tokio::time::sleep(Duration::from_secs(30)).await;
        let used = cpu_s() - c0;
        println!(
            "station CPU over 30 s, mail {}: {used:.2} s ({:.1} % of one core)",
            if enabled {
                "on, idle in IMAP IDLE"
            } else {
                "off"
            },
            used / 30.0 * 100.0
        );
        st.stop().await;
    }
    server.stop();
}
