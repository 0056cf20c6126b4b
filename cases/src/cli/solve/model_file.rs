//! The model file of `segflow solve`: its sections (TOML, `version = 1`, unknown fields
//! rejected) and their resolution into the continuum crate's problem, with the line of the
//! offending field in every error.

use crate::cli::UsageError;
use anyhow::Context;
use continuum::chute::ChuteProblem;
use continuum::{
    FlowProfile, FluxScheme, Mixture, Model, Problem, SegregationMeasure, SolverOptions, TimeScheme,
};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;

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
    let model = crate::cli::discover::model_with_term_files(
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
