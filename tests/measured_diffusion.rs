//! `measured_diffusion` (`D = k_M D_msd(y, t)`, the particles' own diffusivity): the solver
//! reproduces the base model when the measured diffusivity is the base `D0`, data generated
//! with a depth-dependent `D_msd` give back `beta` and `k_M` within their intervals, the
//! diagnosis with the literature library suggests it there, and a dataset without `D_msd`
//! gets a clear error (fit) or a named skip (diagnosis).

use continuum::{FlowProfile, Mixture, Model, Problem, SolverOptions, solve_bins};
use fitting::synth::{SynthSpec, synthesize, synthesize_with_diffusivity};
use fitting::{DiagnoseOptions, FitOptions, Library, diagnose, fit_model};

mod common;
use common::within;

/// A measured diffusivity rising tenfold from base to surface (m^2/s), about 2.5 times the
/// base model's `D0 = 0.01 R1^2 gbar = 2e-7 m^2/s` on average: the depth shape of the DEM
/// chutes' `D_msd`, exaggerated.
fn rising(nb: usize) -> Vec<f64> {
    (0..nb)
        .map(|k| 1.5e-7 + 1.35e-6 * (k as f64 + 0.5) / nb as f64)
        .collect()
}

#[test]
fn a_measured_diffusivity_equal_to_d0_is_the_base_model() {
    // D0 = k_D R1^2 gbar with k_D = 0.01, R1 = 1 mm, gbar = 20 1/s.
    let nb = 12;
    let mut flow = FlowProfile::uniform(0.03, nb, 20.0);
    let d0 = 0.01 * 1e-6 * 20.0;
    flow.diffusivity = Some(vec![d0; nb]);
    let mix = Mixture {
        d_small: 0.002,
        d_large: 0.004,
    };
    let problem = Problem::well_mixed(mix, flow, 0.5);
    let times = [0.0, 20.0, 60.0, 200.0];
    let opts = SolverOptions::default();
    let base = solve_bins(&Model::linear(), &[5.0], &problem, &times, &opts).unwrap();
    let m = Model::from_names(&["measured_diffusion"]).unwrap();
    let same = solve_bins(&m, &[5.0, 1.0], &problem, &times, &opts).unwrap();
    for (a, b) in base.c.iter().flatten().zip(same.c.iter().flatten()) {
        assert!((a - b).abs() < 1e-10, "{a} vs {b}");
    }
    // k_M = 2 is the base model with twice the diffusivity but the same velocity scale:
    // the steady profile is flatter (less small fraction in the lowest bin).
    let twice = solve_bins(&m, &[5.0, 2.0], &problem, &times, &opts).unwrap();
    let last = times.len() - 1;
    assert!(
        twice.c[last][0] < base.c[last][0] - 0.01,
        "{} vs {}",
        twice.c[last][0],
        base.c[last][0]
    );
}

#[test]
fn measured_diffusion_is_recovered_and_suggested() {
    let s = SynthSpec::reference_layout("syn-measured-diffusion", 31);
    let d = rising(s.gamma_dot.len());
    let model = Model::from_names(&["measured_diffusion"]).unwrap();
    let truth = [5.0, 0.8];
    let ds = synthesize_with_diffusivity(&model, &truth, &s, Some(&d)).unwrap();
    let fit = fit_model(&ds, &model, &FitOptions::default()).unwrap();
    assert!(fit.chi2_red < 1.5, "chi2_red {}", fit.chi2_red);
    within(&fit, "beta", truth[0]);
    within(&fit, "k_M", truth[1]);
    let opts = DiagnoseOptions {
        library: Library::literature_measured(),
        ..DiagnoseOptions::default()
    };
    let dg = diagnose(&ds, &Model::linear(), &opts).unwrap();
    assert_eq!(
        dg.suggested.as_deref(),
        Some("measured_diffusion"),
        "{}",
        dg.summary
    );
}

#[test]
fn without_d_msd_the_fit_says_so_and_the_diagnosis_skips_it() {
    let s = SynthSpec::reference_layout("syn-no-d-msd", 32);
    let ds = synthesize(&Model::linear(), &[5.0], &s).unwrap();
    let model = Model::from_names(&["measured_diffusion"]).unwrap();
    let err = fit_model(&ds, &model, &FitOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("measured_diffusion") && err.contains("D_msd"),
        "{err}"
    );
    // The solver itself names the missing profile too.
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
        e.contains("measured_diffusion") && e.contains("D_msd"),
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
        .find(|(n, _)| n == "measured_diffusion")
        .unwrap_or_else(|| panic!("not skipped: {:?}", dg.skipped));
    assert!(why.contains("D_msd"), "{why}");
    assert!(
        dg.candidates
            .iter()
            .all(|c| c.effect != "measured_diffusion"),
        "tried without D_msd"
    );
}
