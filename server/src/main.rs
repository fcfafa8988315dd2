//! `pursuit` — the Pursuit GCS command-line front end. Each subcommand lives in
//! its own module under `cmd/`; the work itself is in the libraries.

mod cmd;

use clap::{Parser, Subcommand};

/// Pursuit GCS: a ground control station that makes an AR.Drone 2.0 (or the
/// built-in simulator) find and follow one person given only a photo of them.
#[derive(Parser)]
#[command(name = "pursuit", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Start the ground station (built-in simulator by default, or --drone IP).
    Serve(cmd::serve::Args),
    /// Run the AR.Drone 2.0 simulator alone, for the station or other clients.
    Sim(cmd::sim::Args),
    /// Decode AR.Drone captures (navdata datagrams, PaVE video streams) to JSON.
    Decode(cmd::decode::Args),
    /// Evaluation harnesses: colour, detect, track (JSON, progress bar, plots).
    Eval(cmd::eval::Args),
    /// Run a colour method on a photo and write the result images.
    Colour(cmd::colour::Args),
    /// Detect the person in a photo (GHD) and write a panel of every stage.
    Detect(cmd::detect::Args),
    /// Track a target through a sequence and write an annotated video.
    Track(cmd::track::Args),
    /// Benchmarks: `bench pipeline` times the per-frame loop (JSON, progress bar).
    Bench(cmd::bench::Args),
    /// Run a scored mission in the simulator (closed loop through the real protocol).
    Mission(cmd::mission::Args),
    /// Show the effective configuration (`pursuit config --print`).
    Config(cmd::config::Args),
    /// Re-run the pursuit loop offline from a recording's blackbox (gcs.md §4).
    Replay(cmd::replay::Args),
}

fn main() -> anyhow::Result<()> {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "info".into()),
        )
        .with_writer(std::io::stderr)
        .init();
    match Cli::parse().command {
        Command::Serve(args) => cmd::serve::run(args),
        Command::Sim(args) => cmd::sim::run(args),
        Command::Decode(args) => cmd::decode::run(args),
        Command::Eval(args) => cmd::eval::run(args),
        Command::Colour(args) => cmd::colour::run(args),
        Command::Detect(args) => cmd::detect::run(args),
        Command::Track(args) => cmd::track::run(args),
        Command::Bench(args) => cmd::bench::run(args),
        Command::Mission(args) => cmd::mission::run(args),
        Command::Config(args) => cmd::config::run(args),
        Command::Replay(args) => cmd::replay::run(args),
    }
}
