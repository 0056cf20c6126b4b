//! `segflow predict`: closed-form t_S, f_crit and L_crit (section 4.2 of the source).
//!
//! ```text
//! t_S    = 100 / ([beta + (1 - c) alpha](1 - dbar) gamma_dot)        (s)
//! f_crit = 1 / t_S                                                  (1/s, eq. 4.8)
//! L_crit = U_avg t_S  or  50 H / ([beta + (1 - c) alpha](1 - dbar))  (m, eq. 4.9)
//! ```
//!
//! `segflow predict --model MODEL.toml` asks the model of a model file (the format of
//! `segflow solve`, any effects) for its own predictions ([`continuum::predict`]):
//! `t_S = R1 / v_S` with `v_S` the model's mean sinking velocity of the small species in the
//! well-mixed state at the file's mean `c`, `f_crit = 1 / t_S`, `L_crit = U_avg t_S` (`U_avg`
//! the mean of the `[chute]` velocity, else `--u-avg`, else `gbar H / 2`), with the closed
//! forms above beside them where the model lies inside them.
//!
//! `segflow predict --tumbler --omega W --radius R [--fill F] (--diameter D --beta-m BM
//! --beta-s BS [--c-visc C] | --gamma-dot G) [--xi XI --size-ratio DBAR]`: the rotating
//! tumbler's relations (eqs. 3.1-3.6, [`tumbler`]): `Fr`, `gamma_dot_0`, `delta_0`, `f_e`,
//! and with `xi` `t_S`, `f_crit`, `f_e / f_crit`.

use super::UsageError;
use super::output::{print_json, table};
use anyhow::Context;
use clap::Args;
use continuum::theory::{ChuteTheory, TheoryError};
use serde::Serialize;
use std::path::PathBuf;

/// Arguments of `segflow predict`.
#[derive(Debug, Args)]
pub struct PredictArgs {
    /// A model file (the format of `segflow solve`): the predictions of that model, any
    /// effects, with the closed forms beside them where they apply.
    #[arg(long, conflicts_with_all = ["beta", "alpha", "c", "size_ratio", "shear_rate", "height", "tumbler"])]
    pub model: Option<PathBuf>,
    /// The rotating tumbler's relations (eqs. 3.1-3.6) instead of the chute's: needs
    /// `--omega` (or `--rpm`), `--radius`, `--diameter` and the angles `--beta-m`,
    /// `--beta-s` (or a measured `--gamma-dot`); `--xi` and `--size-ratio` add t_S, f_crit
    /// and f_e / f_crit.
    #[arg(long, conflicts_with_all = ["beta", "alpha", "c", "shear_rate", "height", "u_avg"])]
    pub tumbler: bool,
    /// Tumbler rotation rate omega (rad/s), > 0.
    #[arg(
        long,
        requires = "tumbler",
        conflicts_with = "rpm",
        allow_hyphen_values = true
    )]
    pub omega: Option<f64>,
    /// Tumbler rotation rate in revolutions per minute, > 0.
    #[arg(long, requires = "tumbler", allow_hyphen_values = true)]
    pub rpm: Option<f64>,
    /// Tumbler radius R (m), > 0.
    #[arg(long, requires = "tumbler", allow_hyphen_values = true)]
    pub radius: Option<f64>,
    /// Tumbler fill fraction (of the cross-section's area), in (0, 1); default 0.5. The
    /// layer's half-length is the half-chord `L = (R^2 - h^2)^{1/2}` of the free surface
    /// (`L = R` at 0.5, eqs. 3.1-3.5 as written).
    #[arg(long, requires = "tumbler", allow_hyphen_values = true)]
    pub fill: Option<f64>,
    /// Particle diameter d (m), > 0 (eq. 3.2).
    #[arg(long, requires = "tumbler", allow_hyphen_values = true)]
    pub diameter: Option<f64>,
    /// Dynamic angle of repose beta_m (degrees), beta_s < beta_m < 90.
    #[arg(long, requires = "tumbler", allow_hyphen_values = true)]
    pub beta_m: Option<f64>,
    /// Static angle of repose beta_s (degrees), in (-90, 90).
    #[arg(long, requires = "tumbler", allow_hyphen_values = true)]
    pub beta_s: Option<f64>,
    /// Collisional viscosity c of eq. 3.2 (dimensionless, > 0); default 1.5.
    #[arg(long, requires = "tumbler", allow_hyphen_values = true)]
    pub c_visc: Option<f64>,
    /// A measured midpoint shear rate gamma_dot_0 (1/s, > 0) instead of eq. 3.2.
    #[arg(long, requires = "tumbler", conflicts_with_all = ["beta_m", "beta_s", "c_visc"], allow_hyphen_values = true)]
    pub gamma_dot: Option<f64>,
    /// Lumped segregation velocity xi = K_T + f K_S (m/s), > 0 (a fitting parameter of the
    /// source): gives t_S, f_crit and f_e / f_crit.
    #[arg(long, requires = "tumbler", allow_hyphen_values = true)]
    pub xi: Option<f64>,
    /// Gravity g (m/s^2), > 0; default 9.81.
    #[arg(long, requires = "tumbler", allow_hyphen_values = true)]
    pub gravity: Option<f64>,
    /// Segregation strength beta = K_T R1 / D (dimensionless, finite).
    #[arg(long, allow_hyphen_values = true, required_unless_present_any = ["model", "tumbler"])]
    pub beta: Option<f64>,
    /// Asymmetric segregation strength alpha = K_S R1 / D (dimensionless, finite).
    #[arg(long, allow_hyphen_values = true)]
    pub alpha: Option<f64>,
    /// Small-species fraction c, in [0, 1].
    #[arg(long, allow_hyphen_values = true, required_unless_present_any = ["model", "tumbler"])]
    pub c: Option<f64>,
    /// Size ratio dbar = d_small / d_large, in (0, 1].
    #[arg(long, allow_hyphen_values = true, required_unless_present_any = ["model", "tumbler"])]
    pub size_ratio: Option<f64>,
    /// Shear rate gamma_dot (1/s), > 0.
    #[arg(long, allow_hyphen_values = true, required_unless_present_any = ["model", "tumbler"])]
    pub shear_rate: Option<f64>,
    /// Mean streamwise velocity U_avg (m/s), > 0: gives L_crit = U_avg t_S.
    #[arg(long, conflicts_with = "height", allow_hyphen_values = true)]
    pub u_avg: Option<f64>,
    /// Flowing-layer depth H (m), > 0: gives L_crit = 50 H / ([beta + (1-c) alpha](1-dbar)).
    #[arg(long, allow_hyphen_values = true)]
    pub height: Option<f64>,
    /// Print one JSON document instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// The predictions (JSON keys `t_S`, `f_crit`, `L_crit`).
#[derive(Debug, Serialize)]
pub struct Prediction {
    /// Segregation Peclet number [beta + (1-c) alpha](1-dbar).
    #[serde(rename = "Pe")]
    pub pe: f64,
    /// Segregation time (s).
    #[serde(rename = "t_S")]
    pub t_s: f64,
    /// Critical forcing frequency (1/s).
    pub f_crit: f64,
    /// Critical chute length (m), when --u-avg or --height is given.
    #[serde(rename = "L_crit", skip_serializing_if = "Option::is_none")]
    pub l_crit: Option<f64>,
}

fn usage(e: TheoryError) -> anyhow::Error {
    match e {
        TheoryError::OutOfRange { .. } => UsageError(format!("segflow predict: {e}")).into(),
        other => anyhow::Error::new(other).context("segflow predict"),
    }
}

/// Computes the predictions of `args`.
pub fn predict(args: &PredictArgs) -> anyhow::Result<Prediction> {
    let need = |name: &str, v: Option<f64>| {
        v.ok_or_else(|| {
            UsageError(format!(
                "segflow predict: --{name} is required without --model"
            ))
        })
    };
    let th = ChuteTheory {
        beta: need("beta", args.beta)?,
        alpha: args.alpha.unwrap_or(0.0),
        c: need("c", args.c)?,
        dbar: need("size-ratio", args.size_ratio)?,
        gamma_dot: need("shear-rate", args.shear_rate)?,
    };
    let pe = th.peclet().map_err(usage)?;
    let t_s = th.segregation_time().map_err(usage)?;
    let f_crit = th.critical_frequency().map_err(usage)?;
    let l_crit = match (args.u_avg, args.height) {
        (Some(u), _) => Some(th.critical_length_from_velocity(u).map_err(usage)?),
        (None, Some(h)) => Some(th.critical_length_from_height(h).map_err(usage)?),
        (None, None) => None,
    };
    // Inputs in range can still give a result that f64 cannot hold (beta = 1e300 makes
    // t_S round to 0, a shear rate of 1e-320 makes it infinite): refuse rather than print it.
    let representable = |name: &str, v: f64| -> anyhow::Result<()> {
        if v.is_finite() && v > 0.0 && v.is_normal() {
            Ok(())
        } else {
            Err(UsageError(format!(
                "segflow predict: {name} = {v:e} is not representable (the inputs are so extreme \
                 that it under- or overflows a 64-bit float); use inputs of physical size"
            ))
            .into())
        }
    };
    representable("Pe", pe.abs())?;
    representable("t_S", t_s)?;
    representable("f_crit", f_crit)?;
    if let Some(l) = l_crit {
        representable("L_crit", l)?;
    }
    Ok(Prediction {
        pe,
        t_s,
        f_crit,
        l_crit,
    })
}

/// The tumbler's predictions (eqs. 3.1-3.6 of the source; JSON keys as the fields).
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct TumblerPrediction {
    /// Rotation rate omega (rad/s).
    pub omega: f64,
    /// Radius R (m).
    pub radius: f64,
    /// Fill fraction of the cross-section.
    pub fill: f64,
    /// Half-length of the free surface, `L = R sin(alpha)` (m); `R` at fill 0.5.
    pub half_chord: f64,
    /// Froude number `omega^2 R / g`.
    #[serde(rename = "Fr")]
    pub froude: f64,
    /// Midpoint shear rate gamma_dot_0 (1/s): eq. 3.2, or the value given.
    pub gamma_dot_0: f64,
    /// Whether `gamma_dot_0` came from eq. 3.2 (`eq_3_2`) or was given (`given`).
    pub gamma_dot_0_from: String,
    /// Layer thickness at the midpoint `delta_0 = L (omega / gamma_dot_0)^{1/2}` (m).
    pub delta_0: f64,
    /// Mean residence time in the layer `tau = 2 pi / (omega gamma_dot_0)^{1/2}` (s).
    pub tau_mean: f64,
    /// Effective forcing frequency `f_e = 1 / tau` (1/s, eq. 3.4).
    pub f_e: f64,
    /// Segregation time `t_S = delta_0 / (xi (1 - dbar))` (s, eq. 3.1), with `--xi`.
    #[serde(rename = "t_S")]
    pub t_s: Option<f64>,
    /// `f_crit = 1 / t_S` (1/s, eq. 3.3).
    pub f_crit: Option<f64>,
    /// `f_e / f_crit` (eq. 3.5 at fill 0.5): segregation is suppressed above 1.
    pub f_e_over_f_crit: Option<f64>,
}

/// Inputs of [`tumbler`], SI units, angles in radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TumblerInputs {
    /// Rotation rate (rad/s).
    pub omega: f64,
    /// Radius (m).
    pub radius: f64,
    /// Fill fraction, in (0, 1).
    pub fill: f64,
    /// Gravity (m/s^2).
    pub gravity: f64,
    /// Either a measured shear rate, or (d, beta_m, beta_s, c) for eq. 3.2.
    pub shear: TumblerShear,
    /// Lumped segregation velocity xi (m/s) and size ratio dbar, where known.
    pub segregation: Option<(f64, f64)>,
}

/// Where the tumbler's midpoint shear rate comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TumblerShear {
    /// A measured value (1/s).
    Given(f64),
    /// Eq. 3.2 from the particle diameter (m), the dynamic and static angles (rad) and the
    /// collisional viscosity.
    Eq32 {
        /// Particle diameter (m).
        d: f64,
        /// Dynamic angle of repose (rad).
        beta_m: f64,
        /// Static angle of repose (rad).
        beta_s: f64,
        /// Collisional viscosity (about 1.5).
        c: f64,
    },
}

/// Half-angle `alpha` (rad) of the circular segment that holds the fraction `fill` of a
/// disc: `(alpha - sin(alpha) cos(alpha)) / pi = fill` (bisection to 1e-14).
pub fn segment_half_angle(fill: f64) -> f64 {
    let (mut lo, mut hi) = (0.0_f64, std::f64::consts::PI);
    for _ in 0..100 {
        let m = 0.5 * (lo + hi);
        if (m - m.sin() * m.cos()) / std::f64::consts::PI < fill {
            lo = m;
        } else {
            hi = m;
        }
    }
    0.5 * (lo + hi)
}

/// The tumbler relations of `continuum::theory` (eqs. 3.1-3.6) for `inp`; the layer's
/// length is the half-chord of the free surface. Refuses a centrifuging drum (Froude
/// number above 1) and inputs out of range.
pub fn tumbler(inp: &TumblerInputs) -> Result<TumblerPrediction, TheoryError> {
    use continuum::theory as th;
    let bad = |name: &'static str, value: f64, allowed: &'static str| TheoryError::OutOfRange {
        name,
        value,
        allowed,
    };
    if !(inp.fill.is_finite() && inp.fill > 0.0 && inp.fill < 1.0) {
        return Err(bad(
            "fill",
            inp.fill,
            "(0, 1) (fraction of the cross-section)",
        ));
    }
    if !(inp.gravity.is_finite() && inp.gravity > 0.0) {
        return Err(bad("g", inp.gravity, "> 0 (m/s^2)"));
    }
    if !(inp.omega.is_finite() && inp.omega > 0.0) {
        return Err(bad("omega", inp.omega, "> 0 (rad/s)"));
    }
    if !(inp.radius.is_finite() && inp.radius > 0.0) {
        return Err(bad("radius", inp.radius, "> 0 (m)"));
    }
    let froude = inp.omega * inp.omega * inp.radius / inp.gravity;
    if froude > 1.0 {
        return Err(bad(
            "Froude number omega^2 R / g",
            froude,
            "<= 1 (above 1 the bed centrifuges: no flowing layer)",
        ));
    }
    let (gamma, from) = match inp.shear {
        TumblerShear::Given(g) => {
            if !(g.is_finite() && g > 0.0) {
                return Err(bad("gamma_dot", g, "> 0 (1/s)"));
            }
            (g, "given")
        }
        TumblerShear::Eq32 {
            d,
            beta_m,
            beta_s,
            c,
        } => (
            th::tumbler_midpoint_shear_rate(inp.gravity, beta_m, beta_s, c, d)?,
            "eq_3_2",
        ),
    };
    let half_chord = inp.radius * segment_half_angle(inp.fill).sin();
    let delta_0 = th::tumbler_layer_thickness(inp.omega, gamma, half_chord)?;
    let f_e = th::tumbler_effective_frequency(inp.omega, gamma)?;
    let (t_s, f_crit, ratio) = match inp.segregation {
        Some((xi, dbar)) => {
            let t = th::tumbler_segregation_time(inp.omega, gamma, half_chord, xi, dbar)?;
            let f = th::tumbler_critical_frequency(inp.omega, gamma, half_chord, xi, dbar)?;
            (Some(t), Some(f), Some(f_e / f))
        }
        None => (None, None, None),
    };
    Ok(TumblerPrediction {
        omega: inp.omega,
        radius: inp.radius,
        fill: inp.fill,
        half_chord,
        froude,
        gamma_dot_0: gamma,
        gamma_dot_0_from: from.to_string(),
        delta_0,
        tau_mean: 1.0 / f_e,
        f_e,
        t_s,
        f_crit,
        f_e_over_f_crit: ratio,
    })
}

/// The tumbler inputs of the command line.
pub fn tumbler_inputs(args: &PredictArgs) -> anyhow::Result<TumblerInputs> {
    let need = |name: &str, v: Option<f64>| {
        v.ok_or_else(|| {
            anyhow::Error::from(UsageError(format!(
                "segflow predict --tumbler: --{name} is required"
            )))
        })
    };
    let omega = match (args.omega, args.rpm) {
        (Some(w), _) => w,
        (None, Some(r)) => r * 2.0 * std::f64::consts::PI / 60.0,
        (None, None) => {
            return Err(UsageError(
                "segflow predict --tumbler: --omega (rad/s) or --rpm is required".into(),
            )
            .into());
        }
    };
    let shear = match args.gamma_dot {
        Some(g) => TumblerShear::Given(g),
        None => TumblerShear::Eq32 {
            d: need("diameter (or --gamma-dot)", args.diameter)?,
            beta_m: need("beta-m (or --gamma-dot)", args.beta_m)?.to_radians(),
            beta_s: need("beta-s (or --gamma-dot)", args.beta_s)?.to_radians(),
            c: args.c_visc.unwrap_or(1.5),
        },
    };
    let segregation = match (args.xi, args.size_ratio) {
        (Some(xi), Some(d)) => Some((xi, d)),
        (None, None) => None,
        _ => {
            return Err(UsageError(
                "segflow predict --tumbler: --xi and --size-ratio go together (t_S, f_crit)".into(),
            )
            .into());
        }
    };
    Ok(TumblerInputs {
        omega,
        radius: need("radius", args.radius)?,
        fill: args.fill.unwrap_or(0.5),
        gravity: args.gravity.unwrap_or(9.81),
        shear,
        segregation,
    })
}

fn run_tumbler(args: &PredictArgs) -> anyhow::Result<()> {
    let p = tumbler(&tumbler_inputs(args)?).map_err(usage)?;
    if args.json {
        return print_json(&p);
    }
    let opt = |v: Option<f64>| v.map(num).unwrap_or_else(|| "- (needs --xi)".into());
    let rows = vec![
        vec!["quantity".to_string(), "value".into(), "unit".into()],
        vec!["Fr = omega^2 R / g".into(), num(p.froude), "-".into()],
        vec!["L (half-chord)".into(), num(p.half_chord), "m".into()],
        vec![
            format!("gamma_dot_0 ({})", p.gamma_dot_0_from),
            num(p.gamma_dot_0),
            "1/s".into(),
        ],
        vec!["delta_0".into(), num(p.delta_0), "m".into()],
        vec!["tau_mean".into(), num(p.tau_mean), "s".into()],
        vec!["f_e (eq. 3.4)".into(), num(p.f_e), "1/s".into()],
        vec!["t_S (eq. 3.1)".into(), opt(p.t_s), "s".into()],
        vec!["f_crit (eq. 3.3)".into(), opt(p.f_crit), "1/s".into()],
        vec!["f_e / f_crit".into(), opt(p.f_e_over_f_crit), "-".into()],
    ];
    print!("{}", table(&rows));
    Ok(())
}

/// The predictions of a model file's model (JSON keys `t_S`, `f_crit`, `L_crit`, `v_S`,
/// `closed_form`).
#[derive(Debug, Serialize)]
pub struct ModelFilePrediction {
    /// The model file.
    pub model: String,
    /// The model's effects (`linear` for the base model).
    pub effects: Vec<String>,
    /// The model's `k_D`.
    #[serde(rename = "k_D")]
    pub k_d: f64,
    /// Mean sinking velocity of the small species in the well-mixed state (m/s).
    #[serde(rename = "v_S")]
    pub v_s: f64,
    /// `R1 / v_S` (s); `null` when the small species does not sink.
    #[serde(rename = "t_S")]
    pub t_s: Option<f64>,
    /// `1 / t_S` (1/s).
    pub f_crit: Option<f64>,
    /// `U_avg t_S` (m).
    #[serde(rename = "L_crit")]
    pub l_crit: Option<f64>,
    /// Where `U_avg` came from: `velocity` or `height` (`gbar H / 2`).
    pub l_crit_from: &'static str,
    /// The closed forms of eqs. 4.8 and 4.9, where the model lies inside them.
    pub closed_form: Option<continuum::ClosedFormPrediction>,
}

/// The predictions of the model of a model file.
pub fn predict_model_file(
    path: &std::path::Path,
    u_avg: Option<f64>,
) -> anyhow::Result<ModelFilePrediction> {
    let r = super::solve::resolve(path)?;
    if let Some(u) = u_avg
        && !(u.is_finite() && u > 0.0)
    {
        return Err(UsageError(format!(
            "segflow predict: --u-avg = {u}: allowed finite and > 0 (m/s)"
        ))
        .into());
    }
    let u = match &r.chute {
        Some((chute, ..)) => Some(chute.u_avg()),
        None => u_avg,
    };
    let p = continuum::predict(&r.model, &r.params, &r.problem, u, &r.opts)
        .with_context(|| format!("predictions of the model of {}", path.display()))?;
    let names = r.model.effect_names();
    Ok(ModelFilePrediction {
        model: path.display().to_string(),
        effects: if names.is_empty() {
            vec!["linear".into()]
        } else {
            names
        },
        k_d: r.model.k_d(&r.params, r.problem.k_d)?,
        v_s: p.v_s,
        t_s: p.t_s,
        f_crit: p.f_crit,
        l_crit: p.l_crit,
        l_crit_from: p.l_crit_from,
        closed_form: p.closed_form,
    })
}

fn run_model_file(path: &std::path::Path, args: &PredictArgs) -> anyhow::Result<()> {
    let p = predict_model_file(path, args.u_avg)?;
    if args.json {
        return print_json(&p);
    }
    let opt = |v: Option<f64>| v.map(num).unwrap_or_else(|| "- (no net sinking)".into());
    let cf = p.closed_form.as_ref();
    let cfv = |f: fn(&continuum::ClosedFormPrediction) -> Option<f64>| match cf {
        Some(c) => opt(f(c)),
        None => "does not apply to this model".into(),
    };
    let rows = vec![
        vec![
            "quantity".to_string(),
            format!("model ({})", p.effects.join(" + ")),
            "closed form (eqs. 4.8, 4.9)".into(),
            "unit".into(),
        ],
        vec!["v_S".into(), num(p.v_s), "-".into(), "m/s".into()],
        vec!["t_S".into(), opt(p.t_s), cfv(|c| c.t_s), "s".into()],
        vec![
            "f_crit".into(),
            opt(p.f_crit),
            cfv(|c| c.f_crit),
            "1/s".into(),
        ],
        vec![
            format!("L_crit (from {})", p.l_crit_from),
            opt(p.l_crit),
            cfv(|c| c.l_crit),
            "m".into(),
        ],
    ];
    print!("{}", table(&rows));
    println!(
        "t_S = R1 / v_S, v_S the model's mean sinking velocity of the small species in the \
         well-mixed state; k_D = {}",
        p.k_d
    );
    Ok(())
}

/// Runs `segflow predict`.
pub fn run(args: PredictArgs) -> anyhow::Result<()> {
    if args.tumbler {
        return run_tumbler(&args);
    }
    if let Some(path) = &args.model {
        return run_model_file(path, &args);
    }
    let p = predict(&args)?;
    if args.json {
        return print_json(&p);
    }
    let mut rows = vec![
        vec!["quantity".to_string(), "value".into(), "unit".into()],
        vec!["Pe".into(), num(p.pe), "-".into()],
        vec!["t_S".into(), num(p.t_s), "s".into()],
        vec!["f_crit".into(), num(p.f_crit), "1/s".into()],
    ];
    if let Some(l) = p.l_crit {
        rows.push(vec!["L_crit".into(), num(l), "m".into()]);
    }
    print!("{}", table(&rows));
    Ok(())
}

/// Six decimals where that shows six significant digits or fewer zeros, else scientific
/// notation (a t_S of 1e-299 s is not `0.000000`).
fn num(v: f64) -> String {
    if v == 0.0 || (1e-3..1e6).contains(&v.abs()) {
        format!("{v:.6}")
    } else {
        format!("{v:.6e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn half_filled_segment_is_a_half_disc() {
        assert!((segment_half_angle(0.5) - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        let a = segment_half_angle(0.3);
        assert!(((a - a.sin() * a.cos()) / std::f64::consts::PI - 0.3).abs() < 1e-12);
    }

    #[test]
    fn tumbler_relations_at_half_fill_are_the_equations() {
        let inp = TumblerInputs {
            omega: 0.6283,
            radius: 0.069,
            fill: 0.5,
            gravity: 9.81,
            shear: TumblerShear::Given(20.0),
            segregation: Some((0.01, 2.0 / 3.0)),
        };
        let p = tumbler(&inp).unwrap();
        let delta = 0.069 * (0.6283_f64 / 20.0).sqrt();
        assert!((p.delta_0 - delta).abs() < 1e-12 * delta);
        let fe = (0.6283_f64 * 20.0).sqrt() / (2.0 * std::f64::consts::PI);
        assert!((p.f_e - fe).abs() < 1e-12 * fe);
        // Eq. 3.5: f_e / f_crit = omega R / (2 pi (1 - dbar) xi).
        let ratio = 0.6283 * 0.069 / (2.0 * std::f64::consts::PI * (1.0 / 3.0) * 0.01);
        assert!((p.f_e_over_f_crit.unwrap() - ratio).abs() < 1e-9 * ratio);
        // A smaller fill shortens the layer (half-chord < R).
        let q = tumbler(&TumblerInputs { fill: 0.3, ..inp }).unwrap();
        assert!(q.half_chord < 0.069 && q.delta_0 < p.delta_0);
    }

    #[test]
    fn centrifuging_and_bad_fill_are_refused() {
        let inp = TumblerInputs {
            omega: 20.0,
            radius: 0.069,
            fill: 0.5,
            gravity: 9.81,
            shear: TumblerShear::Given(20.0),
            segregation: None,
        };
        let e = tumbler(&inp).unwrap_err().to_string();
        assert!(e.contains("Froude") && e.contains("centrifuges"), "{e}");
        let e = tumbler(&TumblerInputs {
            omega: 0.6,
            fill: 1.0,
            ..inp
        })
        .unwrap_err()
        .to_string();
        assert!(e.contains("fill") && e.contains("(0, 1)"), "{e}");
    }
}
