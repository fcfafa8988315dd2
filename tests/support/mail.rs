//! A real mail chain on loopback for the email-trigger tests (gcs.md §3.1): OpenSMTPD (SMTP,
//! delivering to Maildir) and Dovecot (IMAP and POP3, plain and TLS) in a temporary directory,
//! on free 127.0.0.1 ports. TLS uses a test CA made with `openssl` and a server certificate
//! signed by it (rustls refuses a self-signed leaf as its own CA).
//!
//! OpenSMTPD's queue is fixed at /var/spool/smtpd, so two chains cannot run at once: a test
//! holds [`serial`] for as long as its chain runs. Mail is sent with lettre; the station's
//! replies are read back over IMAP with async-imap.

use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use futures::TryStreamExt;
use lettre::message::header::ContentType;
use lettre::message::{Attachment, Mailbox, MultiPart, SinglePart};
use lettre::{AsyncSmtpTransport, AsyncTransport, Tokio1Executor};

/// The uid owning the Maildirs (Dovecot's static userdb and OpenSMTPD's userbase).
const MAIL_UID: u32 = 5000;
/// The test users: the station's mailbox, an allowed sender, a stranger.
pub const USERS: [(&str, &str); 3] = [
    ("station@test.local", "station-pw"),
    ("alice@test.local", "alice-pw"),
    ("mallory@test.local", "mallory-pw"),
];

/// An async mutex: the guard is held across the whole test's awaits, and each test has its
/// own runtime (tokio's mutex wakes waiters on any runtime). A panicking test releases it
/// while unwinding; there is no poisoning to step around.
static SERIAL: tokio::sync::Mutex<()> = tokio::sync::Mutex::const_new(());

/// Serialises the tests of one test binary that run a mail chain (OpenSMTPD has one queue
/// and one control socket per machine).
pub async fn serial() -> tokio::sync::MutexGuard<'static, ()> {
    SERIAL.lock().await
}

/// Ports of a running chain.
#[derive(Debug, Clone, Copy)]
pub struct Ports {
    /// SMTP (plain).
    pub smtp: u16,
    /// IMAP (plain, STARTTLS offered).
    pub imap: u16,
    /// IMAPS (implicit TLS).
    pub imaps: u16,
    /// POP3 (plain).
    pub pop3: u16,
    /// POP3S (implicit TLS).
    pub pop3s: u16,
}

/// A running OpenSMTPD + Dovecot.
pub struct MailServer {
    /// Its directory (configs, Maildirs, certificates).
    pub dir: tempfile::TempDir,
    /// Its ports.
    pub ports: Ports,
    smtpd: Option<Child>,
    dovecot: Option<Child>,
}

/// Every exchange with the test servers is bounded: a stuck server fails the test with a
/// message instead of hanging it.
const STEP: Duration = Duration::from_secs(30);

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("a free loopback port")
}

fn run(cmd: &mut Command) {
    let out = cmd.output().unwrap_or_else(|e| panic!("{cmd:?}: {e}"));
    assert!(
        out.status.success(),
        "{cmd:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

impl MailServer {
    /// Writes the configuration and starts both servers (panics with the reason when the
    /// packages of `make deps` are missing).
    pub fn start() -> MailServer {
        assert!(
            is_root(),
            "the mail tests run OpenSMTPD and Dovecot, which need root to drop privileges to \
             the mail uid {MAIL_UID}: run them as root (as `make test` does on the test machine)"
        );
        let dir = tempfile::Builder::new()
            .prefix("pmail")
            .tempdir_in("/tmp")
            .expect("temp dir");
        let m = dir.path();
        set_mode(m, 0o755);
        let ports = Ports {
            smtp: free_port(),
            imap: free_port(),
            imaps: free_port(),
            pop3: free_port(),
            pop3s: free_port(),
        };
        make_certs(m);
        for (user, _) in USERS {
            let local = user.split('@').next().unwrap_or(user);
            for sub in ["cur", "new", "tmp"] {
                std::fs::create_dir_all(m.join("vmail/test.local").join(local).join(sub))
                    .expect("maildir");
            }
        }
        run(Command::new("chown")
            .arg("-R")
            .arg(format!("{MAIL_UID}:{MAIL_UID}"))
            .arg(m.join("vmail")));
        write_smtpd(m, ports.smtp);
        write_dovecot(m, &ports);
        let mut server = MailServer {
            dir,
            ports,
            smtpd: None,
            dovecot: None,
        };
        server.start_smtpd();
        server.start_dovecot();
        server
    }

    fn start_smtpd(&mut self) {
        let m = self.dir.path();
        let log = m.join("smtpd.log");
        let child = Command::new("smtpd")
            .arg("-d")
            .arg("-f")
            .arg(m.join("smtpd.conf"))
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(std::fs::File::create(&log).map_or(Stdio::null(), Stdio::from))
            .spawn()
            .expect("smtpd starts (apt-get install opensmtpd: make deps)");
        self.smtpd = Some(child);
        // One smtpd per machine (its control socket and queue are fixed): a system smtpd
        // already running shows up in the log as "already running".
        wait_port(self.ports.smtp, "smtpd", &log);
    }

    /// Starts Dovecot (again). `-F` keeps it in the foreground as our child: daemonised,
    /// it would keep the pipes of `Command::output` open and hang the caller, and the
    /// child handle is what lets a failing test still stop it (Drop).
    pub fn start_dovecot(&mut self) {
        assert!(self.dovecot.is_none(), "dovecot already running");
        let m = self.dir.path();
        let child = Command::new("dovecot")
            .arg("-F")
            .arg("-c")
            .arg(m.join("dovecot.conf"))
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(
                std::fs::File::create(m.join("dovecot.stderr")).map_or(Stdio::null(), Stdio::from),
            )
            .spawn()
            .expect("dovecot starts (apt-get install dovecot-core dovecot-imapd dovecot-pop3d: make deps)");
        self.dovecot = Some(child);
        let log = m.join("dovecot.log");
        wait_port(self.ports.imap, "dovecot imap", &log);
        wait_port(self.ports.pop3, "dovecot pop3", &log);
    }

    /// Stops Dovecot by its PID and waits until it is gone (its listeners with it).
    pub fn stop_dovecot(&mut self) {
        if let Some(child) = self.dovecot.take() {
            stop_child(child, "dovecot");
        }
    }

    /// The test CA the server certificate is signed by (PEM).
    pub fn ca_file(&self) -> PathBuf {
        self.dir.path().join("ca.pem")
    }

    /// Sends a message with lettre over SMTP.
    pub async fn send(&self, mail: &Mail<'_>) {
        let mut b = lettre::Message::builder()
            .from(mailbox(mail.from))
            .to(mailbox(mail.to))
            .subject(mail.subject);
        if let Some(id) = mail.message_id {
            b = b.message_id(Some(format!("<{id}>")));
        }
        let mut parts = MultiPart::mixed().singlepart(SinglePart::plain(mail.body.to_owned()));
        for (name, ctype, bytes) in &mail.attachments {
            let ct = ContentType::parse(ctype).expect("content type");
            parts = parts.singlepart(Attachment::new((*name).to_owned()).body(bytes.clone(), ct));
        }
        let msg = b.multipart(parts).expect("message");
        tokio::time::timeout(STEP, self.transport().send(msg))
            .await
            .expect("SMTP answers within 30 s")
            .expect("SMTP accepts the test mail");
    }

    /// Sends raw bytes (for malformed messages) from `from` to `to`.
    pub async fn send_raw(&self, from: &str, to: &str, raw: &[u8]) {
        let env = lettre::address::Envelope::new(
            Some(from.parse().expect("from")),
            vec![to.parse().expect("to")],
        )
        .expect("envelope");
        tokio::time::timeout(STEP, self.transport().send_raw(&env, raw))
            .await
            .expect("SMTP answers within 30 s")
            .expect("SMTP accepts the raw mail");
    }

    fn transport(&self) -> AsyncSmtpTransport<Tokio1Executor> {
        AsyncSmtpTransport::<Tokio1Executor>::builder_dangerous("127.0.0.1")
            .port(self.ports.smtp)
            .timeout(Some(STEP))
            .build()
    }

    /// Files in `user`'s Maildir (new and cur) with whether each is flagged seen.
    pub fn maildir(&self, user: &str) -> Vec<(PathBuf, bool)> {
        let local = user.split('@').next().unwrap_or(user);
        let base = self.dir.path().join("vmail/test.local").join(local);
        let mut out = Vec::new();
        for sub in ["new", "cur"] {
            let Ok(rd) = std::fs::read_dir(base.join(sub)) else {
                continue;
            };
            for e in rd.flatten() {
                let name = e.file_name().to_string_lossy().into_owned();
                let seen = name
                    .rsplit_once(":2,")
                    .is_some_and(|(_, flags)| flags.contains('S'));
                out.push((e.path(), seen));
            }
        }
        out
    }

    /// Every message in `user`'s INBOX, fetched over plain IMAP (without changing flags);
    /// fails the test when the server does not answer within 30 s.
    pub async fn fetch_all(&self, user: &str, password: &str) -> Vec<Vec<u8>> {
        tokio::time::timeout(STEP, self.fetch_all_unbounded(user, password))
            .await
            .unwrap_or_else(|_| panic!("IMAP fetch of {user}'s INBOX took over 30 s"))
    }

    async fn fetch_all_unbounded(&self, user: &str, password: &str) -> Vec<Vec<u8>> {
        let tcp = tokio::net::TcpStream::connect(("127.0.0.1", self.ports.imap))
            .await
            .expect("imap connect");
        let mut client = async_imap::Client::new(tcp);
        let _greeting = client.read_response().await.expect("greeting");
        let mut s = client
            .login(user, password)
            .await
            .map_err(|(e, _)| e)
            .expect("login");
        let mbox = s.examine("INBOX").await.expect("examine");
        if mbox.exists == 0 {
            let _ = s.logout().await;
            return Vec::new();
        }
        let fetches: Vec<_> = s
            .fetch("1:*", "BODY.PEEK[]")
            .await
            .expect("fetch")
            .try_collect()
            .await
            .expect("fetch all");
        let out = fetches
            .iter()
            .filter_map(|f| f.body().map(<[u8]>::to_vec))
            .collect();
        drop(fetches);
        let _ = s.logout().await;
        out
    }

    /// Polls `user`'s INBOX until it holds `n` messages (panics after 60 s), returns them.
    pub async fn wait_messages(&self, user: &str, password: &str, n: usize) -> Vec<Vec<u8>> {
        let start = Instant::now();
        loop {
            let all = self.fetch_all(user, password).await;
            if all.len() >= n {
                return all;
            }
            assert!(
                start.elapsed() < Duration::from_secs(60),
                "{user} got {} of {n} messages",
                all.len()
            );
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
    }

    /// Stops both servers by PID and waits for them.
    pub fn stop(mut self) {
        self.shutdown();
    }

    fn shutdown(&mut self) {
        self.stop_dovecot();
        if let Some(child) = self.smtpd.take() {
            stop_child(child, "smtpd");
        }
    }
}

impl Drop for MailServer {
    fn drop(&mut self) {
        self.shutdown();
    }
}

/// A message for [`MailServer::send`].
pub struct Mail<'a> {
    /// Sender address.
    pub from: &'a str,
    /// Recipient address.
    pub to: &'a str,
    /// Subject.
    pub subject: &'a str,
    /// Plain-text body.
    pub body: &'a str,
    /// Message-ID without brackets (lettre makes one when `None`).
    pub message_id: Option<&'a str>,
    /// `(file name, content type, bytes)`.
    pub attachments: Vec<(&'a str, &'a str, Vec<u8>)>,
}

fn mailbox(addr: &str) -> Mailbox {
    addr.parse().expect("address")
}

fn wait_port(port: u16, what: &str, log: &Path) {
    let start = Instant::now();
    while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
        assert!(
            start.elapsed() < Duration::from_secs(15),
            "{what} never listened on 127.0.0.1:{port}; its log {}:\n{}",
            log.display(),
            std::fs::read_to_string(log).unwrap_or_default()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// SIGTERM by the child's PID, up to 10 s for it to exit (the daemons take about a second
/// to stop their workers), then SIGKILL; always reaped, so no zombie or listener outlives
/// the test.
fn stop_child(mut child: Child, what: &str) {
    let _ = Command::new("kill")
        .arg(child.id().to_string())
        .stderr(Stdio::null())
        .status();
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(10) {
        if !matches!(child.try_wait(), Ok(None)) {
            return;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    eprintln!("{what} ignored SIGTERM for 10 s: killing it");
    let _ = child.kill();
    let _ = child.wait();
}

fn is_root() -> bool {
    use std::os::unix::fs::MetadataExt;
    // A file we just created is owned by our effective uid.
    let probe = tempfile::tempfile_in("/tmp").and_then(|f| f.metadata());
    probe.is_ok_and(|m| m.uid() == 0)
}

fn set_mode(p: &Path, mode: u32) {
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(p, std::fs::Permissions::from_mode(mode)).expect("chmod");
}

fn make_certs(m: &Path) {
    let ec = [
        "-newkey",
        "ec",
        "-pkeyopt",
        "ec_paramgen_curve:prime256v1",
        "-nodes",
    ];
    run(Command::new("openssl")
        .args(["req", "-x509"])
        .args(ec)
        .args(["-days", "2", "-subj", "/CN=Pursuit Test CA"])
        .args(["-addext", "basicConstraints=critical,CA:TRUE"])
        .args(["-addext", "keyUsage=critical,keyCertSign,cRLSign"])
        .arg("-keyout")
        .arg(m.join("ca.key"))
        .arg("-out")
        .arg(m.join("ca.pem")));
    run(Command::new("openssl")
        .arg("req")
        .args(ec)
        .args(["-subj", "/CN=localhost"])
        .arg("-keyout")
        .arg(m.join("server.key"))
        .arg("-out")
        .arg(m.join("server.csr")));
    std::fs::write(
        m.join("ext.cnf"),
        "subjectAltName=DNS:localhost,IP:127.0.0.1\nbasicConstraints=CA:FALSE\n\
         keyUsage=digitalSignature\nextendedKeyUsage=serverAuth\n",
    )
    .expect("ext.cnf");
    run(Command::new("openssl")
        .args(["x509", "-req", "-days", "2", "-CAcreateserial"])
        .arg("-in")
        .arg(m.join("server.csr"))
        .arg("-CA")
        .arg(m.join("ca.pem"))
        .arg("-CAkey")
        .arg(m.join("ca.key"))
        .arg("-extfile")
        .arg(m.join("ext.cnf"))
        .arg("-out")
        .arg(m.join("server.pem")));
    // Dovecot reads the key as root before dropping privileges; keep it private.
    set_mode(&m.join("server.key"), 0o600);
}

fn write_smtpd(m: &Path, port: u16) {
    let d = m.display();
    let users: String = USERS.iter().map(|(u, _)| format!("{u} vmail\n")).collect();
    std::fs::write(m.join("vusers"), users).expect("vusers");
    std::fs::write(
        m.join("vbase"),
        format!("vmail {MAIL_UID}:{MAIL_UID}:{d}/vmail\n"),
    )
    .expect("vbase");
    std::fs::write(
        m.join("smtpd.conf"),
        format!(
            "table vusers file:{d}/vusers\ntable vbase file:{d}/vbase\n\
             smtp max-message-size 64M\n\
             listen on 127.0.0.1 port {port}\n\
             action \"deliver\" maildir \"{d}/vmail/%{{dest.domain}}/%{{dest.user}}\" \
             virtual <vusers> userbase <vbase>\n\
             match from local for domain \"test.local\" action \"deliver\"\n"
        ),
    )
    .expect("smtpd.conf");
}

fn write_dovecot(m: &Path, p: &Ports) {
    let d = m.display();
    let pw: String = USERS
        .iter()
        .map(|(u, pw)| format!("{u}:{{PLAIN}}{pw}\n"))
        .collect();
    std::fs::write(m.join("passwd"), pw).expect("passwd");
    for sub in ["run", "state"] {
        std::fs::create_dir_all(m.join(sub)).expect("dovecot dirs");
    }
    std::fs::write(
        m.join("dovecot.conf"),
        format!(
            "protocols = pop3 imap\nlisten = 127.0.0.1\nbase_dir = {d}/run\nstate_dir = {d}/state\n\
             log_path = {d}/dovecot.log\nssl = yes\nssl_cert = <{d}/server.pem\n\
             ssl_key = <{d}/server.key\ndisable_plaintext_auth = no\n\
             auth_mechanisms = plain login\nmail_location = maildir:{d}/vmail/%d/%n\n\
             first_valid_uid = {MAIL_UID}\nlast_valid_uid = {MAIL_UID}\n\
             pop3_uidl_format = %08Xu%08Xv\n\
             passdb {{\n  driver = passwd-file\n  args = {d}/passwd\n}}\n\
             userdb {{\n  driver = static\n  args = uid={MAIL_UID} gid={MAIL_UID} home={d}/vmail/%d/%n\n}}\n\
             service imap-login {{\n  inet_listener imap {{\n    port = {}\n  }}\n  \
             inet_listener imaps {{\n    port = {}\n    ssl = yes\n  }}\n}}\n\
             service pop3-login {{\n  inet_listener pop3 {{\n    port = {}\n  }}\n  \
             inet_listener pop3s {{\n    port = {}\n    ssl = yes\n  }}\n}}\n",
            p.imap, p.imaps, p.pop3, p.pop3s
        ),
    )
    .expect("dovecot.conf");
}
