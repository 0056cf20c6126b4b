//! `segflow solve`: solve the continuum model of a model file.

use super::NotBuilt;
use clap::Args;

/// Arguments of `segflow solve`.
#[derive(Debug, Args)]
pub struct SolveArgs {
    /// Arguments (this subcommand is not built yet).
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    pub rest: Vec<String>,
}

/// Runs `segflow solve`.
pub fn run(_args: SolveArgs) -> anyhow::Result<()> {
    Err(NotBuilt {
        what: "solve",
        detail: "needs the continuum solver",
    }
    .into())
}
