//! The literature's forms (`fan_schlick`: Fan et al. 2014, Schlick et al. 2015;
//! `pressure_scaling`: Trewhela, Ancey & Gray 2021; `jones_quadratic`: Jones et al. 2018),
//! each on data generated with it (the reference layout, seeded noise): the fit recovers the
//! generating parameters within their intervals, and the diagnosis with the literature
//! library suggests the pressure form and the quadratic form.

use continuum::Model;
use fitting::synth::{SynthSpec, synthesize};
use fitting::{DiagnoseOptions, FitOptions, Library, diagnose, fit_model};

mod common;
use common::within;

#[test]
fn fan_schlick_with_a_shear_floor_is_recovered() {
    // A shear rate falling from 30 1/s at the base to a creeping 0.2 1/s over the top third
    // (gbar about 10 1/s): the floor (0.4 gbar) sets the flux over the upper half.
    let mut s = SynthSpec::reference_layout("syn-fan-schlick", 21);
    let nb = s.gamma_dot.len();
    s.gamma_dot = (0..nb)
        .map(|k| (30.0 * (1.0 - 1.6 * (k as f64 + 0.5) / nb as f64)).max(0.2))
        .collect();
    s.times = (1..=12).map(|i| 3.0 * i as f64).collect();
    let model = Model::from_names(&["fan_schlick", "diffusion_scale"]).unwrap();
    let truth = [4.0, 0.4, 0.1];
    let ds = synthesize(&model, &truth, &s).unwrap();
    let fit = fit_model(&ds, &model, &FitOptions::default()).unwrap();
    assert!(fit.chi2_red < 1.5, "chi2_red {}", fit.chi2_red);
    within(&fit, "beta", truth[0]);
    within(&fit, "floor", truth[1]);
    within(&fit, "k_D", truth[2]);
}

#[test]
fn pressure_scaling_is_recovered_and_suggested() {
    let s = SynthSpec::reference_layout("syn-pressure", 22);
    let truth_model = Model::from_names(&["saturation", "pressure_scaling"]).unwrap();
    let truth = [8.0, 0.5];
    let ds = synthesize(&truth_model, &truth, &s).unwrap();
    let fit = fit_model(&ds, &truth_model, &FitOptions::default()).unwrap();
    assert!(fit.chi2_red < 1.5, "chi2_red {}", fit.chi2_red);
    within(&fit, "beta", truth[0]);
    within(&fit, "lambda", truth[1]);
    let opts = DiagnoseOptions {
        library: Library::literature(),
        ..DiagnoseOptions::default()
    };
    let d = diagnose(&ds, &Model::from_names(&["saturation"]).unwrap(), &opts).unwrap();
    assert_eq!(
        d.suggested.as_deref(),
        Some("pressure_scaling"),
        "{}",
        d.summary
    );
}

#[test]
fn jones_quadratic_is_recovered_and_suggested() {
    // A strongly asymmetric flux (kappa = 2: the flux peaks at c = 0.39) over 240 s.
    let s = SynthSpec::reference_layout("syn-jones", 23);
    let truth_model = Model::from_names(&["jones_quadratic"]).unwrap();
    let truth = [5.0, 2.0];
    let ds = synthesize(&truth_model, &truth, &s).unwrap();
    let fit = fit_model(&ds, &truth_model, &FitOptions::default()).unwrap();
    assert!(fit.chi2_red < 1.5, "chi2_red {}", fit.chi2_red);
    within(&fit, "beta", truth[0]);
    within(&fit, "kappa", truth[1]);
    // The symmetric flux alone cannot fit these data; the diagnosis from the base model
    // finds the quadratic form in one step, ahead of saturation and asymmetric.
    let opts = DiagnoseOptions {
        library: Library::literature(),
        ..DiagnoseOptions::default()
    };
    let d = diagnose(&ds, &Model::linear(), &opts).unwrap();
    assert_eq!(
        d.suggested.as_deref(),
        Some("jones_quadratic"),
        "{}",
        d.summary
    );
    let aic = |name: &str| {
        d.candidates
            .iter()
            .find(|c| c.effect == name)
            .unwrap_or_else(|| panic!("{name} was tried"))
            .delta_aic
    };
    let jones = aic("jones_quadratic");
    for other in ["saturation", "asymmetric"] {
        assert!(
            jones < aic(other) - 10.0,
            "jones_quadratic delta AIC {jones} vs {other} {}",
            aic(other)
        );
    }
}
