//! `segflow run CASE.toml [--out DIR] [--resume | --force] [--json]`: run a case file end to
//! end on the case framework, for whichever system its `system` key names (the periodic
//! chute: DEM -> dataset -> fit -> diagnosis -> t_S; the peg separator: DEM trials -> exit
//! times against the walk), writing everything into the output folder.

use super::output::print_json;
use crate::framework::casefile::{Fields, Header, read_header};
use crate::framework::overrides::{self, Override};
use crate::framework::{self, Mode, RunError, System};
use crate::systems::{self, EMBEDDED, SYSTEMS, Visit};
use anyhow::Context;
use clap::Args;
use std::path::{Path, PathBuf};

/// Arguments of `segflow run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The case file (TOML, see docs/cases.md), or the name of an embedded case:
    /// `periodic_chute` (the source's full-size case), `demo`, `pegs`, `drum`, `finite_chute` or `ratchet`
    /// (`systems::EMBEDDED`).
    pub case: PathBuf,
    /// Output folder (default `segflow-out/<case name>`); a run works in `OUT.partial` and
    /// renames it into place when complete.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Continue an interrupted run from its checkpoint (`OUT.partial/checkpoint.bin`, or
    /// `OUT/checkpoint.bin` of a finished run: then only what follows is redone).
    #[arg(long, conflicts_with = "force")]
    pub resume: bool,
    /// Replace earlier results in OUT (they are kept until the new run has succeeded).
    #[arg(long)]
    pub force: bool,
    /// Print the summary as one JSON document on stdout.
    #[arg(long)]
    pub json: bool,
    /// Do not show progress.
    #[arg(long)]
    pub quiet: bool,
    /// Change one field of the case before it runs: `KEY=VALUE`, KEY the dotted path as in
    /// the case file (`chute.length`, `mixture.species[1].diameter`), VALUE a TOML literal
    /// (a bare word is a string); repeatable. The run's `case.toml` holds the result.
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = overrides::parse_set)]
    pub set: Vec<Override>,
}

/// How the output is shown.
#[derive(Debug, Clone, Copy)]
pub struct Show {
    /// One JSON document on stdout.
    pub json: bool,
    /// No progress display.
    pub quiet: bool,
}

/// Reads a case by path or embedded name; returns the text and where it came from.
pub fn read_case(case: &Path) -> anyhow::Result<(String, PathBuf)> {
    if case.exists() {
        let text = std::fs::read_to_string(case)
            .with_context(|| format!("reading case file {}", case.display()))?;
        return Ok((text, case.to_path_buf()));
    }
    let Some(&(_, embedded)) = EMBEDDED.iter().find(|(n, _)| Some(*n) == case.to_str()) else {
        let names: Vec<&str> = EMBEDDED.iter().map(|(n, _)| *n).collect();
        return Err(super::UsageError(format!(
            "case file {} does not exist (embedded cases: {})",
            case.display(),
            names.join(", ")
        ))
        .into());
    };
    Ok((
        embedded.to_string(),
        PathBuf::from(format!("<embedded {}.toml>", case.display())),
    ))
}

/// The mode of a run from its flags.
pub fn mode(resume: bool, force: bool) -> Mode {
    match (resume, force) {
        (true, _) => Mode::Resume,
        (false, true) => Mode::Force,
        (false, false) => Mode::Fresh,
    }
}

/// A run's error as the command line reports it: an unusable output folder is a usage error
/// (exit code 2), a case-file error is shown as it is (it names file, line and field), and
/// anything else gets `context` (what was being run, into where).
pub fn cli_error(e: RunError, context: impl FnOnce() -> String) -> anyhow::Error {
    match e {
        e if e.is_usage() => super::UsageError(e.to_string()).into(),
        RunError::Case(e) => e.into(),
        e => anyhow::Error::new(e).context(context()),
    }
}

/// The error for a `system` no system has: names the field, its line and the systems there are.
pub fn unknown_system(text: &str, origin: &Path, header: &Header) -> anyhow::Error {
    let names: Vec<String> = SYSTEMS.iter().map(|(n, _)| format!("\"{n}\"")).collect();
    let f = Fields::new(text, origin);
    let at = text
        .lines()
        .take(header.line - 1)
        .map(|l| l.len() + 1)
        .sum();
    f.err(
        Some(at..at + 1),
        header.key,
        format!("\"{}\"", header.system),
        &names.join(", "),
    )
    .into()
}

struct RunVisit<'a> {
    text: &'a str,
    origin: &'a Path,
    out: Option<PathBuf>,
    mode: Mode,
    show: Show,
}

impl Visit for RunVisit<'_> {
    type Output = anyhow::Result<()>;
    fn visit<S: System>(self) -> anyhow::Result<()> {
        run_system::<S>(self.text, self.origin, self.out, self.mode, self.show)
    }
}

/// Runs case text `text` (from `origin`, with `sets` applied) on the system its header names.
pub fn execute(
    text: &str,
    origin: &Path,
    sets: &[Override],
    out: Option<PathBuf>,
    mode: Mode,
    show: Show,
) -> anyhow::Result<()> {
    let text = overrides::apply(text, origin, sets)?;
    let header = read_header(&text, origin)?;
    let visit = RunVisit {
        text: &text,
        origin,
        out,
        mode,
        show,
    };
    systems::dispatch(&header.system, visit)
        .unwrap_or_else(|| Err(unknown_system(&text, origin, &header)))
}

fn run_system<S: System>(
    text: &str,
    origin: &Path,
    out: Option<PathBuf>,
    mode: Mode,
    show: Show,
) -> anyhow::Result<()> {
    let case = S::parse(text, origin)?;
    let out = out.unwrap_or_else(|| PathBuf::from("segflow-out").join(S::name(&case)));
    let opts = framework::RunOptions {
        out: out.clone(),
        mode,
        progress: !show.quiet && !show.json,
        stop_after: None,
    };
    let result = framework::run::<S>(&case, text, &opts).map_err(|e| {
        cli_error(e, || {
            format!("running case `{}` into {}", S::name(&case), out.display())
        })
    })?;
    let summary = result
        .summary
        .as_ref()
        .expect("a run of the command line completes");
    if show.json {
        print_json(summary)?;
    } else {
        print!("{}", S::summary_text(summary));
        println!("\nresults in {}", result.dir.display());
    }
    Ok(())
}

/// Runs `segflow run`. Under `mpirun -np N` (built with the feature `mpi`), rank 0 runs the
/// case and writes every output; the DEM engine's steps between two samples run decomposed
/// over all ranks, the other ranks only follow (docs/architecture.md, "MPI").
pub fn run(args: RunArgs) -> anyhow::Result<()> {
    #[cfg(feature = "mpi")]
    if let Some(rank) = dem::parallel::init_world()? {
        if rank > 0 {
            dem::parallel::with_world(|w| dem::parallel::follow(w, None));
            return Ok(());
        }
        let r = run_here(args);
        dem::parallel::with_world(dem::parallel::stop_followers);
        return r;
    }
    run_here(args)
}

fn run_here(args: RunArgs) -> anyhow::Result<()> {
    let (text, origin) = read_case(&args.case)?;
    execute(
        &text,
        &origin,
        &args.set,
        args.out,
        mode(args.resume, args.force),
        Show {
            json: args.json,
            quiet: args.quiet,
        },
    )
}
