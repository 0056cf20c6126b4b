//! `segflow pegs dem | compare`: the DEM case and the walk against it.

use super::{check_bin_width, usage, usage_or_failure};
use crate::cli::UsageError;
use crate::cli::output::{print_json, table};
use crate::fsutil::write_atomic;
use crate::pegs::compare::{
    ParameterInterval, WalkDemComparison, bootstrap_intervals, dem_target, walk_against_dem,
};
use crate::pegs::{CurvatureErrors, curvature_errors};
use crate::pegs::{DemPegCase, DemPegConfig, DemSummary, DemTrial};
use crate::pegs::{FitSpec, Reading, WalkEffect, WalkEffects, fit_effects_reporting};
use anyhow::Context;
use clap::Args;
use serde::Serialize;
use std::path::PathBuf;

/// The DEM device and material (defaults: the seed's typical simulation, Table 9).
#[derive(Debug, Clone, Args)]
pub struct DemDeviceArgs {
    /// Peg diameter 2 R_peg (m), in (0, spacing).
    #[arg(long, default_value_t = 1.0e-3, allow_hyphen_values = true)]
    pub peg_diameter: f64,
    /// Pegged length L along the incline (m), > 0.
    #[arg(long, default_value_t = 0.208, allow_hyphen_values = true)]
    pub length: f64,
    /// Inclination of the plane to the horizontal (degrees), in (0, 90).
    #[arg(long, default_value_t = 15.0, allow_hyphen_values = true)]
    pub angle: f64,
    /// Gravitational acceleration (m/s^2), in [1e-6, 1000].
    #[arg(long, default_value_t = 9.81, allow_hyphen_values = true)]
    pub gravity: f64,
    /// Lattice periods across the periodic box, in [1, 1000].
    #[arg(long, default_value_t = 1)]
    pub columns: usize,
    /// Young's modulus (Pa), in [1e4, 1e12].
    #[arg(long, default_value_t = 3e7, allow_hyphen_values = true)]
    pub youngs_modulus: f64,
    /// Coefficient of restitution, in (0, 1].
    #[arg(long, default_value_t = 0.5, allow_hyphen_values = true)]
    pub restitution: f64,
    /// Sliding friction coefficient, >= 0.
    #[arg(long, default_value_t = 0.5, allow_hyphen_values = true)]
    pub friction: f64,
    /// Density (kg/m^3), in [1, 1e5].
    #[arg(long, default_value_t = 1190.0, allow_hyphen_values = true)]
    pub density: f64,
    /// Give up on a trial after this many unhindered times, in [2, 1000].
    #[arg(long, default_value_t = 40.0, allow_hyphen_values = true)]
    pub max_scaled_time: f64,
}

impl DemDeviceArgs {
    fn config(&self, particle_diameter: f64, spacing: f64) -> DemPegConfig {
        let mut c = DemPegConfig::seed_simulation(particle_diameter);
        c.geometry.peg_diameter = self.peg_diameter;
        c.geometry.spacing = spacing;
        c.geometry.length = self.length;
        c.geometry.angle_deg = self.angle;
        c.geometry.gravity = self.gravity;
        c.columns = self.columns;
        c.max_scaled_time = self.max_scaled_time;
        let d = crate::pegs::default_material();
        c.material = dem::Material::new(self.youngs_modulus, d.poisson_ratio, self.density)
            .with_friction(self.friction)
            .with_restitution(self.restitution);
        c
    }
}

/// Arguments of `segflow pegs dem`.
#[derive(Debug, Args)]
pub struct DemArgs {
    /// Particle diameter 2 R_p (m), in (0, spacing - peg diameter).
    #[arg(long, default_value_t = 4.0e-3, allow_hyphen_values = true)]
    pub particle_diameter: f64,
    /// Centre-to-centre peg spacing 2S (m).
    #[arg(long, default_value_t = 10.4e-3, allow_hyphen_values = true)]
    pub spacing: f64,
    /// Device and material.
    #[command(flatten)]
    pub device: DemDeviceArgs,
    /// Number of single-particle trials, in [1, 1000000].
    #[arg(long, default_value_t = 1000)]
    pub trials: usize,
    /// Seed of the release positions.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Bin width of the scaled exit-time histogram, > 0.
    #[arg(long, default_value_t = 0.25, allow_hyphen_values = true)]
    pub bin_width: f64,
    /// Also write the summary and every trial as JSON to this file (atomically).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print one JSON document instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `segflow pegs compare`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// Particle diameter 2 R_p (m).
    #[arg(long, default_value_t = 4.0e-3, allow_hyphen_values = true)]
    pub particle_diameter: f64,
    /// Peg spacings 2S (m), comma-separated (default: Fig. 57's 10.4, 15.6, 20.8 mm, d_eff
    /// 0.43, 0.27, 0.20 with 1 mm pegs and 4 mm particles).
    #[arg(long, value_delimiter = ',', default_values_t = [10.4e-3, 15.6e-3, 20.8e-3])]
    pub spacings: Vec<f64>,
    /// Device and material.
    #[command(flatten)]
    pub device: DemDeviceArgs,
    /// DEM trials per spacing, in [1, 1000000].
    #[arg(long, default_value_t = 1000)]
    pub trials: usize,
    /// Walk trials per spacing and evaluation, in [1, 100000000].
    #[arg(long, default_value_t = 20_000)]
    pub walk_trials: usize,
    /// Walk effects to fit, comma-separated (speed_carryover, rolling_acceleration,
    /// lateral_spread, transverse_jitter).
    #[arg(
        long,
        value_delimiter = ',',
        default_values_t = ["speed_carryover".to_string(), "rolling_acceleration".to_string(), "lateral_spread".to_string(), "transverse_jitter".to_string()]
    )]
    pub fit: Vec<String>,
    /// Largest number of objective evaluations of the fit, in [10, 100000]. The DEM
    /// objective has more than one basin: with 240-600 evaluations the three-effect fit of
    /// docs/validation.md ends in the shallower one, with 1,500 in the deeper one.
    #[arg(long, default_value_t = 1500)]
    pub max_evaluations: usize,
    /// Bootstrap resamples for the parameter intervals (0: none), in {0} or [2, 10000]; at
    /// least 20 for a 2.5-97.5% range that means something.
    #[arg(long, default_value_t = 20)]
    pub bootstrap: usize,
    /// Finite-difference step of the curvature (Hessian) standard errors, as a fraction of
    /// each parameter's range, in (0, 0.25].
    #[arg(long, default_value_t = 0.02, allow_hyphen_values = true)]
    pub curvature_step: f64,
    /// Seed of DEM releases, walk streams and bootstrap.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Also write the report (with every DEM trial) as JSON to this file (atomically).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Take the DEM trials from a report written by an earlier `--out` (same spacings)
    /// instead of running the DEM again.
    #[arg(long)]
    pub dem_results: Option<PathBuf>,
    /// Print one JSON document instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// The part of a saved `compare` report that `--dem-results` reads.
#[derive(Debug, serde::Deserialize)]
struct SavedCompare {
    rows: Vec<SavedRow>,
}

/// One saved spacing.
#[derive(Debug, serde::Deserialize)]
struct SavedRow {
    spacing: f64,
    trials: Vec<DemTrial>,
}

fn load_dem_results(
    path: &std::path::Path,
    spacings: &[f64],
) -> anyhow::Result<Vec<Vec<DemTrial>>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let saved: SavedCompare = serde_json::from_str(&text).with_context(|| {
        format!(
            "parsing {} (a `segflow pegs compare --out` report)",
            path.display()
        )
    })?;
    spacings
        .iter()
        .map(|&s| {
            saved
                .rows
                .iter()
                .find(|r| (r.spacing - s).abs() <= 1e-12 * s.abs().max(1.0))
                .map(|r| r.trials.clone())
                .ok_or_else(|| {
                    UsageError(format!(
                        "invalid --dem-results: {} holds no spacing {s} m",
                        path.display()
                    ))
                    .into()
                })
        })
        .collect()
}

fn check_dem_material(d: &DemDeviceArgs) -> anyhow::Result<()> {
    let bad = |flag: &str, v: f64, allowed: &str| -> anyhow::Result<()> {
        Err(UsageError(format!(
            "invalid --{flag}: {v} is out of range: allowed {allowed}"
        ))
        .into())
    };
    if !(d.restitution > 0.0 && d.restitution <= 1.0) {
        return bad("restitution", d.restitution, "(0, 1]");
    }
    if !(d.friction.is_finite() && d.friction >= 0.0) {
        return bad("friction", d.friction, "[0, inf)");
    }
    Ok(())
}

pub(super) fn run_dem(a: DemArgs) -> anyhow::Result<()> {
    check_bin_width(a.bin_width)?;
    check_dem_material(&a.device)?;
    let case = DemPegCase::new(a.device.config(a.particle_diameter, a.spacing)).map_err(usage)?;
    let trials = case.run(a.trials, a.seed).map_err(usage_or_failure)?;
    let report = crate::systems::pegs::analyse::report(&case, trials, a.seed, a.bin_width, 20_000)?;
    if let Some(path) = &a.out {
        let text = serde_json::to_string_pretty(&report)?;
        write_atomic(path, text.as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
    }
    if a.json {
        return print_json(&report);
    }
    print!("{}", crate::systems::pegs::analyse::report_text(&report));
    Ok(())
}

/// One spacing of `segflow pegs compare`.
#[derive(Debug, Serialize)]
struct CompareRow {
    spacing: f64,
    d_eff: f64,
    dem: DemSummary,
    before: WalkDemComparison,
    after: WalkDemComparison,
    trials: Vec<DemTrial>,
}

/// JSON document of `segflow pegs compare`.
#[derive(Debug, Serialize)]
struct CompareReport {
    particle_diameter: f64,
    rows: Vec<CompareRow>,
    fit: crate::pegs::EffectFit,
    intervals: Vec<ParameterInterval>,
    curvature: CurvatureErrors,
}

fn parse_effect(name: &str) -> anyhow::Result<WalkEffect> {
    WalkEffect::ALL
        .into_iter()
        .find(|e| e.name() == name.trim())
        .ok_or_else(|| {
            let names: Vec<_> = WalkEffect::ALL.iter().map(|e| e.name()).collect();
            UsageError(format!(
                "invalid --fit: unknown effect `{name}`: allowed {}",
                names.join(", ")
            ))
            .into()
        })
}

pub(super) fn run_compare(a: CompareArgs) -> anyhow::Result<()> {
    check_dem_material(&a.device)?;
    if !(10..=100_000).contains(&a.max_evaluations) {
        return Err(UsageError(format!(
            "invalid --max-evaluations: {} is out of range: allowed [10, 100000]",
            a.max_evaluations
        ))
        .into());
    }
    if a.bootstrap == 1 || a.bootstrap > 10_000 {
        return Err(UsageError(format!(
            "invalid --bootstrap: {} is out of range: allowed 0 or [2, 10000]",
            a.bootstrap
        ))
        .into());
    }
    if a.spacings.is_empty() {
        return Err(UsageError("invalid --spacings: give at least one spacing".into()).into());
    }
    if !(a.curvature_step > 0.0 && a.curvature_step <= 0.25) {
        return Err(UsageError(format!(
            "invalid --curvature-step: {} is out of range: allowed (0, 0.25]",
            a.curvature_step
        ))
        .into());
    }
    let free = a
        .fit
        .iter()
        .map(|n| parse_effect(n))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let mut cases = Vec::new();
    for &s in &a.spacings {
        let case = DemPegCase::new(a.device.config(a.particle_diameter, s)).map_err(usage)?;
        cases.push(case);
    }
    let mut dem = Vec::new();
    if let Some(path) = &a.dem_results {
        dem = load_dem_results(path, &a.spacings)?;
    }
    for case in cases.iter().skip(dem.len()) {
        let trials = case.run(a.trials, a.seed).map_err(usage_or_failure)?;
        eprintln!(
            "DEM 2S = {:.2} mm (d_eff {:.3}): {} trials done",
            case.config.geometry.spacing * 1e3,
            case.lattice.d_eff(),
            trials.len()
        );
        dem.push(trials);
    }
    let targets = cases
        .iter()
        .zip(&dem)
        .map(|(c, t)| dem_target(c, t))
        .collect::<Result<Vec<_>, _>>()?;
    let spec = FitSpec {
        free,
        fixed: WalkEffects::none(),
        reading: Reading::default(),
        trials: a.walk_trials,
        seed: a.seed,
        max_evaluations: a.max_evaluations,
    };
    // a plain line every 5 % of the evaluation budget when stderr is not a terminal
    let bar = std::sync::Mutex::new(crate::framework::progress::Progress::new(
        !a.json,
        spec.max_evaluations as u64,
        "pegs compare: fit of the walk effects",
    ));
    let tick = || {
        if let Ok(mut b) = bar.lock() {
            b.inc(1, || "of the evaluation budget".into());
        }
    };
    let fit = fit_effects_reporting(&targets, &spec, Some(&tick)).map_err(usage)?;
    if let Ok(b) = bar.lock() {
        b.finish();
    }
    let curvature = curvature_errors(&targets, &spec, &fit, a.curvature_step)?;
    let intervals = if a.bootstrap >= 2 {
        bootstrap_intervals(&targets, &spec, &fit, a.bootstrap, a.seed)?
    } else {
        Vec::new()
    };
    let mut rows = Vec::new();
    for ((case, trials), &s) in cases.iter().zip(dem).zip(&a.spacings) {
        let before = walk_against_dem(
            case,
            &trials,
            spec.reading,
            WalkEffects::none(),
            a.walk_trials,
            a.seed,
        )?;
        let after = walk_against_dem(
            case,
            &trials,
            spec.reading,
            fit.effects,
            a.walk_trials,
            a.seed,
        )?;
        rows.push(CompareRow {
            spacing: s,
            d_eff: case.lattice.d_eff(),
            dem: DemSummary::new(case, &trials, a.seed, 0.25)?,
            before,
            after,
            trials,
        });
    }
    let report = CompareReport {
        particle_diameter: a.particle_diameter,
        rows,
        fit,
        intervals,
        curvature,
    };
    if let Some(path) = &a.out {
        let text = serde_json::to_string_pretty(&report)?;
        write_atomic(path, text.as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
    }
    if a.json {
        return print_json(&report);
    }
    let mut t = vec![vec![
        "2S (mm)".into(),
        "d_eff".into(),
        "DEM mean t/t_u".into(),
        "DEM mode".into(),
        "DEM collisions".into(),
        "walk mean t/t_u".into(),
        "K-S D before (p)".into(),
        "fitted walk mean".into(),
        "K-S D after (p)".into(),
    ]];
    for r in &report.rows {
        t.push(vec![
            format!("{:.2}", r.spacing * 1e3),
            format!("{:.3}", r.d_eff),
            format!("{:.3}", r.dem.mean_scaled_exit_time),
            format!("{:.2}", r.dem.most_probable_scaled_exit_time),
            format!("{:.2}", r.dem.mean_collisions),
            format!("{:.3}", r.before.walk_mean_scaled_exit_time),
            format!("{:.3} ({:.1e})", r.before.ks.statistic, r.before.ks.p_value),
            format!("{:.3}", r.after.walk_mean_scaled_exit_time),
            format!("{:.3} ({:.1e})", r.after.ks.statistic, r.after.ks.p_value),
        ]);
    }
    print!("{}", table(&t));
    println!(
        "\nfit: objective {:.2} -> {:.2} in {} evaluations",
        report.fit.start_objective, report.fit.objective, report.fit.evaluations
    );
    if let Some(n) = report.intervals.first().map(|i| i.resamples) {
        println!(
            "bootstrap: {n} resamples of the DEM samples, 2.5-97.5% range{}",
            if n < 20 {
                " (fewer than 20 resamples: indicative only)"
            } else {
                ""
            }
        );
    }
    let c = &report.curvature;
    for (k, (e, v)) in report.fit.parameters.iter().enumerate() {
        let iv = report.intervals.iter().find(|i| i.effect == *e);
        let se = match c.standard_errors.get(k).copied().flatten() {
            Some(se) => format!("curvature se {se:.3}"),
            None => "curvature se -".into(),
        };
        match iv {
            Some(i) => println!(
                "  {} = {v:.3}  (bootstrap [{:.3}, {:.3}], sd {:.3}; {se})",
                e.name(),
                i.lower,
                i.upper,
                i.std
            ),
            None => println!("  {} = {v:.3}  ({se})", e.name()),
        }
    }
    if let Some(note) = &c.note {
        println!("  curvature: {note}");
    }
    Ok(())
}
