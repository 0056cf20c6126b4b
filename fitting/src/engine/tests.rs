//! Tests of the multi-start engine: the stages, the statistical stop, the covariance.

use super::*;
use crate::problem::ParamInfo;

/// c(t) = a (1 - exp(-t / b)) at 40 times: a narrow, curved valley in (a, b).
struct Saturating {
    params: Vec<ParamInfo>,
    t: Vec<f64>,
    /// Relative error growing in time (0: exact).
    bias: f64,
}
impl Forward for Saturating {
    fn params(&self) -> &[ParamInfo] {
        &self.params
    }
    fn evaluate(&self, p: &[f64]) -> Result<ModelOutput, String> {
        let c: Vec<f64> = self
            .t
            .iter()
            .map(|t| p[0] * (1.0 - (-t / p[1]).exp()) * (1.0 + self.bias * t))
            .collect();
        Ok(ModelOutput {
            c: vec![c],
            min_c: 0.0,
            max_c: 1.0,
        })
    }
}

fn model(lower_a: f64) -> Saturating {
    Saturating {
        params: vec![
            ParamInfo {
                name: "a".into(),
                default: 1.0,
                lower: lower_a,
                upper: 100.0,
                log_scale: true,
            },
            ParamInfo {
                name: "b".into(),
                default: 1.0,
                lower: 1e-3,
                upper: 1e3,
                log_scale: true,
            },
        ],
        t: (1..=40).map(|i| i as f64 * 0.5).collect(),
        bias: 0.0,
    }
}

#[test]
fn recovers_parameters_and_their_uncertainty_from_a_far_start() {
    let m = model(1e-2);
    let truth = [0.6, 7.0];
    let obs = m.evaluate(&truth).unwrap().c.concat();
    let sigma = vec![0.01; obs.len()];
    let f = fit(
        &m,
        None,
        &obs,
        &sigma,
        &Starts::default(),
        &EngineOptions::default(),
    )
    .unwrap();
    assert!((f.params[0] - 0.6).abs() < 1e-6, "{:?}", f.params);
    assert!((f.params[1] - 7.0).abs() < 1e-5, "{:?}", f.params);
    assert!(f.chi2 < 1e-8);
    // Noise-free data: chi2_red < 1 so the covariance is the unscaled (J^T J)^-1.
    assert_eq!(f.cov_scale, 1.0);
    assert!(f.cov_u[0][0] > 0.0 && f.cov_u[1][1] > 0.0);
    assert!(f.at_bound.iter().all(|b| b.is_none()));
}

/// The saturating model with a small discretisation-like error: a stand-in coarse model.
fn biased(lower_a: f64) -> Saturating {
    Saturating {
        bias: 0.002,
        ..model(lower_a)
    }
}

/// Data of the saturating model with a deterministic +-0.01 pattern.
fn noisy_data(m: &Saturating) -> Vec<f64> {
    let mut obs = m.evaluate(&[0.6, 7.0]).unwrap().c.concat();
    for (i, o) in obs.iter_mut().enumerate() {
        *o += if i % 3 == 0 { 0.01 } else { -0.005 };
    }
    obs
}

#[test]
fn coarse_then_refine_from_the_seeds_is_the_one_pass_fit() {
    let (m, coarse) = (model(1e-2), biased(1e-2));
    let obs = noisy_data(&m);
    let sigma = vec![0.01; obs.len()];
    let all = fit(
        &m,
        Some(&coarse),
        &obs,
        &sigma,
        &Starts::default(),
        &EngineOptions::default(),
    )
    .unwrap();
    let o = EngineOptions {
        stages: Stages::Coarse,
        ..EngineOptions::default()
    };
    let first = fit(&m, Some(&coarse), &obs, &sigma, &Starts::default(), &o).unwrap();
    assert!(!first.seeds.is_empty());
    // At the coarse minimum the full model's chi^2 is above the refined one, by about
    // the predicted decrease.
    assert!(first.chi2 > all.chi2, "{} vs {}", first.chi2, all.chi2);
    let gap = first.chi2 - all.chi2;
    assert!(
        gap <= 2.0 * first.predicted_decrease && gap >= 0.5 * first.predicted_decrease,
        "gap {gap} predicted {}",
        first.predicted_decrease
    );
    let o = EngineOptions {
        stages: Stages::Refine,
        ..EngineOptions::default()
    };
    let starts = Starts {
        informed: first.seeds.clone(),
        screen_only: None,
    };
    let refined = fit(&m, Some(&coarse), &obs, &sigma, &starts, &o).unwrap();
    assert_eq!(refined.params, all.params);
    assert_eq!(refined.chi2, all.chi2);
    assert!(refined.predicted_decrease < 1e-3 * (all.chi2 / 38.0).max(1.0));
}

#[test]
fn the_statistical_stop_lands_within_its_fraction_of_a_standard_error() {
    let m = model(1e-2);
    let obs = noisy_data(&m);
    let sigma = vec![0.01; obs.len()];
    let strict = EngineOptions {
        refine_chi2_tol: 0.0,
        ..EngineOptions::default()
    };
    let coarse = biased(1e-2);
    let exact = fit(&m, Some(&coarse), &obs, &sigma, &Starts::default(), &strict).unwrap();
    let o = EngineOptions {
        refine_chi2_tol: 1e-2,
        ..EngineOptions::default()
    };
    let loose = fit(&m, Some(&coarse), &obs, &sigma, &Starts::default(), &o).unwrap();
    for i in 0..2 {
        let sd = exact.cov_u[i][i].sqrt();
        let z = (loose.u[i] - exact.u[i]) / sd;
        // sqrt(1e-2) = 0.1 standard errors at most (quadratic model).
        assert!(z.abs() <= 0.1, "parameter {i}: {z} standard errors");
    }
    assert!(loose.chi2 - exact.chi2 <= 1e-2 * (exact.chi2 / 38.0).max(1.0));
}

#[test]
fn covariance_matches_the_linear_theory() {
    // For a model linear in its parameter, (J^T J)^-1 is exact: c = a t, sigma = 0.1
    // gives Var(a) = sigma^2 / sum t^2; in u = ln a, Var(u) = Var(a) / a^2.
    struct Lin(Vec<ParamInfo>);
    impl Forward for Lin {
        fn params(&self) -> &[ParamInfo] {
            &self.0
        }
        fn evaluate(&self, p: &[f64]) -> Result<ModelOutput, String> {
            Ok(ModelOutput {
                c: vec![(1..=10).map(|t| p[0] * t as f64).collect()],
                min_c: 0.0,
                max_c: 1.0,
            })
        }
    }
    let m = Lin(vec![ParamInfo {
        name: "a".into(),
        default: 1.0,
        lower: 1e-3,
        upper: 1e3,
        log_scale: false,
    }]);
    // Data exactly on a line, so chi^2 = 0 and no scaling.
    let obs: Vec<f64> = (1..=10).map(|t| 2.0 * t as f64).collect();
    let f = fit(
        &m,
        None,
        &obs,
        &[0.1; 10],
        &Starts::default(),
        &EngineOptions::default(),
    )
    .unwrap();
    let sum_t2: f64 = (1..=10).map(|t| (t * t) as f64).sum();
    let var = 0.01 / sum_t2;
    assert!((f.params[0] - 2.0).abs() < 1e-8);
    assert!(
        (f.cov_u[0][0] / var - 1.0).abs() < 1e-3,
        "{} vs {var}",
        f.cov_u[0][0]
    );
}

#[test]
fn a_parameter_pushed_past_its_bound_is_reported_on_it() {
    // Truth a = 0.6 but a >= 1 is enforced: a ends on its lower bound.
    let m = model(1.0);
    let obs = m.evaluate(&[0.6, 7.0]).unwrap().c.concat();
    let f = fit(
        &m,
        None,
        &obs,
        &vec![0.01; obs.len()],
        &Starts::default(),
        &EngineOptions::default(),
    )
    .unwrap();
    assert_eq!(f.at_bound[0], Some(Bound::Lower));
    assert_eq!(f.at_bound[1], None);
    assert_eq!(f.cov_u[0][0], 0.0);
    assert!(f.cov_u[1][1] > 0.0);
}
