//! `pursuit serve` — the ground station (architecture.md, gcs.md §1, §5).

use std::net::{IpAddr, SocketAddr};
use std::path::PathBuf;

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
    /// HTTP listen address [default: 0.0.0.0:8080, or [server] listen in the config].
    #[arg(long, value_name = "ADDR")]
    listen: Option<SocketAddr>,
    /// Access token (else PURSUIT_TOKEN, else the generated token file in the data directory).
    #[arg(long, env = "PURSUIT_TOKEN", hide_env_values = true)]
    token: Option<String>,
    /// TOML configuration file (defaults < file < PURSUIT_<SECTION>__<KEY> < flags).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Serve the web UI from this directory instead of the embedded copy.
    #[arg(long, value_name = "DIR")]
    web_dir: Option<PathBuf>,
}

/// Starts the station and runs until Ctrl-C or SIGTERM.
pub fn run(args: Args) -> anyhow::Result<()> {
    let flags = Overrides {
        listen: args.listen,
        web_dir: args.web_dir,
        drone: args.drone,
        sim: args.sim,
    };
    let cfg = Config::load(args.config.as_deref(), &flags)?;
    let runtime = tokio::runtime::Runtime::new().context("cannot start the async runtime")?;
    runtime.block_on(async move {
        let running = launch(cfg, args.token)
            .await
            .context("cannot start the station")?;
        announce(&running);
        shutdown_signal().await;
        eprintln!("stopping…");
        running.shutdown().await;
        Ok(())
    })
}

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
    let origin = match &running.token.source {
        TokenSource::Given => "from --token / PURSUIT_TOKEN".to_owned(),
        TokenSource::Stored(p) => format!("stored in {}", p.display()),
        TokenSource::Generated(p) => format!("generated, stored in {}", p.display()),
    };
    println!("Access token: {} ({origin})", running.token.token);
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
