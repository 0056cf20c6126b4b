//! `segflow bench`: benchmarks of the DEM engine, the continuum solver and the fits.
//!
//! Figures go to docs/performance.md together with the machine and the command.

use super::NotBuilt;
use clap::{Args, Subcommand};

/// Arguments of `segflow bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Which benchmark.
    #[command(subcommand)]
    pub which: BenchCommand,
}

/// The benchmarks.
#[derive(Debug, Subcommand)]
pub enum BenchCommand {
    /// DEM throughput on the peer benchmark chute (particle-steps per second).
    Dem(RestArgs),
    /// Continuum 1D solve to steady state.
    Continuum(RestArgs),
    /// `diagnose` on a dataset.
    Fit(RestArgs),
}

/// Placeholder arguments of a benchmark that is not built yet.
#[derive(Debug, Args)]
pub struct RestArgs {
    /// Arguments (this benchmark is not built yet).
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    pub rest: Vec<String>,
}

/// Runs `segflow bench`.
pub fn run(args: BenchArgs) -> anyhow::Result<()> {
    let what = match args.which {
        BenchCommand::Dem(_) => "bench dem",
        BenchCommand::Continuum(_) => "bench continuum",
        BenchCommand::Fit(_) => "bench fit",
    };
    Err(NotBuilt {
        what,
        detail: "the benchmarked capability is not built yet",
    }
    .into())
}
