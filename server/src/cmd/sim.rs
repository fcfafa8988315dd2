//! `pursuit sim` — not built yet (see the open issues).

/// Arguments (none yet).
#[derive(clap::Args)]
pub struct Args {}

/// Fails with a clear message until the command is built.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`pursuit sim` is not built yet")
}
