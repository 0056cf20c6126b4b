//! `measured_pressure` (the segregation velocity of Trewhela, Ancey & Gray 2021 with the
//! measured pressure, `G = (p_0 + p_ref) / (p_0 + p(y, t))`): a uniform pressure is the base
//! model, data generated with a depth-dependent `p` give back `beta` and `p_0` within their
//! intervals, the diagnosis with the literature library suggests it there, and a dataset
//! without `p` gets a clear error (fit) or a named skip (diagnosis).

use continuum::{FlowProfile, Mixture, Model, Problem, SolverOptions, solve_bins};
use fitting::synth::{SynthSpec, synthesize, synthesize_with_measured};
use fitting::{DiagnoseOptions, FitOptions, Library, diagnose, fit_model};

mod common;
use common::within;

/// A pressure that falls from about 620 Pa at the base to 20 Pa at the surface, quadratic in
/// depth (Pa): not the linear overburden of a uniform layer, so `pressure_scaling` (that
/// overburden in closed form) cannot stand in for it.
fn loaded(nb: usize) -> Vec<f64> {
    (0..nb)
        .map(|k| {
            let z = 1.0 - (k as f64 + 0.5) / nb as f64;
            20.0 + 600.0 * z * z
        })
        .collect()
}

#[test]
fn a_uniform_pressure_is_the_base_model_and_a_loaded_base_segregates_slower() {
    let nb = 12;
    let mut flow = FlowProfile::uniform(0.03, nb, 20.0);
    flow.pressure = Some(vec![300.0; nb]);
    let mix = Mixture {
        d_small: 0.002,
        d_large: 0.004,
    };
    let problem = Problem::well_mixed(mix, flow.clone(), 0.5);
    let times = [0.0, 20.0, 60.0, 200.0];
    let opts = SolverOptions::default();
    let base = solve_bins(&Model::linear(), &[5.0], &problem, &times, &opts).unwrap();
    let m = Model::from_names(&["measured_pressure"]).unwrap();
    for p0 in [0.1, 50.0, 1e5] {
        let same = solve_bins(&m, &[5.0, p0], &problem, &times, &opts).unwrap();
        for (a, b) in base.c.iter().flatten().zip(same.c.iter().flatten()) {
            assert!((a - b).abs() < 1e-10, "p_0 {p0}: {a} vs {b}");
        }
    }
    // With the pressure falling towards the surface the velocity there is above the mean
    // and at the base below it: the small spheres leave the top bin faster than in the base
    // model, and arrive in the bottom bin slower.
    flow.pressure = Some(loaded(nb));
    let problem = Problem::well_mixed(mix, flow, 0.5);
    let early = [0.0, 4.0];
    let base = solve_bins(&Model::linear(), &[5.0], &problem, &early, &opts).unwrap();
    let g = solve_bins(&m, &[5.0, 50.0], &problem, &early, &opts).unwrap();
    assert!(
        g.c[1][nb - 1] < base.c[1][nb - 1] - 0.02,
        "{} vs {}",
        g.c[1][nb - 1],
        base.c[1][nb - 1]
    );
    assert!(
        g.c[1][0] < base.c[1][0],
        "{} vs {}",
        g.c[1][0],
        base.c[1][0]
    );
}

#[test]
fn measured_pressure_is_recovered_and_suggested() {
    let s = SynthSpec::reference_layout("syn-measured-pressure", 41);
    let p = loaded(s.gamma_dot.len());
    let model = Model::from_names(&["measured_pressure"]).unwrap();
    let truth = [5.0, 60.0];
    let ds = synthesize_with_measured(&model, &truth, &s, None, Some(&p)).unwrap();
    let fit = fit_model(&ds, &model, &FitOptions::default()).unwrap();
    assert!(fit.chi2_red < 1.5, "chi2_red {}", fit.chi2_red);
    within(&fit, "beta", truth[0]);
    within(&fit, "p_0", truth[1]);
    let opts = DiagnoseOptions {
        library: Library::literature_measured(),
        ..DiagnoseOptions::default()
    };
    let dg = diagnose(&ds, &Model::linear(), &opts).unwrap();
    assert_eq!(
        dg.suggested.as_deref(),
        Some("measured_pressure"),
        "{}",
        dg.summary
    );
}

#[test]
fn without_p_the_fit_says_so_and_the_diagnosis_skips_it() {
    let s = SynthSpec::reference_layout("syn-no-p", 42);
    let ds = synthesize(&Model::linear(), &[5.0], &s).unwrap();
    let model = Model::from_names(&["measured_pressure"]).unwrap();
    let err = fit_model(&ds, &model, &FitOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("measured_pressure")
            && err.contains("column `p`")
            && err.contains("profiles.csv")
            && err.contains("syn-no-p"),
        "{err}"
    );
    let problem = Problem::well_mixed(
        Mixture {
            d_small: 0.002,
            d_large: 0.004,
        },
        FlowProfile::uniform(0.03, 4, 20.0),
        0.5,
    );
    let e = solve_bins(
        &model,
        &[5.0, 1.0],
        &problem,
        &[0.0, 1.0],
        &SolverOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("measured_pressure") && e.contains("column p"),
        "{e}"
    );
    let opts = DiagnoseOptions {
        library: Library::literature_measured(),
        ..DiagnoseOptions::default()
    };
    let dg = diagnose(&ds, &Model::linear(), &opts).unwrap();
    let (_, why) = dg
        .skipped
        .iter()
        .find(|(n, _)| n == "measured_pressure")
        .unwrap_or_else(|| panic!("not skipped: {:?}", dg.skipped));
    assert!(why.contains("column p"), "{why}");
    assert!(
        dg.candidates
            .iter()
            .all(|c| c.effect != "measured_pressure"),
        "tried without p"
    );
}
