//! `pursuit eval acquire`: the station's acquisition on every photo of a persons folder,
//! each person placed into a scenario's world and seen from a still camera (see
//! `pursuit_lab::eval::acquire` for what is measured and why).

use std::path::PathBuf;

use pursuit_drone::sim::world::Scenario;
use pursuit_lab::eval::acquire::{self, AcquireOptions};
use pursuit_lab::eval::report::emit_json;
use pursuit_lab::eval::split::Split;
use pursuit_server::config::{Config, Overrides};

/// Arguments of `pursuit eval acquire`.
#[derive(clap::Args)]
pub struct Args {
    /// Folder of people photos laid out like `persons/ccp` (its `photos/*.jpg`).
    #[arg(long)]
    persons: PathBuf,
    /// Only the photos of this split: `val` = every third photo by number (never tuned
    /// on), `dev` = the others.
    #[arg(long, value_enum)]
    split: Option<Split>,
    /// The world the people are placed into (a scenario file, drone/scenarios/README.md):
    /// its ground, backdrop and light; its own people are left out.
    #[arg(long, default_value = "drone/scenarios/standby.toml")]
    scenario: PathBuf,
    /// Camera distances from the person, m (where a pursuit acquires: GHD finds people
    /// within about 2.5–4 m at 640×360).
    #[arg(long, value_delimiter = ',', default_values_t = [3.0, 4.0])]
    distances: Vec<f64>,
    /// Views per distance, each 2 s later and from another side of the person.
    #[arg(long, default_value_t = 6, value_parser = clap::value_parser!(u32).range(1..=360))]
    views: u32,
    /// The station's config file (TOML, as `pursuit serve --config`); `PURSUIT_PURSUIT__*`
    /// variables apply on top, as in the station.
    #[arg(long)]
    config: Option<PathBuf>,
    /// GHD variant for the photo (default: the station's).
    #[arg(long)]
    photo_ghd_variant: Option<String>,
    /// GHD variant for the live frames (default: the station's).
    #[arg(long)]
    ghd_variant: Option<String>,
    /// Write every rendered view into this folder (created) as `PHOTO-dD-yY.png`.
    #[arg(long, value_name = "DIR")]
    views_dir: Option<PathBuf>,
    /// Also write the JSON report here.
    #[arg(long)]
    json: Option<PathBuf>,
}

/// Run the evaluation and print the report.
pub fn run(args: Args) -> anyhow::Result<()> {
    anyhow::ensure!(
        args.distances.iter().all(|d| (0.5..=50.0).contains(d)),
        "--distances must lie in 0.5..=50 m"
    );
    let mut station = Config::load(args.config.as_deref(), &Overrides::default())?.pursuit;
    if let Some(name) = &args.photo_ghd_variant {
        station.photo_ghd = crate::cmd::ghd_variant(name)?;
    }
    if let Some(name) = &args.ghd_variant {
        station.ghd = crate::cmd::ghd_variant(name)?;
    }
    let opts = AcquireOptions {
        scenario: Scenario::load(&args.scenario)?,
        distances_m: args.distances,
        views: args.views as usize,
        station,
        views_dir: args.views_dir,
    };
    if let Some(dir) = &opts.views_dir {
        std::fs::create_dir_all(dir)
            .map_err(|e| anyhow::anyhow!("cannot create {}: {e}", dir.display()))?;
    }
    let photos = acquire::photo_paths(&args.persons, args.split)?;
    opencv::core::set_num_threads(1)?;
    let report = acquire::evaluate(&photos, &opts, args.split)?;
    emit_json(&report, args.json.as_deref())
}
