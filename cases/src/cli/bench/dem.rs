//! `segflow bench dem`.

use crate::cli::NotBuilt;
use clap::Args;

/// Arguments of `segflow bench dem`.
#[derive(Debug, Args)]
pub struct DemBenchArgs {
    /// Arguments (this benchmark is not built yet).
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    pub rest: Vec<String>,
}

/// Runs `segflow bench dem`.
pub fn run(_args: DemBenchArgs) -> anyhow::Result<()> {
    Err(NotBuilt {
        what: "bench dem",
        detail: "the benchmarked capability is not built yet",
    }
    .into())
}
