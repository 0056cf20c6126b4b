//! `segflow sweep CASE --vary KEY=V1,V2,... [--set KEY=VALUE]... [--out DIR] [--resume |
//! --force] [--json] [--quiet]`: run a case once per value of one of its fields and analyse
//! across the points (see [`crate::framework::sweep`]).

use super::output::print_json;
use super::run::{Show, cli_error, mode, read_case, unknown_system};
use crate::framework::casefile::read_header;
use crate::framework::overrides::{self, Override};
use crate::framework::{self, SweepOptions, System};
use crate::systems::{self, Visit};
use clap::Args;
use std::path::{Path, PathBuf};

/// Arguments of `segflow sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// The case file (TOML), or the name of an embedded case (as for `segflow run`).
    pub case: PathBuf,
    /// The field to vary and its values: `KEY=V1,V2,...` (KEY as for `--set`; the values are
    /// TOML literals, a bare word is a string), e.g. `chute.length=0.3,0.6,1,2`.
    #[arg(long, value_name = "KEY=V1,V2,...", value_parser = overrides::parse_vary)]
    pub vary: (String, Vec<toml_edit::Value>),
    /// Change a field of every point: `KEY=VALUE` (repeatable), applied before `--vary`.
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = overrides::parse_set)]
    pub set: Vec<Override>,
    /// The sweep folder (default `segflow-out/<case name>-sweep`): one run folder per point
    /// (`KEY=VALUE/`), `sweep.json`, `sweep.txt` and the system's files across the points.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Continue: finished points are kept (only their analysis is redone), interrupted ones
    /// continue from their checkpoints, missing ones start.
    #[arg(long, conflicts_with = "force")]
    pub resume: bool,
    /// Rerun every point (each point's earlier results are replaced once it succeeds).
    #[arg(long)]
    pub force: bool,
    /// Print the sweep as one JSON document on stdout.
    #[arg(long)]
    pub json: bool,
    /// Do not show progress.
    #[arg(long)]
    pub quiet: bool,
}

struct SweepVisit<'a> {
    text: &'a str,
    origin: &'a Path,
    args: &'a SweepArgs,
}

impl Visit for SweepVisit<'_> {
    type Output = anyhow::Result<()>;
    fn visit<S: System>(self) -> anyhow::Result<()> {
        let a = self.args;
        let show = Show {
            json: a.json,
            quiet: a.quiet,
        };
        let base = overrides::apply(self.text, self.origin, &a.set)?;
        let name = S::name(&S::parse(&base, self.origin)?).to_string();
        let out = a
            .out
            .clone()
            .unwrap_or_else(|| PathBuf::from("segflow-out").join(format!("{name}-sweep")));
        let opts = SweepOptions {
            out: out.clone(),
            mode: mode(a.resume, a.force),
            progress: !show.quiet && !show.json,
        };
        let (key, values) = &a.vary;
        let outcome = framework::sweep::<S>(self.text, self.origin, &a.set, key, values, &opts)
            .map_err(|e| {
                cli_error(e, || {
                    format!("sweep of `{name}` over `{key}` into {}", out.display())
                })
            })?;
        if show.json {
            print_json(&outcome)?;
        } else {
            print!("{}", framework::sweep::text_of(&outcome));
            println!("\nresults in {}", out.display());
        }
        Ok(())
    }
}

/// Runs `segflow sweep`.
pub fn run(args: SweepArgs) -> anyhow::Result<()> {
    let (text, origin) = read_case(&args.case)?;
    let header = read_header(&overrides::apply(&text, &origin, &args.set)?, &origin)?;
    let visit = SweepVisit {
        text: &text,
        origin: &origin,
        args: &args,
    };
    systems::dispatch(&header.system, visit)
        .unwrap_or_else(|| Err(unknown_system(&text, &origin, &header)))
}
