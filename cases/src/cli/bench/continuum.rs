//! `segflow bench continuum`: timings of the 1D continuum solver on one core.
//!
//! - `steady`: a 1D solve to steady state on the default grid (20 bins, saturation, beta = 3).
//! - `dataset-<model>`: a solve shaped like a reference dataset (20 bins of a 30 mm layer,
//!   2/4 mm mixture, shear rate 20/s, 13 output times 0..240 s) on default options, for the
//!   base model and for each library effect that needs no temperature profile.
//!
//! Each case is run `--repeat` times on the calling thread; the minimum and the median time
//! per solve are reported.

use super::super::output::{print_json, table};
use crate::cli::UsageError;
use clap::Args;
use continuum::{FlowProfile, Mixture, Model, Problem, SolverOptions, solve_bins, solve_steady};
use serde::Serialize;
use std::time::Instant;

/// Arguments of `segflow bench continuum`.
#[derive(Debug, Args)]
pub struct ContinuumBenchArgs {
    /// Solves per case, in 1..=100000 (`--repeats` is accepted too).
    #[arg(long, alias = "repeats", default_value_t = 200)]
    pub repeat: usize,
    /// Print one JSON document instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Timing of one case.
#[derive(Debug, Serialize)]
pub struct CaseTiming {
    /// Case name.
    pub case: String,
    /// Fastest solve (s).
    pub min_s: f64,
    /// Median solve (s).
    pub median_s: f64,
    /// Accepted time steps per solve (both grids of the Richardson pair).
    pub steps: usize,
    /// Newton iterations per solve.
    pub newton_iterations: usize,
}

fn time_it(
    repeats: usize,
    mut f: impl FnMut() -> anyhow::Result<(usize, usize)>,
) -> anyhow::Result<(f64, f64, usize, usize)> {
    let mut t = Vec::with_capacity(repeats);
    let mut stats = (0, 0);
    for _ in 0..repeats {
        let t0 = Instant::now();
        stats = f()?;
        t.push(t0.elapsed().as_secs_f64());
    }
    t.sort_by(f64::total_cmp);
    Ok((t[0], t[t.len() / 2], stats.0, stats.1))
}

/// Runs the benchmark and returns the timings.
pub fn bench(repeats: usize) -> anyhow::Result<Vec<CaseTiming>> {
    let mixture = Mixture {
        d_small: 0.002,
        d_large: 0.004,
    };
    let flow = FlowProfile::uniform(0.03, 20, 20.0);
    let opts = SolverOptions::default();
    let mut out = Vec::new();
    let sat = Model::from_names(&["saturation"])?;
    let p = Problem::well_mixed(mixture, flow.clone(), 0.6);
    let (min, med, steps, newton) = time_it(repeats, || {
        let s = solve_steady(&sat, &[3.0], &p, &opts)?;
        Ok((s.steps, s.newton_iterations))
    })?;
    out.push(CaseTiming {
        case: "steady (saturation, beta 3)".into(),
        min_s: min,
        median_s: med,
        steps,
        newton_iterations: newton,
    });
    let times: Vec<f64> = (0..=12).map(|k| 20.0 * k as f64).collect();
    let cases: [(&str, &[&str], Vec<f64>); 6] = [
        ("linear", &[], vec![2.5]),
        ("asymmetric", &["asymmetric"], vec![1.0, 3.0]),
        ("saturation", &["saturation"], vec![3.0]),
        (
            "local_shear_diffusion",
            &["local_shear_diffusion"],
            vec![2.0],
        ),
        (
            "saturation+mixture_diffusion",
            &["saturation", "mixture_diffusion"],
            vec![3.0],
        ),
        ("diffusion_scale", &["diffusion_scale"], vec![2.5, 0.02]),
    ];
    for (name, effects, params) in cases {
        let model = Model::from_names(effects)?;
        let p = Problem::well_mixed(mixture, flow.clone(), 0.5);
        let (min, med, steps, newton) = time_it(repeats, || {
            let s = solve_bins(&model, &params, &p, &times, &opts)?;
            Ok((s.steps, s.newton_iterations))
        })?;
        out.push(CaseTiming {
            case: format!("dataset-{name} (13 times to 240 s)"),
            min_s: min,
            median_s: med,
            steps,
            newton_iterations: newton,
        });
    }
    Ok(out)
}

/// Runs `segflow bench continuum`.
pub fn run(args: ContinuumBenchArgs) -> anyhow::Result<()> {
    if !(1..=100_000).contains(&args.repeat) {
        return Err(UsageError(format!("--repeat {}: allowed 1..=100000", args.repeat)).into());
    }
    let res = bench(args.repeat)?;
    if args.json {
        return print_json(&res);
    }
    let mut rows = vec![vec![
        "case".to_string(),
        "min (ms)".into(),
        "median (ms)".into(),
        "steps".into(),
        "Newton".into(),
    ]];
    for r in &res {
        rows.push(vec![
            r.case.clone(),
            format!("{:.3}", r.min_s * 1e3),
            format!("{:.3}", r.median_s * 1e3),
            r.steps.to_string(),
            r.newton_iterations.to_string(),
        ]);
    }
    print!("{}", table(&rows));
    Ok(())
}
