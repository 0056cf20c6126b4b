//! Predictions are asked of the fitted model: the base model's own `t_S` is the closed form of
//! eq. 4.8 (its flux is uniform, so only rounding separates them), and a model with an extra
//! effect gives its own, different `t_S` with no closed form beside it.

use continuum::Model;
use fitting::synth::{SynthSpec, synthesize};
use fitting::{FitOptions, fit_model};

fn spec(name: &str, gamma_dot: Vec<f64>) -> SynthSpec {
    SynthSpec {
        name: name.into(),
        d_small: 0.002,
        d_large: 0.004,
        c_mean: 0.5,
        height: 0.03,
        gamma_dot,
        temperature: None,
        times: (1..=6).map(|i| 30.0 * i as f64).collect(),
        noise_sigma: 0.01,
        seed: 5,
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// The closed form `t_S = 1 / (k_D [beta + (1 - c) alpha](1 - dbar) gbar)`, written out.
fn eq_4_8(beta: f64, alpha: f64, k_d: f64, c: f64, dbar: f64, gbar: f64) -> f64 {
    1.0 / (k_d * (beta + (1.0 - c) * alpha) * (1.0 - dbar) * gbar)
}

#[test]
fn the_base_models_own_prediction_is_the_closed_form() {
    let ds = synthesize(&Model::linear(), &[4.0], &spec("p-linear", vec![20.0; 10])).unwrap();
    let fit = fit_model(&ds, &Model::linear(), &FitOptions::default()).unwrap();
    let pr = &fit.predictions;
    let cf = pr
        .closed_form
        .as_ref()
        .expect("the base model is inside eq. 4.8");
    let (t, t_cf) = (pr.t_S.value.unwrap(), cf.t_S.value.unwrap());
    assert!(rel(t, t_cf) < 1e-9, "model {t} vs closed form {t_cf}");
    let beta = fit.param("beta").unwrap().value;
    let want = eq_4_8(beta, 0.0, 0.01, 0.5, 0.5, 20.0);
    assert!(rel(t_cf, want) < 1e-12, "{t_cf} vs {want}");
    // Same function, same covariance: the same interval.
    let ([a, b], [c, d]) = (pr.t_S.ci95.unwrap(), cf.t_S.ci95.unwrap());
    assert!(rel(a, c) < 1e-5 && rel(b, d) < 1e-5, "{a} {b} vs {c} {d}");
    assert!(rel(pr.f_crit.value.unwrap() * t, 1.0) < 1e-12);
    // No vx in the dataset: U_avg = gbar H / 2.
    assert_eq!(pr.l_crit_from, "height");
    assert!(rel(pr.L_crit.value.unwrap(), 0.5 * 20.0 * 0.03 * t) < 1e-9);
    assert_eq!(fit.k_d().unwrap(), continuum::model::DEFAULT_K_D);
}

#[test]
fn a_fitted_k_d_is_the_models_own_everywhere() {
    let model = Model::from_names(&["diffusion_scale"]).unwrap();
    let ds = synthesize(&model, &[4.0, 0.02], &spec("p-kd", vec![20.0; 10])).unwrap();
    let fit = fit_model(&ds, &model, &FitOptions::default()).unwrap();
    let k_d = fit.param("k_D").unwrap().value;
    assert_eq!(fit.k_d().unwrap(), k_d);
    let cf = fit.predictions.closed_form.as_ref().unwrap();
    let beta = fit.param("beta").unwrap().value;
    let want = eq_4_8(beta, 0.0, k_d, 0.5, 0.5, 20.0);
    assert!(rel(cf.t_S.value.unwrap(), want) < 1e-12);
    assert!(rel(fit.predictions.t_S.value.unwrap(), want) < 1e-9);
}

#[test]
fn an_extra_effect_gives_its_own_prediction() {
    // A shear rate falling from the base to the surface, and segregation that follows it.
    let g: Vec<f64> = (0..10).map(|j| 32.0 - 2.4 * j as f64).collect();
    let gbar = g.iter().sum::<f64>() / g.len() as f64;
    let model = Model::from_names(&["local_shear_segregation", "saturation"]).unwrap();
    let ds = synthesize(&model, &[4.0], &spec("p-effects", g)).unwrap();
    let fit = fit_model(&ds, &model, &FitOptions::default()).unwrap();
    let pr = &fit.predictions;
    assert!(pr.closed_form.is_none(), "no closed form for these effects");
    let t = pr.t_S.value.unwrap();
    let beta = fit.param("beta").unwrap().value;
    // What eq. 4.8 would say with this beta, ignoring the effects: S(c) = 1 - c halves the
    // sinking of a half-half mixture, so the model's own t_S is about twice as long.
    let naive = eq_4_8(beta, 0.0, 0.01, 0.5, 0.5, gbar);
    assert!(t > 1.8 * naive && t < 2.3 * naive, "{t} vs {naive}");
    assert!(pr.t_S.ci95.is_some());
    // Asked again of the fitted model, on its own flow: the same value.
    let mut problem = continuum::Problem::well_mixed(
        continuum::Mixture {
            d_small: 0.002,
            d_large: 0.004,
        },
        continuum::FlowProfile {
            height: 0.03,
            y: ds.profiles().unwrap().y,
            gamma_dot: ds.profiles().unwrap().gamma_dot,
            temperature: None,
            diffusivity: None,
            pressure: None,
        },
        0.5,
    );
    problem.k_d = fit.base_k_d;
    let again = fit
        .predict(&problem, None, &FitOptions::default().solver)
        .unwrap();
    assert!(rel(again.t_s.unwrap(), t) < 1e-12);
}
