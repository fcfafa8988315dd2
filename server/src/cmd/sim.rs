//! `pursuit sim` — the AR.Drone 2.0 simulator alone (drone.md §3), on the
//! standard ports of the given address, for the station or any other client.

use pursuit_drone::sim::{self, SimConfig, SimPorts};
use std::net::{IpAddr, Ipv4Addr};
use std::path::PathBuf;

/// Arguments of `pursuit sim`.
#[derive(clap::Args)]
pub struct Args {
    /// Address to bind the drone ports on (UDP 5556/5554, TCP 5555/5559/5551).
    /// The simulator only answers clients that contact it.
    #[arg(long, default_value_t = IpAddr::V4(Ipv4Addr::LOCALHOST))]
    pub bind: IpAddr,
    /// Scenario file (TOML); default: the built-in scene.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Simulated seconds per wall-clock second.
    #[arg(long, default_value_t = 1.0)]
    pub time_scale: f64,
    /// Seed of the simulator's random processes.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Folder of people photos laid out like shared/data/persons/ccp.
    #[arg(long)]
    pub persons_dir: Option<PathBuf>,
}

/// Run the simulator until Ctrl-C.
pub fn run(args: Args) -> anyhow::Result<()> {
    let cfg = SimConfig {
        bind: args.bind,
        ports: SimPorts::STANDARD,
        scenario: args.scenario,
        persons_dir: args.persons_dir,
        time_scale: args.time_scale,
        seed: args.seed,
        ..SimConfig::default()
    };
    let rt = tokio::runtime::Runtime::new()?;
    rt.block_on(async move {
        let handle = sim::spawn(cfg).await?;
        let p = handle.ports();
        eprintln!(
            "simulated AR.Drone 2.0 on {}: AT udp/{} navdata udp/{} video tcp/{} control tcp/{} ftp tcp/{} (Ctrl-C stops)",
            handle.addr(),
            p.at,
            p.navdata,
            p.video,
            p.control,
            p.ftp
        );
        tokio::signal::ctrl_c().await?;
        handle.shutdown().await;
        anyhow::Ok(())
    })
}
