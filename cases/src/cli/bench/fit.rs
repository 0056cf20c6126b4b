//! `segflow bench fit`.

use crate::cli::NotBuilt;
use clap::Args;

/// Arguments of `segflow bench fit`.
#[derive(Debug, Args)]
pub struct FitBenchArgs {
    /// Arguments (this benchmark is not built yet).
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    pub rest: Vec<String>,
}

/// Runs `segflow bench fit`.
pub fn run(_args: FitBenchArgs) -> anyhow::Result<()> {
    Err(NotBuilt {
        what: "bench fit",
        detail: "the benchmarked capability is not built yet",
    }
    .into())
}
