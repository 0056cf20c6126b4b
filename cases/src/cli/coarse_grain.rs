//! `segflow coarse-grain`: particle files to a dataset of depth profiles.

use super::NotBuilt;
use clap::Args;

/// Arguments of `segflow coarse-grain`.
#[derive(Debug, Args)]
pub struct CoarseGrainArgs {
    /// Arguments (this subcommand is not built yet).
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    pub rest: Vec<String>,
}

/// Runs `segflow coarse-grain`.
pub fn run(_args: CoarseGrainArgs) -> anyhow::Result<()> {
    Err(NotBuilt {
        what: "coarse-grain",
        detail: "needs the dump importer and coarse-graining",
    }
    .into())
}
