//! `segflow demo [--out DIR] [--json]`: the periodic-chute pipeline on the small embedded
//! demo case (cases/cases/demo.toml; about two minutes of DEM on 2 cores), then the fit,
//! the diagnosis and the segregation time against the DEM's own onset.

use clap::Args;
use std::path::PathBuf;

/// Arguments of `segflow demo`.
#[derive(Debug, Args)]
pub struct DemoArgs {
    /// Output folder (created).
    #[arg(long, default_value = "segflow-out/demo")]
    pub out: PathBuf,
    /// Continue an interrupted demo from its checkpoint.
    #[arg(long, conflicts_with = "force")]
    pub resume: bool,
    /// Replace the results of an earlier demo in OUT (kept until the new run succeeds).
    #[arg(long)]
    pub force: bool,
    /// Print the summary as one JSON document on stdout.
    #[arg(long)]
    pub json: bool,
    /// Do not draw the progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// Runs `segflow demo`.
pub fn run(args: DemoArgs) -> anyhow::Result<()> {
    let mode = match (args.resume, args.force) {
        (true, _) => crate::framework::Mode::Resume,
        (false, true) => crate::framework::Mode::Force,
        (false, false) => crate::framework::Mode::Fresh,
    };
    let show = super::run::Show {
        json: args.json,
        quiet: args.quiet,
    };
    let origin = std::path::Path::new("<embedded demo.toml>");
    let out = args.out.clone();
    super::run::execute(
        crate::chute::DEMO_TOML,
        origin,
        &[],
        Some(args.out),
        mode,
        show,
    )?;
    super::report::write_report(&out).map(drop)
}
