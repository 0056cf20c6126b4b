//! `segflow solve MODEL.toml`: solve the continuum model of a model file.
//!
//! The model file (TOML, `version = 1`, unknown fields rejected):
//!
//! ```toml
//! version = 1
//! [mixture]
//! d_small = 0.002            # m, > 0
//! d_large = 0.004            # m, > 0
//! [flow]
//! height = 0.03              # m, > 0
//! bins = 20                  # equal bins tiling [0, height] (with shear_rate)
//! shear_rate = 20.0          # 1/s, uniform; or gamma_dot = [..] one value per bin
//! # temperature = [..]       # m^2/s^2 per bin (thermal_diffusion)
//! [initial]
//! c_mean = 0.5               # well mixed; or c = [..] one value per bin
//! [model]
//! effects = ["saturation"]   # library effect names ("linear" = the base) or term files
//!                            # (*.toml, from `segflow discover`; relative to this file)
//! params = { beta = 3.0 }    # every parameter of the model, by name
//! # k_d = 0.01               # k_D unless the diffusion_scale effect is on
//! [output]
//! times = [0, 60, 120, 240]  # s, ascending, >= 0 (or t_end = 240 with n_times = 13)
//! [solver]                   # optional, defaults of the library
//! cells_per_bin = 3
//! [chute]                    # optional: the steady 2D chute with mixed inflow
//! velocity = [..]            # m/s per bin (or u_base + shear: v = u_base + shear_rate * y)
//! length = 5.0               # m
//! n_x = 51                   # positions 0..length
//! fraction = 0.9             # L_crit: measure reaches this fraction of its developed value
//! ```
//!
//! Writes `c(y, t)` as CSV (`t_s,y_m,c`, bin averages; units in the column names) to `--out`
//! (default: the model file with extension `.csv`), and with a `[chute]` section the field
//! `c(x, y)` (`x_m,y_m,c`) to `--chute-out` (default `<model>.chute.csv`). Files are written
//! atomically.

use super::UsageError;
use super::output::{print_json, table};
use crate::fsutil::write_atomic;
use anyhow::Context;
use clap::Args;
use continuum::chute::{critical_length, solve_chute};
use continuum::solve_bins;
use serde::Serialize;
use std::path::{Path, PathBuf};

mod model_file;
pub use model_file::{
    ChuteSection, FlowSection, InitialSection, MixtureSection, ModelFile, ModelSection,
    OutputSection, Resolved, SolverSection, resolve,
};

/// Arguments of `segflow solve`.
#[derive(Debug, Args)]
pub struct SolveArgs {
    /// The model file (TOML).
    pub model: PathBuf,
    /// Output CSV of c(y, t) (default: the model file with extension .csv).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Output CSV of the chute field c(x, y) (default: <model>.chute.csv).
    #[arg(long)]
    pub chute_out: Option<PathBuf>,
    /// Print a JSON summary instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// The summary of a run.
#[derive(Debug, Serialize)]
pub struct SolveSummary {
    /// The c(y, t) file.
    pub output: String,
    /// Output times.
    pub n_times: usize,
    /// Bins.
    pub n_bins: usize,
    /// Accepted steps.
    pub steps: usize,
    /// Smallest cell value.
    pub min_c: f64,
    /// Largest cell value.
    pub max_c: f64,
    /// The profile left [0, 1].
    pub left_unit_interval: bool,
    /// The chute field file, if any.
    pub chute_output: Option<String>,
    /// L_crit from the model (m), if a chute was solved.
    #[serde(rename = "L_crit_model")]
    pub l_crit_model: Option<f64>,
}

fn csv_long(label: &str, xs: &[f64], ys: &[f64], c: &[Vec<f64>]) -> String {
    // Units in the column names: `t_s` [s] or `x_m` [m], `y_m` [m], `c` dimensionless.
    let mut s = format!("{label},y_m,c\n");
    for (x, row) in xs.iter().zip(c) {
        for (y, v) in ys.iter().zip(row) {
            s.push_str(&format!("{x},{y},{v:.10e}\n"));
        }
    }
    s
}

/// Refuses an output path that names the same file as `input` (the same path, or the same
/// file reached another way), so that a result is never written over its own input.
fn refuse_overwrite(input: &Path, out: &Path, option: &str, what: &str) -> anyhow::Result<()> {
    let same = input == out
        || matches!(
            (std::fs::canonicalize(input), std::fs::canonicalize(out)),
            (Ok(a), Ok(b)) if a == b
        );
    if same {
        return Err(UsageError(format!(
            "{option} {} is {what}: writing it would destroy it; give another {option} PATH \
             (the default is the model file with extension .csv, or .chute.csv)",
            out.display()
        ))
        .into());
    }
    Ok(())
}

/// Runs `segflow solve`.
pub fn run(args: SolveArgs) -> anyhow::Result<()> {
    let r = resolve(&args.model)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| args.model.with_extension("csv"));
    refuse_overwrite(&args.model, &out, "--out", "the model file")?;
    let chute_path = r.chute.as_ref().map(|_| {
        args.chute_out
            .clone()
            .unwrap_or_else(|| args.model.with_extension("chute.csv"))
    });
    if let Some(p) = &chute_path {
        refuse_overwrite(&args.model, p, "--chute-out", "the model file")?;
        refuse_overwrite(&out, p, "--chute-out", "the --out file")?;
    }
    let sol = solve_bins(&r.model, &r.params, &r.problem, &r.times, &r.opts)
        .with_context(|| format!("solving {}", args.model.display()))?;
    write_atomic(
        &out,
        csv_long("t_s", &r.times, &r.problem.flow.y, &sol.c).as_bytes(),
    )
    .with_context(|| format!("writing {}", out.display()))?;
    let mut chute_output = None;
    let mut l_crit = None;
    if let Some((chute, xs, measure, fraction)) = &r.chute {
        let cs = solve_chute(&r.model, &r.params, chute, xs, *measure, &r.opts)
            .with_context(|| format!("solving the chute of {}", args.model.display()))?;
        let lc = critical_length(&r.model, &r.params, chute, *measure, *fraction, &r.opts)
            .with_context(|| format!("L_crit of the chute of {}", args.model.display()))?;
        let path = chute_path
            .clone()
            .expect("a chute section has an output path");
        write_atomic(&path, csv_long("x_m", xs, &cs.y, &cs.c).as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
        chute_output = Some(path.display().to_string());
        l_crit = Some(lc.length);
    }
    let summary = SolveSummary {
        output: out.display().to_string(),
        n_times: r.times.len(),
        n_bins: r.problem.flow.nbins(),
        steps: sol.steps,
        min_c: sol.min_c,
        max_c: sol.max_c,
        left_unit_interval: sol.left_unit_interval,
        chute_output,
        l_crit_model: l_crit,
    };
    if args.json {
        return print_json(&summary);
    }
    let mut rows = vec![
        vec!["item".to_string(), "value".into()],
        vec!["c(y,t) written to".into(), summary.output.clone()],
        vec![
            "times x bins".into(),
            format!("{} x {}", summary.n_times, summary.n_bins),
        ],
        vec!["steps".into(), summary.steps.to_string()],
        vec![
            "min c, max c".into(),
            format!("{:.6}, {:.6}", summary.min_c, summary.max_c),
        ],
        vec![
            "left [0, 1]".into(),
            if summary.left_unit_interval {
                "YES (the model's flux does not vanish at c = 1)".into()
            } else {
                "no".into()
            },
        ],
    ];
    if let (Some(p), Some(l)) = (&summary.chute_output, summary.l_crit_model) {
        rows.push(vec!["c(x,y) written to".into(), p.clone()]);
        rows.push(vec!["L_crit (model)".into(), format!("{l:.6} m")]);
    }
    print!("{}", table(&rows));
    Ok(())
}
