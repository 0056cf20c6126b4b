//! `segflow run`: run a case file.

use super::NotBuilt;
use clap::Args;

/// Arguments of `segflow run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// Arguments (this subcommand is not built yet).
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    pub rest: Vec<String>,
}

/// Runs `segflow run`.
pub fn run(_args: RunArgs) -> anyhow::Result<()> {
    Err(NotBuilt {
        what: "run",
        detail: "needs the case runner",
    }
    .into())
}
