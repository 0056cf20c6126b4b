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
use continuum::chute::{ChuteProblem, critical_length, solve_chute};
use continuum::{
    FlowProfile, FluxScheme, Mixture, Model, Problem, SegregationMeasure, SolverOptions,
    TimeScheme, solve_bins,
};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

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

/// The model file, as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelFile {
    /// Format version (1).
    pub version: u32,
    /// The mixture.
    pub mixture: MixtureSection,
    /// The flow profile.
    pub flow: FlowSection,
    /// The initial profile.
    pub initial: InitialSection,
    /// Effects and parameters.
    pub model: ModelSection,
    /// Output times.
    pub output: OutputSection,
    /// Solver options.
    #[serde(default)]
    pub solver: SolverSection,
    /// The optional steady chute.
    pub chute: Option<ChuteSection>,
}

/// `[mixture]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MixtureSection {
    /// Small diameter (m).
    pub d_small: f64,
    /// Large diameter (m).
    pub d_large: f64,
}

/// `[flow]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FlowSection {
    /// Layer depth (m).
    pub height: f64,
    /// Number of bins (with `shear_rate`).
    pub bins: Option<usize>,
    /// Uniform shear rate (1/s).
    pub shear_rate: Option<f64>,
    /// Shear rate per bin (1/s).
    pub gamma_dot: Option<Vec<f64>>,
    /// Granular temperature per bin (m^2/s^2).
    pub temperature: Option<Vec<f64>>,
}

/// `[initial]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialSection {
    /// Well-mixed value.
    pub c_mean: Option<f64>,
    /// Bin averages.
    pub c: Option<Vec<f64>>,
}

/// `[model]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelSection {
    /// Library effect names.
    #[serde(default)]
    pub effects: Vec<String>,
    /// Parameter values by name.
    pub params: BTreeMap<String, f64>,
    /// `k_D` (default 0.01).
    pub k_d: Option<f64>,
}

/// `[output]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSection {
    /// Output times (s).
    pub times: Option<Vec<f64>>,
    /// Last output time (s), with `n_times`.
    pub t_end: Option<f64>,
    /// Number of equally spaced output times from 0 to `t_end`.
    pub n_times: Option<usize>,
}

/// `[solver]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverSection {
    /// Cells per bin.
    pub cells_per_bin: Option<usize>,
    /// Relative tolerance.
    pub rtol: Option<f64>,
    /// Absolute tolerance.
    pub atol: Option<f64>,
    /// Flux scheme.
    pub scheme: Option<FluxScheme>,
    /// Time scheme.
    pub time_scheme: Option<TimeScheme>,
    /// Richardson extrapolation in the cell size.
    pub extrapolate: Option<bool>,
}

/// `[chute]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChuteSection {
    /// Streamwise velocity per bin (m/s).
    pub velocity: Option<Vec<f64>>,
    /// Velocity at the base (m/s), with `shear_rate`.
    pub u_base: Option<f64>,
    /// Shear rate of a linear velocity profile (1/s).
    pub shear_rate: Option<f64>,
    /// Chute length (m).
    pub length: f64,
    /// Number of output positions from 0 to `length`.
    #[serde(default = "default_n_x")]
    pub n_x: usize,
    /// The measure for L_crit.
    #[serde(default)]
    pub measure: SegregationMeasure,
    /// The fraction of the developed measure that defines L_crit.
    #[serde(default = "default_fraction")]
    pub fraction: f64,
}

fn default_n_x() -> usize {
    51
}

fn default_fraction() -> f64 {
    0.9
}

/// The line (1-based) of `key` in `[table]` of the TOML text, for error messages.
fn locate(text: &str, table: &str, key: &str) -> Option<usize> {
    let mut current = String::new();
    for (i, line) in text.lines().enumerate() {
        let t = line.trim();
        if t.starts_with('[') {
            current = t.trim_matches(|c| c == '[' || c == ']').trim().to_string();
            continue;
        }
        if current == table && t.split('=').next().is_some_and(|k| k.trim() == key) {
            return Some(i + 1);
        }
    }
    None
}

/// A validated-input error naming the file, line, field and allowed range.
struct Located<'a> {
    path: &'a Path,
    text: &'a str,
}

impl Located<'_> {
    fn err(
        &self,
        table: &str,
        key: &str,
        value: impl std::fmt::Display,
        allowed: &str,
    ) -> anyhow::Error {
        let line = locate(self.text, table, key)
            .map(|l| format!(", line {l}"))
            .unwrap_or_default();
        UsageError(format!(
            "{}{line}: [{table}] {key} = {value}: allowed {allowed}",
            self.path.display()
        ))
        .into()
    }
}

/// The resolved run: library inputs from the model file.
pub struct Resolved {
    /// The model.
    pub model: Model,
    /// Parameters in the model's order.
    pub params: Vec<f64>,
    /// The 1D problem.
    pub problem: Problem,
    /// Output times (s).
    pub times: Vec<f64>,
    /// Solver options.
    pub opts: SolverOptions,
    /// The chute, if any, with output positions, measure and fraction.
    pub chute: Option<(ChuteProblem, Vec<f64>, SegregationMeasure, f64)>,
}

/// Reads and validates a model file.
pub fn resolve(path: &Path) -> anyhow::Result<Resolved> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading model file {}", path.display()))?;
    let file: ModelFile =
        toml::from_str(&text).map_err(|e| UsageError(format!("{}: {e}", path.display())))?;
    let at = Located { path, text: &text };
    if file.version != 1 {
        return Err(at.err("", "version", file.version, "1"));
    }
    let mixture = Mixture {
        d_small: file.mixture.d_small,
        d_large: file.mixture.d_large,
    };
    for (k, v) in [("d_small", mixture.d_small), ("d_large", mixture.d_large)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(at.err("mixture", k, v, "finite and > 0 (m)"));
        }
    }
    let f = &file.flow;
    if !(f.height.is_finite() && f.height > 0.0) {
        return Err(at.err("flow", "height", f.height, "finite and > 0 (m)"));
    }
    let mut flow = match (&f.gamma_dot, f.shear_rate, f.bins) {
        (Some(g), None, _) => {
            if g.is_empty() {
                return Err(at.err("flow", "gamma_dot", "[]", "one value per bin (>= 1 bin)"));
            }
            if let Some(b) = f.bins
                && b != g.len()
            {
                return Err(at.err(
                    "flow",
                    "bins",
                    b,
                    &format!("{} (the length of gamma_dot)", g.len()),
                ));
            }
            let mut p = FlowProfile::uniform(f.height, g.len(), 1.0);
            p.gamma_dot.clone_from(g);
            p
        }
        (None, Some(s), Some(b)) => {
            if b == 0 || b > 100_000 {
                return Err(at.err("flow", "bins", b, "1..=100000"));
            }
            FlowProfile::uniform(f.height, b, s)
        }
        _ => {
            return Err(at.err(
                "flow",
                "shear_rate",
                "(missing or conflicting)",
                "either shear_rate with bins, or gamma_dot (one value per bin)",
            ));
        }
    };
    for (j, &g) in flow.gamma_dot.iter().enumerate() {
        if !(g.is_finite() && g > 0.0) {
            let key = if f.gamma_dot.is_some() {
                "gamma_dot"
            } else {
                "shear_rate"
            };
            return Err(at.err(
                "flow",
                key,
                format!("{g} (bin {j})"),
                "finite and > 0 (1/s)",
            ));
        }
    }
    let nb = flow.nbins();
    if let Some(t) = &f.temperature {
        if t.len() != nb {
            return Err(at.err(
                "flow",
                "temperature",
                format!("{} values", t.len()),
                &format!("{nb} values (one per bin)"),
            ));
        }
        if let Some((j, v)) = t
            .iter()
            .enumerate()
            .find(|(_, v)| !(v.is_finite() && **v > 0.0))
        {
            return Err(at.err(
                "flow",
                "temperature",
                format!("{v} (bin {j})"),
                "finite and > 0 (m^2/s^2)",
            ));
        }
        flow.temperature = Some(t.clone());
    }
    let c_initial = match (&file.initial.c, file.initial.c_mean) {
        (Some(c), None) => {
            if c.len() != nb {
                return Err(at.err(
                    "initial",
                    "c",
                    format!("{} values", c.len()),
                    &format!("{nb} values (one per bin)"),
                ));
            }
            if let Some((j, v)) = c.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(at.err("initial", "c", format!("{v} (bin {j})"), "finite"));
            }
            c.clone()
        }
        (None, Some(m)) => {
            if !(m.is_finite() && (0.0..=1.0).contains(&m)) {
                return Err(at.err("initial", "c_mean", m, "[0, 1]"));
            }
            vec![m; nb]
        }
        _ => {
            return Err(at.err(
                "initial",
                "c_mean",
                "(missing or conflicting)",
                "either c_mean or c (one value per bin)",
            ));
        }
    };
    let names: Vec<&str> = file.model.effects.iter().map(String::as_str).collect();
    let model = super::discover::model_with_term_files(
        &file.model.effects,
        &fitting::Library::standard(),
        path.parent(),
    )
    .map_err(|e| at.err("model", "effects", format!("{names:?}"), &e))?;
    let specs = model.param_specs();
    let mut params = Vec::with_capacity(specs.len());
    for s in &specs {
        let v = *file.model.params.get(&s.name).ok_or_else(|| {
            at.err(
                "model",
                "params",
                format!("(no {})", s.name),
                &format!(
                    "a value for every parameter: {}",
                    specs
                        .iter()
                        .map(|s| s.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            )
        })?;
        if !s.admits(v) {
            return Err(at.err(
                "model",
                "params",
                format!("{{ {} = {v} }}", s.name),
                &format!("[{}, {}] ({})", s.lower, s.upper, s.description),
            ));
        }
        params.push(v);
    }
    if let Some(extra) = file
        .model
        .params
        .keys()
        .find(|k| !specs.iter().any(|s| &s.name == *k))
    {
        return Err(at.err(
            "model",
            "params",
            extra,
            &format!(
                "only the model's parameters: {}",
                specs
                    .iter()
                    .map(|s| s.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        ));
    }
    let mut problem = Problem::new(mixture, flow, c_initial);
    if let Some(k) = file.model.k_d {
        if !(k.is_finite() && k > 0.0) {
            return Err(at.err("model", "k_d", k, "finite and > 0"));
        }
        problem.k_d = k;
    }
    if model.needs_temperature() && problem.flow.temperature.is_none() {
        return Err(at.err(
            "flow",
            "temperature",
            "(missing)",
            "one value per bin: the model has thermal_diffusion",
        ));
    }
    let o = &file.output;
    let times = match (&o.times, o.t_end, o.n_times) {
        (Some(t), None, None) => {
            let mut prev = 0.0;
            for &v in t {
                if !(v.is_finite() && v >= prev) {
                    return Err(at.err("output", "times", v, "finite, >= 0, ascending (s)"));
                }
                prev = v;
            }
            t.clone()
        }
        (None, Some(te), Some(n)) => {
            if !(te.is_finite() && te > 0.0) {
                return Err(at.err("output", "t_end", te, "finite and > 0 (s)"));
            }
            if !(2..=100_000).contains(&n) {
                return Err(at.err("output", "n_times", n, "2..=100000"));
            }
            (0..n).map(|i| te * i as f64 / (n - 1) as f64).collect()
        }
        _ => {
            return Err(at.err(
                "output",
                "times",
                "(missing or conflicting)",
                "either times, or t_end with n_times",
            ));
        }
    };
    let d = SolverOptions::default();
    let s = &file.solver;
    let opts = SolverOptions {
        cells_per_bin: s.cells_per_bin.unwrap_or(d.cells_per_bin),
        rtol: s.rtol.unwrap_or(d.rtol),
        atol: s.atol.unwrap_or(d.atol),
        scheme: s.scheme.unwrap_or(d.scheme),
        time_scheme: s.time_scheme.unwrap_or(d.time_scheme),
        extrapolate: s.extrapolate.unwrap_or(d.extrapolate),
        ..d
    };
    if !(1..=1000).contains(&opts.cells_per_bin) {
        return Err(at.err("solver", "cells_per_bin", opts.cells_per_bin, "1..=1000"));
    }
    for (k, v) in [("rtol", opts.rtol), ("atol", opts.atol)] {
        if !(v.is_finite() && v > 0.0 && v < 1.0) {
            return Err(at.err("solver", k, v, "(0, 1)"));
        }
    }
    let chute = match &file.chute {
        None => None,
        Some(c) => {
            let velocity = match (&c.velocity, c.u_base, c.shear_rate) {
                (Some(v), None, None) => {
                    if v.len() != nb {
                        return Err(at.err(
                            "chute",
                            "velocity",
                            format!("{} values", v.len()),
                            &format!("{nb} values (one per bin)"),
                        ));
                    }
                    v.clone()
                }
                (None, Some(u0), Some(g)) => problem.flow.y.iter().map(|y| u0 + g * y).collect(),
                _ => {
                    return Err(at.err(
                        "chute",
                        "velocity",
                        "(missing or conflicting)",
                        "either velocity (one value per bin) or u_base with shear_rate",
                    ));
                }
            };
            if let Some((j, v)) = velocity
                .iter()
                .enumerate()
                .find(|(_, v)| !(v.is_finite() && **v > 0.0))
            {
                return Err(at.err(
                    "chute",
                    "velocity",
                    format!("{v} (bin {j})"),
                    "finite and > 0 (m/s) in every bin",
                ));
            }
            if !(c.length.is_finite() && c.length > 0.0) {
                return Err(at.err("chute", "length", c.length, "finite and > 0 (m)"));
            }
            if !(2..=100_000).contains(&c.n_x) {
                return Err(at.err("chute", "n_x", c.n_x, "2..=100000"));
            }
            if !(c.fraction > 0.0 && c.fraction < 1.0) {
                return Err(at.err("chute", "fraction", c.fraction, "(0, 1)"));
            }
            let xs = (0..c.n_x)
                .map(|i| c.length * i as f64 / (c.n_x - 1) as f64)
                .collect();
            Some((
                ChuteProblem {
                    section: problem.clone(),
                    velocity,
                },
                xs,
                c.measure,
                c.fraction,
            ))
        }
    };
    Ok(Resolved {
        model,
        params,
        problem,
        times,
        opts,
        chute,
    })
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
