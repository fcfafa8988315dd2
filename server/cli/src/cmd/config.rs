//! `pursuit config --print` — the effective configuration (gcs.md §1.2), as TOML a user can
//! copy into a `--config` file. The access token is not part of it (gcs.md §5).

use std::net::{IpAddr, SocketAddr};
use std::path::PathBuf;

use anyhow::Context;
use pursuit_server::config::{Config, Overrides};

/// Show the configuration `pursuit serve` would run with.
#[derive(clap::Args)]
pub struct Args {
    /// Print the effective values (defaults < file < `PURSUIT_<SECTION>__<KEY>` < flags).
    #[arg(long)]
    print: bool,
    /// TOML configuration file, as `pursuit serve --config`.
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// As `pursuit serve --listen`.
    #[arg(long, value_name = "ADDR")]
    listen: Option<SocketAddr>,
    /// As `pursuit serve --drone`.
    #[arg(long, value_name = "IP", conflicts_with = "sim")]
    drone: Option<IpAddr>,
    /// As `pursuit serve --sim`.
    #[arg(long)]
    sim: bool,
    /// As `pursuit serve --web-dir`.
    #[arg(long, value_name = "DIR")]
    web_dir: Option<PathBuf>,
}

/// Loads the layers as `serve` does and prints the result as TOML.
pub fn run(args: Args) -> anyhow::Result<()> {
    if !args.print {
        anyhow::bail!("nothing to do: `pursuit config --print` shows the effective configuration");
    }
    let flags = Overrides {
        listen: args.listen,
        web_dir: args.web_dir,
        drone: args.drone,
        sim: args.sim,
        ..Overrides::default()
    };
    let cfg = Config::load(args.config.as_deref(), &flags)?;
    print!("{}", render(&cfg)?);
    Ok(())
}

/// The configuration as TOML. TOML has no null: an option that is off (`None`) is left out, so
/// loading the printed file gives that option its section's default again (an option whose
/// section default is on but which a caller turned off would come back on).
fn render(cfg: &Config) -> anyhow::Result<String> {
    toml::to_string_pretty(cfg).context("configuration as TOML")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_printed_defaults_parse_back_and_print_the_same() {
        let text = render(&Config::default()).expect("renders");
        assert!(text.contains("[server]"), "{text}");
        let back: Config = toml::from_str(&text).expect("parses back");
        assert_eq!(back.server, Config::default().server);
        assert_eq!(back.sim, Config::default().sim);
        let again: Config = toml::from_str(&render(&back).expect("renders")).expect("parses");
        assert_eq!(again, back, "printing is a fixed point after one load");
    }

    #[test]
    fn the_printed_defaults_load_as_a_config_file_with_no_unknown_key() {
        let dir = tempfile::tempdir().expect("temp dir");
        let file = dir.path().join("all.toml");
        std::fs::write(&file, render(&Config::default()).expect("renders")).expect("writes");
        let cfg = Config::load(Some(&file), &Overrides::default()).expect("every key is known");
        assert_eq!(cfg, Config::default());
    }
}
