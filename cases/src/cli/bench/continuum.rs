//! `segflow bench continuum`.

use crate::cli::NotBuilt;
use clap::Args;

/// Arguments of `segflow bench continuum`.
#[derive(Debug, Args)]
pub struct ContinuumBenchArgs {
    /// Arguments (this benchmark is not built yet).
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    pub rest: Vec<String>,
}

/// Runs `segflow bench continuum`.
pub fn run(_args: ContinuumBenchArgs) -> anyhow::Result<()> {
    Err(NotBuilt {
        what: "bench continuum",
        detail: "the benchmarked capability is not built yet",
    }
    .into())
}
