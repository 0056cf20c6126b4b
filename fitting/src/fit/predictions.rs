//! The predictions of a fitted model, `t_S`, `f_crit` and `L_crit`, with the source's closed
//! forms beside them and uncertainties propagated from the fit's covariance (the rules are
//! in the module doc of [`super`]).

use crate::data::{Dataset, Profiles};
use crate::engine::RawFit;
use crate::problem::{ContinuumForward, Forward};
use continuum::Model;
use serde::Serialize;

/// A closed-form prediction with its propagated uncertainty.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Prediction {
    /// Value; `None` where undefined (no net segregation, `[beta + (1-c) alpha] <= 0`, or a
    /// non-positive mean velocity for `L_crit`).
    pub value: Option<f64>,
    /// Delta-method standard error.
    pub std_err: Option<f64>,
    /// 95 % interval.
    pub ci95: Option<[f64; 2]>,
}

/// `t_S`, `f_crit` and `L_crit` of the fitted model, with the closed forms beside them.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[allow(non_snake_case)]
pub struct Predictions {
    /// Segregation time `R1 / v_S` of the fitted model (s).
    pub t_S: Prediction,
    /// Critical forcing frequency `1 / t_S` [1/s].
    pub f_crit: Prediction,
    /// Critical chute length `U_avg t_S` (m).
    pub L_crit: Prediction,
    /// How `L_crit` was obtained: `vx` (mean of the dataset's velocity) or `height`.
    pub l_crit_from: String,
    /// The source's closed forms (eqs. 4.8, 4.9) with the fitted parameters, when every
    /// effect of the model lies inside them; `None` otherwise.
    pub closed_form: Option<ClosedFormPredictions>,
}

/// The closed forms of eqs. 4.8 and 4.9 with the fitted parameters and propagated intervals.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[allow(non_snake_case)]
pub struct ClosedFormPredictions {
    /// `t_S = 1 / (k_D [beta + (1 - c) alpha](1 - dbar) gbar)` (s).
    pub t_S: Prediction,
    /// `f_crit = 1 / t_S` [1/s].
    pub f_crit: Prediction,
    /// `L_crit` of eq. 4.9 (m).
    pub L_crit: Prediction,
}

/// The problem predictions are asked on: the forward model's mixture, time-mean flow and
/// `k_D`, well mixed at the dataset's `c_mean`; and `U_avg` from `vx` where measured.
fn prediction_problem(
    dataset: &Dataset,
    profiles: &Profiles,
    forward: &ContinuumForward,
) -> (continuum::Problem, Option<f64>) {
    let mut problem = continuum::Problem::well_mixed(
        forward.problem.mixture,
        forward.problem.flow.clone(),
        dataset.c_mean,
    );
    problem.k_d = forward.problem.k_d;
    let u_avg = profiles
        .vx
        .as_ref()
        .map(|vx| vx.iter().sum::<f64>() / vx.len() as f64);
    (problem, u_avg)
}

/// Delta-method predictions of `eval` (three positive quantities of the natural parameter
/// values) at the fit, with the covariance of the free parameters.
fn propagate(
    specs: &[crate::problem::ParamInfo],
    raw: &RawFit,
    t: f64,
    eval: impl Fn(&[f64]) -> [Option<f64>; 3],
) -> [Prediction; 3] {
    let k = raw.params.len();
    let base = eval(&raw.params);
    // Gradients of ln(prediction) in optimiser coordinates, by central differences.
    let mut grads = vec![vec![0.0; k]; 3];
    let mut ok = [true; 3];
    for j in 0..k {
        if raw.at_bound[j].is_some() || raw.cov_u[j][j] <= 0.0 {
            continue;
        }
        let h = 1e-6 * raw.u[j].abs().max(1.0);
        let at = |d: f64| {
            let mut u = raw.u.clone();
            u[j] += d;
            let p: Vec<f64> = specs
                .iter()
                .zip(&u)
                .map(|(s, &x)| s.to_natural(x))
                .collect();
            eval(&p)
        };
        let (plus, minus) = (at(h), at(-h));
        for q in 0..3 {
            match (plus[q], minus[q]) {
                (Some(a), Some(b)) => grads[q][j] = (a.ln() - b.ln()) / (2.0 * h),
                _ => ok[q] = false,
            }
        }
    }
    let none = || Prediction {
        value: None,
        std_err: None,
        ci95: None,
    };
    let make = |q: usize| -> Prediction {
        let Some(v) = base[q] else {
            return none();
        };
        // A value whose neighbourhood cannot be evaluated (an interval reaching where the
        // prediction has no value, such as beta = 0) or that rests on an undetermined
        // parameter is not a prediction of these data: none is given.
        if !ok[q] || raw.undetermined.iter().any(|&u| u) {
            return none();
        }
        let g = &grads[q];
        let var: f64 = (0..k)
            .map(|i| (0..k).map(|j| g[i] * raw.cov_u[i][j] * g[j]).sum::<f64>())
            .sum();
        let sd = var.max(0.0).sqrt();
        let defined = var.is_finite();
        Prediction {
            value: Some(v),
            std_err: defined.then_some(v * sd),
            ci95: defined.then(|| [v * (-t * sd).exp(), v * (t * sd).exp()]),
        }
    };
    [make(0), make(1), make(2)]
}

/// The fitted model's `t_S`, `f_crit` and `L_crit` with the closed forms where they apply
/// (see the parent module's doc), uncertainties by the delta method.
pub(super) fn predictions(
    dataset: &Dataset,
    profiles: &Profiles,
    model: &Model,
    forward: &ContinuumForward,
    raw: &RawFit,
    t: f64,
) -> Predictions {
    let specs = forward.params();
    let (problem, u_avg) = prediction_problem(dataset, profiles, forward);
    let n_model = model.param_specs().len();
    let own = |p: &[f64]| -> [Option<f64>; 3] {
        match continuum::predict(model, &p[..n_model], &problem, u_avg, &forward.options) {
            Ok(pr) => [pr.t_s, pr.f_crit, pr.l_crit],
            Err(_) => [None, None, None],
        }
    };
    let [t_s, f_crit, l_crit] = propagate(specs, raw, t, own);
    let inside = matches!(
        model.closed_form(&raw.params[..n_model], problem.k_d),
        Ok(Some(_))
    );
    let closed_form = inside.then(|| {
        let cf = |p: &[f64]| -> [Option<f64>; 3] {
            match model.closed_form(&p[..n_model], problem.k_d) {
                Ok(Some(params)) => {
                    let c = continuum::predict::closed_form_prediction(
                        params,
                        dataset.c_mean,
                        &problem,
                        u_avg,
                    );
                    [c.t_s, c.f_crit, c.l_crit]
                }
                _ => [None, None, None],
            }
        };
        let [t_s, f_crit, l_crit] = propagate(specs, raw, t, cf);
        ClosedFormPredictions {
            t_S: t_s,
            f_crit,
            L_crit: l_crit,
        }
    });
    Predictions {
        t_S: t_s,
        f_crit,
        L_crit: l_crit,
        l_crit_from: if profiles.vx.is_some() {
            "vx"
        } else {
            "height"
        }
        .to_string(),
        closed_form,
    }
}
