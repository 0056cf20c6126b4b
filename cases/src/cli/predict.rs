//! `segflow predict`: closed-form t_S, f_crit and L_crit.

use super::NotBuilt;
use clap::Args;

/// Arguments of `segflow predict`.
#[derive(Debug, Args)]
pub struct PredictArgs {
    /// Arguments (this subcommand is not built yet).
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    pub rest: Vec<String>,
}

/// Runs `segflow predict`.
pub fn run(_args: PredictArgs) -> anyhow::Result<()> {
    Err(NotBuilt {
        what: "predict",
        detail: "needs the closed-form theory",
    }
    .into())
}
