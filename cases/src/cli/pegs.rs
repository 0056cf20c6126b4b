//! `segflow pegs`: peg-array separator: random walk and DEM.

use super::NotBuilt;
use clap::Args;

/// Arguments of `segflow pegs`.
#[derive(Debug, Args)]
pub struct PegsArgs {
    /// Arguments (this subcommand is not built yet).
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    pub rest: Vec<String>,
}

/// Runs `segflow pegs`.
pub fn run(_args: PegsArgs) -> anyhow::Result<()> {
    Err(NotBuilt {
        what: "pegs",
        detail: "needs the peg random-walk model",
    }
    .into())
}
