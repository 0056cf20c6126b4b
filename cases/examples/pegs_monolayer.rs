//! Binary monolayer in the peg array (seed Figs. 58-60): mean streamwise velocity of 2 and 4 mm
//! spheres and the extent of separation E_s against the loading, with independent repeats
//! (other initial placements) for means and standard errors.
//!
//! `cargo run --release -p segflow-cases --example pegs_monolayer -- [--duration S]
//! [--average-from S] [--repeats R] [--seed K] [--pairs N,N,...] [--json FILE]`
//! (defaults: 3 s, averaged from 1 s, 4 repeats, seed 1, 6 15 30 50 70 85 pairs in the
//! 108 mm x 31.2 mm periodic box).

use cases::fsutil::write_atomic;
use cases::pegs::monolayer::{MonolayerConfig, MonolayerEnsemble, run_repeats};
use clap::Parser;
use std::path::PathBuf;

/// Command line of the example.
#[derive(Debug, Parser)]
struct Args {
    /// Simulated time of each run (s).
    #[arg(long, default_value_t = 3.0)]
    duration: f64,
    /// Start of the averaging window of the velocities (s), in [0, duration).
    #[arg(long, default_value_t = 1.0)]
    average_from: f64,
    /// Independent repeats per loading (placement seeds seed, seed + 1, ...).
    #[arg(long, default_value_t = 4)]
    repeats: usize,
    /// First placement seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Pairs (spheres of each species) per loading, comma-separated.
    #[arg(long, value_delimiter = ',', default_values_t = [6, 15, 30, 50, 70, 85])]
    pairs: Vec<usize>,
    /// Also write every ensemble (repeats included) as JSON to this file.
    #[arg(long)]
    json: Option<PathBuf>,
}

fn main() -> anyhow::Result<()> {
    let a = Args::parse();
    println!(
        "{} repeats per loading, {} s each, velocities averaged over [{}, {}] s; E_s with t = 30 s, L = 0.679 m",
        a.repeats, a.duration, a.average_from, a.duration
    );
    println!(
        "pairs  coverage  V_small (m/s)      V_large (m/s)      ratio  E_s            mean x at end, small / large (m)"
    );
    let mut all: Vec<MonolayerEnsemble> = Vec::new();
    for &n in &a.pairs {
        let mut cfg = MonolayerConfig::seed(n);
        cfg.duration = a.duration;
        cfg.average_from = a.average_from;
        cfg.seed = a.seed;
        let e = run_repeats(&cfg, a.repeats)?;
        let m = |f: fn(&cases::pegs::monolayer::RepeatSummary) -> f64| {
            e.repeats.iter().map(f).sum::<f64>() / e.repeats.len() as f64
        };
        println!(
            "{n:>5}  {:>8.3}  {:.4} +- {:.4}  {:.4} +- {:.4}  {:>5.2}  {:.3} +- {:.3}  {:.3} / {:.3}",
            e.area_coverage,
            e.velocity_small.mean,
            e.velocity_small.standard_error,
            e.velocity_large.mean,
            e.velocity_large.standard_error,
            e.velocity_ratio,
            e.extent_of_separation.mean,
            e.extent_of_separation.standard_error,
            m(|r| r.final_x_small),
            m(|r| r.final_x_large),
        );
        let each: Vec<String> = e
            .repeats
            .iter()
            .map(|r| format!("{:.3}", r.extent_of_separation))
            .collect();
        println!("       E_s of each repeat: {}", each.join(" "));
        all.push(e);
        if let Some(path) = &a.json {
            write_atomic(path, serde_json::to_string_pretty(&all)?.as_bytes())?;
        }
    }
    Ok(())
}
