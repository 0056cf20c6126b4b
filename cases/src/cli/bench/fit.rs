//! `segflow bench fit`: times `segflow diagnose` (fit, residual analysis, every candidate
//! refit) on a dataset. Run it with `RAYON_NUM_THREADS=1` for the one-core figure.

use crate::cli::fit::{load_dataset, model_of};
use crate::cli::output::print_json;
use clap::Args;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `segflow bench fit`.
#[derive(Debug, Args)]
pub struct FitBenchArgs {
    /// The dataset to diagnose.
    pub dataset: PathBuf,
    /// The model to start from.
    #[arg(long, value_delimiter = ',', default_value = "linear")]
    pub effects: Vec<String>,
    /// Repetitions (the median is reported).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=100))]
    pub repeat: u32,
    /// Print one JSON document.
    #[arg(long)]
    pub json: bool,
}

/// Runs `segflow bench fit`.
pub fn run(args: FitBenchArgs) -> anyhow::Result<()> {
    let ds = load_dataset(&args.dataset)?;
    let opts = fitting::DiagnoseOptions::default();
    let model = model_of(&args.effects, &opts.library)?;
    let mut times = Vec::new();
    let mut evals = (0, 0);
    let mut verdict = String::new();
    for _ in 0..args.repeat {
        let t = Instant::now();
        let d = fitting::diagnose(&ds, &model, &opts)?;
        times.push(t.elapsed().as_secs_f64());
        let full = d.base.evaluations
            + d.candidates
                .iter()
                .map(|c| c.fit.evaluations)
                .sum::<usize>();
        let coarse = d.base.coarse_evaluations
            + d.candidates
                .iter()
                .map(|c| c.fit.coarse_evaluations)
                .sum::<usize>();
        evals = (full, coarse);
        verdict = d.verdict.as_str().to_string();
    }
    times.sort_by(f64::total_cmp);
    let median = times[times.len() / 2];
    let threads = rayon::current_num_threads();
    if args.json {
        return print_json(&serde_json::json!({
            "dataset": ds.name, "median_s": median, "min_s": times[0], "repeat": args.repeat,
            "threads": threads, "full_solves": evals.0, "coarse_solves": evals.1, "verdict": verdict,
        }));
    }
    println!(
        "bench fit: diagnose `{}` on {} ({} threads): median {:.3} s, min {:.3} s over {} runs; \
         {} full and {} coarse solves; verdict {}",
        args.effects.join(","),
        ds.name,
        threads,
        median,
        times[0],
        args.repeat,
        evals.0,
        evals.1,
        verdict
    );
    Ok(())
}
