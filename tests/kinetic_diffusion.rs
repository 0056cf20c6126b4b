//! `kinetic_diffusion` (`D = k_K d_m sqrt(T)`, Savage 1993 / Hsiau & Hunt 1993, with the
//! measured granular temperature): a temperature whose `k_K d_m sqrt(T)` is the base `D0`
//! is the base model, data generated with a depth-dependent `T` give back `beta` and `k_K`
//! within their intervals and the diagnosis with the literature library suggests it there.

use continuum::{FlowProfile, Mixture, Model, Problem, SolverOptions, solve_bins};
use fitting::synth::{SynthSpec, synthesize};
use fitting::{DiagnoseOptions, FitOptions, Library, diagnose, fit_model};

mod common;
use common::within;

/// A granular temperature rising tenfold from base to surface (m^2/s^2): with `k_K = 0.01`
/// and `d_m = 3 mm` the diffusivity rises from about 1.0e-7 to 4.1e-7 m^2/s, around the base
/// model's `D0 = 0.01 R1^2 gbar = 2e-7 m^2/s`.
fn rising(nb: usize) -> Vec<f64> {
    (0..nb)
        .map(|k| 1e-5 * (1.0 + 18.0 * (k as f64 + 0.5) / nb as f64))
        .collect()
}

#[test]
fn a_temperature_matching_d0_is_the_base_model() {
    let nb = 12;
    // D0 = 0.01 R1^2 gbar = 2e-7 m^2/s; k_K d_m sqrt(T) = 2e-7 with k_K = 0.01, d_m = 3 mm.
    let k_k = 0.01;
    let sqrt_t = 2e-7 / (k_k * 0.003);
    let flow = FlowProfile {
        temperature: Some(vec![sqrt_t * sqrt_t; nb]),
        ..FlowProfile::uniform(0.03, nb, 20.0)
    };
    let mix = Mixture {
        d_small: 0.002,
        d_large: 0.004,
    };
    let problem = Problem::well_mixed(mix, flow, 0.5);
    let times = [0.0, 20.0, 60.0, 200.0];
    let opts = SolverOptions::default();
    let base = solve_bins(&Model::linear(), &[5.0], &problem, &times, &opts).unwrap();
    let m = Model::from_names(&["kinetic_diffusion"]).unwrap();
    assert!(m.needs_temperature());
    let same = solve_bins(&m, &[5.0, k_k], &problem, &times, &opts).unwrap();
    for (a, b) in base.c.iter().flatten().zip(same.c.iter().flatten()) {
        assert!((a - b).abs() < 1e-10, "{a} vs {b}");
    }
    // Four times the temperature is twice the diffusivity: a flatter steady profile.
    let twice = solve_bins(&m, &[5.0, 2.0 * k_k], &problem, &times, &opts).unwrap();
    let last = times.len() - 1;
    assert!(
        twice.c[last][0] < base.c[last][0] - 0.01,
        "{} vs {}",
        twice.c[last][0],
        base.c[last][0]
    );
}

#[test]
fn kinetic_diffusion_is_recovered_and_suggested() {
    let mut s = SynthSpec::reference_layout("syn-kinetic-diffusion", 51);
    s.temperature = Some(rising(s.gamma_dot.len()));
    let model = Model::from_names(&["kinetic_diffusion"]).unwrap();
    let truth = [5.0, 0.01];
    let ds = synthesize(&model, &truth, &s).unwrap();
    let fit = fit_model(&ds, &model, &FitOptions::default()).unwrap();
    assert!(fit.chi2_red < 1.5, "chi2_red {}", fit.chi2_red);
    within(&fit, "beta", truth[0]);
    within(&fit, "k_K", truth[1]);
    let opts = DiagnoseOptions {
        library: Library::literature_measured(),
        ..DiagnoseOptions::default()
    };
    let dg = diagnose(&ds, &Model::linear(), &opts).unwrap();
    assert_eq!(
        dg.suggested.as_deref(),
        Some("kinetic_diffusion"),
        "{}",
        dg.summary
    );
}
