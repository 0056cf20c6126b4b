//! `segflow diagnose`: where the model fails and which effect is missing.

use super::NotBuilt;
use clap::Args;

/// Arguments of `segflow diagnose`.
#[derive(Debug, Args)]
pub struct DiagnoseArgs {
    /// Arguments (this subcommand is not built yet).
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    pub rest: Vec<String>,
}

/// Runs `segflow diagnose`.
pub fn run(_args: DiagnoseArgs) -> anyhow::Result<()> {
    Err(NotBuilt {
        what: "diagnose",
        detail: "needs the fitting crate",
    }
    .into())
}
