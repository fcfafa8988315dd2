//! The Rust side of the browser tests: real headless Chromium (Debian's /usr/bin/chromium)
//! driven by playwright-core scripts in `tests/browser/`, against a [`TestStation`] on
//! loopback. A script either prints one JSON line at its end ([`run_script`]) or talks a line
//! protocol ([`Page`]): it announces a step as JSON, the test checks the simulator and answers
//! `go`. Waits are guards against hanging, never assertions.

use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::Duration;

use tokio::io::{AsyncBufReadExt, AsyncWriteExt, BufReader, Lines};
use tokio::process::{Child, ChildStdin, ChildStdout, Command};

use crate::station::{TestStation, TOKEN};

/// Wall-time guard of one script (or of one step of a [`Page`]).
pub const GUARD: Duration = Duration::from_secs(240);

/// `tests/browser`, with its npm packages and the Debian Chromium present (else a panic that
/// says to run `make deps`: a browser test never passes by skipping).
pub fn browser_dir() -> PathBuf {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/browser");
    for m in ["playwright-core", "axe-core"] {
        assert!(
            dir.join("node_modules").join(m).is_dir(),
            "{m} missing: run `make deps` (npm install in tests/browser)"
        );
    }
    assert!(
        Path::new("/usr/bin/chromium").exists(),
        "Debian chromium missing: run `make deps`"
    );
    dir
}

/// `node SCRIPT` in `tests/browser` with the station's URL and token (and `env`).
fn node(st: &TestStation, script: &str, env: &[(&str, String)]) -> Command {
    let mut cmd = Command::new("node");
    cmd.arg(script)
        .current_dir(browser_dir())
        .env("STATION_URL", format!("http://{}/", st.addr))
        .env("STATION_TOKEN", TOKEN)
        .env("PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD", "1")
        .stdout(Stdio::piped())
        .kill_on_drop(true);
    for (k, v) in env {
        cmd.env(k, v);
    }
    cmd
}

/// Runs a script to its end and returns the JSON of its last output line; panics with its
/// output when it fails or outlives [`GUARD`].
pub async fn run_script(
    st: &TestStation,
    script: &str,
    env: &[(&str, String)],
) -> serde_json::Value {
    let child = node(st, script, env)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("node runs: {e}"));
    let out = tokio::time::timeout(GUARD, child.wait_with_output())
        .await
        .unwrap_or_else(|_| panic!("{script} did not finish within {GUARD:?}"))
        .unwrap_or_else(|e| panic!("{script} output: {e}"));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{script} failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let last = stdout.lines().last().unwrap_or("");
    serde_json::from_str(last)
        .unwrap_or_else(|e| panic!("{script}: last line not JSON ({e}): {last}"))
}

/// A running script with its step protocol (`tests/browser/lib.mjs` `step()`).
pub struct Page {
    child: Child,
    stdin: ChildStdin,
    lines: Lines<BufReader<ChildStdout>>,
}

impl Page {
    /// Starts `script`; its stderr goes to the test's.
    pub fn spawn(st: &TestStation, script: &str, env: &[(&str, String)]) -> Page {
        let mut child = node(st, script, env)
            .stdin(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .unwrap_or_else(|e| panic!("node runs: {e}"));
        let stdin = child.stdin.take().expect("piped stdin");
        let lines = BufReader::new(child.stdout.take().expect("piped stdout")).lines();
        Page {
            child,
            stdin,
            lines,
        }
    }

    /// The next JSON line the script prints.
    pub async fn next(&mut self) -> serde_json::Value {
        let line = tokio::time::timeout(GUARD, self.lines.next_line())
            .await
            .expect("the page answers in time")
            .expect("stdout readable");
        let Some(line) = line else {
            let status = self.child.wait().await.expect("node exit");
            panic!("the browser script ended early ({status}): see its stderr above");
        };
        println!("page: {line}");
        serde_json::from_str(&line).unwrap_or_else(|e| panic!("not JSON ({e}): {line}"))
    }

    /// The next step, which must be `name`.
    pub async fn step(&mut self, name: &str) -> serde_json::Value {
        let v = self.next().await;
        assert_eq!(v["step"], name, "step order");
        v
    }

    /// Lets the script go on after a step.
    pub async fn go(&mut self) {
        self.stdin.write_all(b"go\n").await.expect("stdin writable");
    }

    /// Waits for the script's successful end.
    pub async fn finish(mut self) {
        let status = tokio::time::timeout(GUARD, self.child.wait())
            .await
            .expect("node exits")
            .expect("node status");
        assert!(status.success(), "browser script failed: {status}");
    }
}
