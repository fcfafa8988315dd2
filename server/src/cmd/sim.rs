//! `pursuit sim` — the AR.Drone 2.0 simulator alone (drone.md §3), on the
//! standard ports of the given address, for the station or any other client;
//! optionally with its ground truth as JSON lines on a side TCP port
//! (`--truth-port`, evaluation.md), or, with `--record`, an offline recording of
//! a tracking sequence (evaluation.md "pursuit sim --record") instead.

use anyhow::Context;
use pursuit_drone::sim::world::{
    place_photo, record_sequence, PlaceOptions, PlacedPerson, RecordOptions, Scenario,
    Segmentation, World,
};
use pursuit_drone::sim::{self, SimConfig, SimHandle, SimPorts, TruthRecord};
use pursuit_server::eval::report;
use pursuit_server::pursuit::PursuitConfig;
use pursuit_server::sim_place::segmentation;
use pursuit_vision::acquire::PhotoTarget;
use pursuit_vision::ghd::Ghd;
use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use tokio::io::AsyncWriteExt;
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::broadcast::{error::RecvError, Receiver};

/// Arguments of `pursuit sim`.
#[derive(clap::Args)]
pub struct Args {
    /// Address to bind the drone ports on (UDP 5556/5554, TCP 5555/5559/5551).
    /// The simulator only answers clients that contact it.
    #[arg(long, default_value_t = IpAddr::V4(Ipv4Addr::LOCALHOST))]
    pub bind: IpAddr,
    /// Scenario file (TOML); default: the built-in scene (a target walking in view).
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Simulated seconds per wall-clock second (multiplies the scenario's own
    /// `time_scale`); below 1 on a slow machine.
    #[arg(long, default_value_t = 1.0)]
    pub time_scale: f64,
    /// Seed of the simulator's random processes (hover drift, packet loss).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Folder of people photos laid out like shared/data/persons/ccp.
    #[arg(long)]
    pub persons_dir: Option<PathBuf>,
    /// Photo of a person (any photo): that person is placed into the world as the
    /// target, cut out with GHD's segmentation of the photo refined by GrabCut, walking
    /// from a stand 3.5 m in front of the drone start (the scenario's own target walks on
    /// as a distractor); docs/simulator.md.
    #[arg(long, value_name = "PHOTO")]
    pub person: Option<PathBuf>,
    /// Look-alikes placed with --person: the same photo with the upper garment's hue
    /// rotated, at other heights and on other paths (0–3).
    #[arg(long, default_value_t = 0, requires = "person", value_parser = clap::value_parser!(u8).range(0..=3))]
    pub lookalikes: u8,
    /// Serve the ground truth of every video frame as JSON lines (keyed by the PaVE
    /// `frame_number`) to TCP clients on this port of the bind address; 0 = any free
    /// port (printed). Never one of the AR.Drone ports. Frames, and so truth lines,
    /// flow while a video client is connected.
    #[arg(long, value_name = "PORT")]
    pub truth_port: Option<u16>,
    /// Instead of serving: render the scenario's camera path into DIR in the
    /// tracking-data layout (img/, groundtruth_rect.txt, truth.jsonl, meta.json),
    /// then exit. DIR must not exist or be empty.
    #[arg(long, value_name = "DIR")]
    pub record: Option<PathBuf>,
    /// Frames to record (with --record; ~30 per simulated second).
    #[arg(long, default_value_t = 300, requires = "record")]
    pub frames: u32,
}

/// Record a sequence, or run the simulator until Ctrl-C.
pub fn run(args: Args) -> anyhow::Result<()> {
    match args.record.clone() {
        Some(dir) => record(&args, &dir),
        None => serve(args),
    }
}

/// `--record DIR --frames N`: the offline recorder (no sockets).
fn record(args: &Args, dir: &Path) -> anyhow::Result<()> {
    let scenario = match &args.scenario {
        Some(path) => Scenario::load(path)?,
        None => Scenario::default_scene(),
    };
    let mut world = World::new(&scenario, args.persons_dir.as_deref())?;
    if let Some(people) = placed_people(args, &scenario)? {
        world.place(people)?;
    }
    let opts = RecordOptions {
        frames: args.frames,
        scenario_label: Some(args.scenario.as_ref().map_or_else(
            || "default (built in)".to_string(),
            |p| p.display().to_string(),
        )),
        ..RecordOptions::default()
    };
    let bar = report::progress(u64::from(args.frames), "record");
    let meta = record_sequence(&mut world, dir, &opts, |i| bar.set_position(u64::from(i)))?;
    bar.finish();
    eprintln!("recorded {} frames into {}", meta.frames, dir.display());
    report::emit_json(&meta, None)
}

fn serve(args: Args) -> anyhow::Result<()> {
    let cfg = SimConfig {
        bind: args.bind,
        ports: SimPorts::STANDARD,
        scenario: args.scenario.clone(),
        persons_dir: args.persons_dir.clone(),
        time_scale: args.time_scale,
        seed: args.seed,
        ..SimConfig::default()
    };
    let rt = tokio::runtime::Runtime::new()?;
    rt.block_on(async move {
        let handle = sim::spawn(cfg).await?;
        if let Some(people) = placed_people(&args, handle.scenario())? {
            handle.world_control().place(people).await?;
        }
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
        if let Some(port) = args.truth_port {
            let listener = truth_listener(&handle, port).await?;
            let addr = listener.local_addr()?;
            eprintln!("ground truth: JSON lines on tcp {addr}");
            tokio::spawn(serve_truth(listener, handle.truth_stream()));
        }
        tokio::signal::ctrl_c().await?;
        handle.shutdown().await;
        anyhow::Ok(())
    })
}

/// `--person PHOTO --lookalikes N`: the photo's person and look-alikes, cut out as the
/// station cuts out an uploaded photo (GHD's segmentation refined by GrabCut; GrabCut alone
/// when GHD finds no person in the photo).
fn placed_people(args: &Args, scenario: &Scenario) -> anyhow::Result<Option<Vec<PlacedPerson>>> {
    let Some(path) = &args.person else {
        return Ok(None);
    };
    let photo = opencv::imgcodecs::imread(
        path.to_str().context("non-UTF-8 photo path")?,
        opencv::imgcodecs::IMREAD_COLOR,
    )?;
    anyhow::ensure!(
        !opencv::prelude::MatTraitConst::empty(&photo),
        "cannot read the photo {}",
        path.display()
    );
    let cfg = PursuitConfig::default();
    let ghd = Ghd::new(cfg.photo_ghd.clone())?;
    let seg = match PhotoTarget::from_photo(&ghd, &photo, &cfg.acquire) {
        Ok(t) => segmentation(&t),
        Err(e) => {
            eprintln!(
                "GHD found no usable person in {} ({e}); cutting out by GrabCut alone",
                path.display()
            );
            Segmentation::default()
        }
    };
    let opts = PlaceOptions {
        lookalikes: usize::from(args.lookalikes),
        seed: args.seed,
        serial: 1,
    };
    Ok(Some(place_photo(scenario, &photo, &seg, &opts)?))
}

/// Bind the truth port on the simulator's address; an AR.Drone port is refused
/// (the truth never travels on the drone's ports).
async fn truth_listener(sim: &SimHandle, port: u16) -> anyhow::Result<TcpListener> {
    let p = sim.ports();
    let drone_ports = [p.at, p.navdata, p.video, p.control, p.ftp];
    let standard = SimPorts::STANDARD;
    let reserved = [
        standard.at,
        standard.navdata,
        standard.video,
        standard.control,
        standard.ftp,
    ];
    anyhow::ensure!(
        !drone_ports.contains(&port) && !reserved.contains(&port),
        "--truth-port {port} is an AR.Drone port; choose another"
    );
    let addr = SocketAddr::new(sim.addr(), port);
    TcpListener::bind(addr)
        .await
        .with_context(|| format!("cannot bind the truth port {addr}"))
}

/// Accept truth clients; each gets every record from its connection on.
async fn serve_truth(listener: TcpListener, records: Receiver<Arc<TruthRecord>>) {
    loop {
        match listener.accept().await {
            Ok((stream, _)) => {
                tokio::spawn(truth_client(stream, records.resubscribe()));
            }
            Err(e) => tracing::warn!("truth port accept failed: {e}"),
        }
    }
}

/// One JSON line per frame until the client goes away; a client too slow to keep
/// up skips the records it missed (frame numbers jump).
async fn truth_client(mut stream: TcpStream, mut records: Receiver<Arc<TruthRecord>>) {
    loop {
        let record = match records.recv().await {
            Ok(r) => r,
            Err(RecvError::Lagged(_)) => continue,
            Err(RecvError::Closed) => return,
        };
        let Ok(mut line) = serde_json::to_string(&*record) else {
            continue;
        };
        line.push('\n');
        if stream.write_all(line.as_bytes()).await.is_err() {
            return;
        }
    }
}
