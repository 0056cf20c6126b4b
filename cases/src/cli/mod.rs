//! The `segflow` command line.
//!
//! Each subcommand lives in its own module with a clap `Args` struct and a `run` function.
//! Raw values are validated there and turned into library configuration; the libraries do the
//! work. Every subcommand that reports results takes `--json` (one JSON document on stdout)
//! and prints a readable table otherwise.
//!
//! Exit codes: 0 success, 1 failure (the whole error chain is printed), 2 usage error
//! (including a subcommand that is not built yet).

use clap::{Parser, Subcommand};
use std::process::ExitCode;

pub mod bench;
pub mod case;
pub mod coarse_grain;
mod dataout;
pub mod demo;
pub mod diagnose;
pub mod discover;
mod dump_import;
pub mod fit;
pub mod output;
pub mod pegs;
pub mod predict;
pub mod replicas;
pub mod report;
pub mod resources;
pub mod run;
pub mod shell;
pub mod solve;
pub mod sweep;

/// `segflow --version`: the crate version and the commit it was built from (`unknown` when
/// built without git; `-dirty` when tracked files differed from the commit), see `build.rs`.
pub const VERSION: &str = concat!(
    env!("CARGO_PKG_VERSION"),
    " (commit ",
    env!("SEGFLOW_COMMIT"),
    ")"
);

/// segflow: DEM of granular flow coupled to a continuum model of size segregation.
#[derive(Debug, Parser)]
#[command(
    name = "segflow",
    version = VERSION,
    about = "segflow: DEM of granular flow coupled to a continuum model of size segregation"
)]
pub struct Cli {
    /// Threads of the parallel work (DEM steps, fits, coarse-graining, sweeps); default: all
    /// cores (or RAYON_NUM_THREADS). Results do not depend on it. `segflow bench dem` takes
    /// a list (`--threads 1,2`) and runs once per count.
    #[arg(long, global = true, value_delimiter = ',', value_name = "N")]
    pub threads: Vec<usize>,
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands of `segflow`.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run the periodic-chute pipeline (DEM -> profiles -> fit -> diagnosis) on an embedded case.
    Demo(demo::DemoArgs),
    /// Run a case file (TOML).
    Run(run::RunArgs),
    /// List the embedded cases, or print one (with `--set` overrides) to start a case file from.
    Case(case::CaseArgs),
    /// Run a case once per value of one of its fields, and analyse across the points.
    Sweep(sweep::SweepArgs),
    /// Coarse-grain particle files (LAMMPS/LIGGGHTS dumps) into a dataset of depth profiles.
    CoarseGrain(coarse_grain::CoarseGrainArgs),
    /// Solve the continuum segregation model described by a model file.
    Solve(solve::SolveArgs),
    /// Closed-form predictions: segregation time t_S, critical frequency f_crit, chute length L_crit.
    Predict(predict::PredictArgs),
    /// Fit the continuum model to a dataset.
    Fit(fit::FitArgs),
    /// Show where the model fails on a dataset and which physical effect is missing.
    Diagnose(diagnose::DiagnoseArgs),
    /// Search a library of conservative flux and diffusivity terms for what the model misses.
    Discover(discover::DiscoverArgs),
    /// Peg-array static separator: random-walk model and DEM case.
    Pegs(pegs::PegsArgs),
    /// Benchmarks of the DEM engine, the continuum solver and the fits.
    Bench(bench::BenchArgs),
    /// Write a self-contained HTML report (summary, parameters, failures, history, pictures) of
    /// an output folder.
    Report(report::ReportArgs),
    /// Print the shell completion script (bash, zsh, fish, elvish, powershell) on stdout.
    Completions(shell::CompletionsArgs),
    /// Print the man page (roff) on stdout, or write every page into a directory.
    Man(shell::ManArgs),
}

/// A command-line value that is out of range or inconsistent (exit code 2).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct UsageError(pub String);

/// A subcommand or option whose capability is not built yet (exit code 2).
#[derive(Debug, thiserror::Error)]
#[error("`segflow {what}` is not built yet: {detail}")]
pub struct NotBuilt {
    /// The subcommand (and option) that was asked for.
    pub what: &'static str,
    /// What is missing.
    pub detail: &'static str,
}

/// Parses the process arguments, runs the subcommand and maps the outcome to an exit code.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    exit_code(dispatch(cli))
}

/// Runs one parsed command line: on a pool of `--threads` threads when given.
pub fn dispatch(mut cli: Cli) -> anyhow::Result<()> {
    if cli.threads.contains(&0) {
        return Err(UsageError("--threads must be >= 1".into()).into());
    }
    if let Command::Bench(bench::BenchArgs {
        which: bench::BenchCommand::Dem(a),
    }) = &mut cli.command
    {
        // the benchmark runs once per count, each on its own pool
        a.threads = std::mem::take(&mut cli.threads);
    }
    match cli.threads[..] {
        [] => run_command(cli.command),
        [n] => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|e| anyhow::anyhow!("building a pool of {n} threads: {e}"))?
            .install(|| run_command(cli.command)),
        _ => Err(UsageError(format!(
            "--threads {}: one thread count (a list is for `segflow bench dem` only)",
            cli.threads
                .iter()
                .map(|n| n.to_string())
                .collect::<Vec<_>>()
                .join(",")
        ))
        .into()),
    }
}

fn run_command(command: Command) -> anyhow::Result<()> {
    match command {
        Command::Demo(a) => demo::run(a),
        Command::Run(a) => run::run(a),
        Command::Case(a) => case::run(a),
        Command::Sweep(a) => sweep::run(a),
        Command::CoarseGrain(a) => coarse_grain::run(a),
        Command::Solve(a) => solve::run(a),
        Command::Predict(a) => predict::run(a),
        Command::Fit(a) => fit::run(a),
        Command::Diagnose(a) => diagnose::run(a),
        Command::Discover(a) => discover::run(a),
        Command::Pegs(a) => pegs::run(a),
        Command::Bench(a) => bench::run(a),
        Command::Report(a) => report::run(a),
        Command::Completions(a) => shell::run_completions(a),
        Command::Man(a) => shell::run_man(a),
    }
}

/// Prints an error with its whole chain of causes and chooses the exit code.
pub fn exit_code(result: anyhow::Result<()>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            for line in error_lines(&err) {
                eprintln!("{line}");
            }
            let usage = err
                .chain()
                .any(|e| e.is::<UsageError>() || e.is::<NotBuilt>());
            ExitCode::from(if usage { 2 } else { 1 })
        }
    }
}

/// The lines `exit_code` prints for an error: `error: ...` and one `caused by: ...` per cause.
/// A cause whose text the message before it already ends with is left out (an I/O error is
/// said once), and control characters from input files are shown escaped (`\u{1b}`), never
/// sent to the terminal.
pub fn error_lines(err: &anyhow::Error) -> Vec<String> {
    let mut lines = Vec::new();
    let mut prev = String::new();
    for (i, cause) in err.chain().enumerate() {
        let text = cause.to_string();
        if i > 0 && !text.is_empty() && prev.trim_end().ends_with(text.trim_end()) {
            continue;
        }
        let shown = output::escape_control(&text);
        lines.push(if i == 0 {
            format!("error: {shown}")
        } else {
            format!("  caused by: {shown}")
        });
        prev = text;
    }
    lines
}
