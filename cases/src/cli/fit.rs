//! `segflow fit`: fit the continuum model to a dataset.

use super::NotBuilt;
use clap::Args;

/// Arguments of `segflow fit`.
#[derive(Debug, Args)]
pub struct FitArgs {
    /// Arguments (this subcommand is not built yet).
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    pub rest: Vec<String>,
}

/// Runs `segflow fit`.
pub fn run(_args: FitArgs) -> anyhow::Result<()> {
    Err(NotBuilt {
        what: "fit",
        detail: "needs the fitting crate",
    }
    .into())
}
