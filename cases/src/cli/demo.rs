//! `segflow demo`: the periodic-chute pipeline on the embedded default case.

use super::NotBuilt;
use clap::Args;

/// Arguments of `segflow demo`.
#[derive(Debug, Args)]
pub struct DemoArgs {
    /// Arguments (this subcommand is not built yet).
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    pub rest: Vec<String>,
}

/// Runs `segflow demo`.
pub fn run(_args: DemoArgs) -> anyhow::Result<()> {
    Err(NotBuilt {
        what: "demo",
        detail: "needs the periodic-chute pipeline (DEM, fields, fit, diagnosis)",
    }
    .into())
}
