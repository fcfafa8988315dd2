//! `pursuit mission --scenario FILE --headless [--duration S] [--time-scale X]
//! [--target-photo ID] [--json OUT]`
//! (evaluation.md): the closed loop in the simulator, scored with its ground truth.

use std::path::PathBuf;

use pursuit_lab::eval::report;
use pursuit_lab::mission::{self, MissionConfig, MissionMode, MissionOptions};

/// Arguments of `pursuit mission`.
#[derive(clap::Args)]
pub struct Args {
    /// Scenario file (TOML, drone/scenarios/README.md), e.g. drone/scenarios/standby.toml.
    #[arg(long)]
    scenario: PathBuf,
    /// Run without the station UI (the only way missions run; the flag keeps the
    /// evaluation.md command line).
    #[arg(long)]
    headless: bool,
    /// Simulated seconds to fly (default: the scenario's duration_s, else 60).
    #[arg(long)]
    duration: Option<f64>,
    /// Simulated seconds per wall second (default: the scenario's time_scale). Use a value
    /// below 1 on a slow or loaded machine: the score counts frames on the simulated clock.
    #[arg(long)]
    time_scale: Option<f64>,
    /// The mission (default: from the scenario — a calibration template → calibration,
    /// a patrol route → search, a drone on a raised start → sentry, else standby).
    #[arg(long, value_enum)]
    mode: Option<ModeArg>,
    /// Folder of people photos laid out like shared/data/persons/ccp (default:
    /// $PURSUIT_SHARED/data/persons/ccp when it exists; else generated looks).
    #[arg(long)]
    persons_dir: Option<PathBuf>,
    /// Fly the scenario with this photo of the persons folder as the target (its id, e.g.
    /// 0003), in place of the one the scenario names: acquisition on photos a scenario was not
    /// written for.
    #[arg(long)]
    target_photo: Option<String>,
    /// Also write the JSON here.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Write one JSON line per processed frame (loop state next to the truth) here.
    #[arg(long)]
    trace: Option<PathBuf>,
    /// GHD variant for the live frames' candidates (default: the station's,
    /// `ghd-cut-cnn`), to measure a detector in the closed loop.
    #[arg(long)]
    ghd_variant: Option<String>,
    /// A GHD config as JSON for the live frames' candidates instead of a named
    /// variant (see `pursuit eval detect --print-config`).
    #[arg(long, conflicts_with = "ghd_variant")]
    ghd_config: Option<PathBuf>,
    /// GHD variant for the target's photo (default: the station's, `ghd-cut-cnn`).
    #[arg(long)]
    photo_ghd_variant: Option<String>,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum ModeArg {
    Standby,
    Sentry,
    Search,
    Calibration,
}

impl From<ModeArg> for MissionMode {
    fn from(m: ModeArg) -> Self {
        match m {
            ModeArg::Standby => Self::Standby,
            ModeArg::Sentry => Self::Sentry,
            ModeArg::Search => Self::Search,
            ModeArg::Calibration => Self::Calibration,
        }
    }
}

/// The shared data's persons folder, when `$PURSUIT_SHARED` points at one.
pub fn default_persons_dir() -> Option<PathBuf> {
    let dir = PathBuf::from(std::env::var_os("PURSUIT_SHARED")?).join("data/persons/ccp");
    dir.is_dir().then_some(dir)
}

/// The options of a mission given on the command line.
pub fn options(
    scenario: PathBuf,
    duration: Option<f64>,
    time_scale: Option<f64>,
    persons_dir: Option<PathBuf>,
) -> MissionOptions {
    MissionOptions {
        scenario,
        duration_s: duration,
        time_scale,
        mode: None,
        persons_dir: persons_dir.or_else(default_persons_dir),
        config: MissionConfig::default(),
        trace: None,
        record: None,
        viewer: false,
        target_photo: None,
    }
}

/// Run the mission and print its JSON.
pub fn run(args: Args) -> anyhow::Result<()> {
    if !args.headless {
        eprintln!("note: missions always run headless (watch one live with `pursuit serve`)");
    }
    let mut opts = MissionOptions {
        mode: args.mode.map(MissionMode::from),
        trace: args.trace,
        target_photo: args.target_photo,
        ..options(
            args.scenario,
            args.duration,
            args.time_scale,
            args.persons_dir,
        )
    };
    if let Some(name) = &args.ghd_variant {
        opts.config.pursuit.ghd = super::ghd_variant(name)?;
    }
    if let Some(path) = &args.ghd_config {
        opts.config.pursuit.ghd = super::ghd_config_file(path)?;
    }
    if let Some(name) = &args.photo_ghd_variant {
        opts.config.pursuit.photo_ghd = super::ghd_variant(name)?;
    }
    let out = run_mission(&opts)?;
    report::emit_json(&out, args.json.as_deref())
}

/// Runs one mission with a progress bar on the simulated clock (tenths of a second).
pub fn run_mission(opts: &MissionOptions) -> anyhow::Result<mission::MissionReport> {
    opencv::core::set_num_threads(1)?;
    let rt = tokio::runtime::Runtime::new()?;
    let bar = report::progress(0, "mission");
    let out = rt.block_on(mission::run(opts, |done, total| {
        bar.set_length((total * 10.0) as u64);
        bar.set_position((done * 10.0) as u64);
    }));
    bar.finish_and_clear();
    Ok(out?)
}
