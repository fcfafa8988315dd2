//! `pursuit serve` — the ground station (architecture.md, gcs.md §1, §5).

use std::net::{IpAddr, SocketAddr};
use std::path::PathBuf;
use std::time::Duration;

use anyhow::Context;
use pursuit_server::auth::TokenSource;
use pursuit_server::config::{Config, Overrides};
use pursuit_server::launch::{launch, Running};

/// Start the station: the built-in simulator by default, or a real drone.
#[derive(clap::Args)]
pub struct Args {
    /// Run the built-in AR.Drone 2.0 simulator in-process on loopback (the default).
    #[arg(long, conflicts_with = "drone")]
    sim: bool,
    /// Connect to a real AR.Drone 2.0 at this address (usually 192.168.1.1).
    #[arg(long, value_name = "IP")]
    drone: Option<IpAddr>,
    /// HTTP listen address (default: 0.0.0.0:8080, or `listen` in the config's `[server]` section).
    #[arg(long, value_name = "ADDR")]
    listen: Option<SocketAddr>,
    /// Access token (else PURSUIT_TOKEN, else the generated token file in the data directory).
    #[arg(long, env = "PURSUIT_TOKEN", hide_env_values = true)]
    token: Option<String>,
    /// TOML configuration file (defaults < file < `PURSUIT_<SECTION>__<KEY>` < flags).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Serve the web UI from this directory instead of the embedded copy.
    #[arg(long, value_name = "DIR")]
    web_dir: Option<PathBuf>,
    /// Serve HTTPS with a self-signed certificate generated at the first start and kept in the
    /// data directory (phones give the Gamepad API and more to secure pages only).
    #[arg(long)]
    tls: bool,
    /// Serve HTTPS with this PEM certificate chain (with --key).
    #[arg(long, value_name = "FILE", requires = "key")]
    cert: Option<PathBuf>,
    /// The PEM private key of --cert.
    #[arg(long, value_name = "FILE", requires = "cert")]
    key: Option<PathBuf>,
}

/// Starts the station and runs until Ctrl-C or SIGTERM.
pub fn run(args: Args) -> anyhow::Result<()> {
    let flags = Overrides {
        listen: args.listen,
        web_dir: args.web_dir,
        drone: args.drone,
        sim: args.sim,
        tls: args.tls,
        cert: args.cert,
        key: args.key,
    };
    let cfg = Config::load(args.config.as_deref(), &flags)?;
    let runtime = tokio::runtime::Runtime::new().context("cannot start the async runtime")?;
    let result = runtime.block_on(async move {
        let running = launch(cfg, args.token)
            .await
            .context("cannot start the station")?;
        announce(&running);
        shutdown_signal().await;
        eprintln!("stopping…");
        if tokio::time::timeout(STOP_DEADLINE, running.shutdown())
            .await
            .is_err()
        {
            eprintln!("stop took longer than {STOP_DEADLINE:?}: exiting anyway");
        }
        Ok(())
    });
    // Whatever still runs (a stuck decoder, a client's blocking read) does not hold the exit.
    runtime.shutdown_timeout(Duration::from_millis(100));
    result
}

/// The longest a stop may take (gcs.md §5: SIGTERM exits within 3 s); the orderly stop
/// (land, drain, loop, link, simulator) normally ends well before.
const STOP_DEADLINE: Duration = Duration::from_millis(2_800);

fn announce(running: &Running) {
    match running.sim {
        Some((ip, p)) => println!(
            "Simulator: AR.Drone 2.0 on {ip} (AT {}, navdata {}, video {})",
            p.at, p.navdata, p.video
        ),
        None => println!("Drone: real AR.Drone 2.0"),
    }
    for url in running.urls() {
        println!("Open: {url}");
    }
    if let Some(c) = &running.certificate {
        let new = if c.generated {
            "generated now, self-signed: the browser asks once to trust it"
        } else {
            "self-signed or your own"
        };
        println!("TLS certificate: {} ({new})", c.path.display());
    }
    // The secret is printed only the one time it is new: a given token is known to the user,
    // a stored one is in its file (logs and terminals are read by others too).
    match &running.token.source {
        TokenSource::Given => println!("Access token: the one given by --token / PURSUIT_TOKEN"),
        TokenSource::Stored(p) => println!("Access token: in {} (0600)", p.display()),
        TokenSource::Generated(p) => println!(
            "Access token: {} (generated, stored in {})",
            running.token.token,
            p.display()
        ),
    }
}

async fn shutdown_signal() {
    let ctrl_c = tokio::signal::ctrl_c();
    #[cfg(unix)]
    {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut term) => {
                tokio::select! { _ = ctrl_c => {}, _ = term.recv() => {} }
            }
            Err(_) => drop(ctrl_c.await),
        }
    }
    #[cfg(not(unix))]
    drop(ctrl_c.await);
}
