//! The 1D solver against closed-form solutions: the two analytic steady states, convergence
//! in the cell size and in the time step, exact mass conservation, and input errors.

use continuum::{
    FlowProfile, Mixture, Model, Problem, SolveError, SolverOptions, TimeScheme, solve_bins,
    solve_cells, solve_steady,
};
use proptest::prelude::*;

const H: f64 = 0.03;
const NBINS: usize = 20;

fn mixture() -> Mixture {
    Mixture {
        d_small: 0.002,
        d_large: 0.004,
    }
}

/// `Pe = w H / D0 = (H / R1)(1 - dbar) beta` for the base segregation velocity.
fn peclet(beta: f64) -> f64 {
    let m = mixture();
    H / m.r1() * (1.0 - m.dbar()) * beta
}

fn plain(k: usize) -> SolverOptions {
    SolverOptions {
        cells_per_bin: k,
        extrapolate: false,
        ..SolverOptions::default()
    }
}

/// `ln(1 + e^x)` without overflow.
fn softplus(x: f64) -> f64 {
    if x > 0.0 {
        x + (-x).exp().ln_1p()
    } else {
        x.exp().ln_1p()
    }
}

/// Bin averages of the saturation steady state `c = 1/(1 + A e^{Pe z})` (Gray & Chugunov
/// 2006), `A = (e^{-Pe cbar} - e^{-Pe}) / (1 - e^{-Pe cbar})`, from its exact integral
/// `z - ln(1 + A e^{Pe z}) / Pe`.
fn saturation_bins(pe: f64, cbar: f64, nb: usize) -> Vec<f64> {
    let a = ((-pe * cbar).exp() - (-pe).exp()) / (1.0 - (-pe * cbar).exp());
    let la = a.ln();
    let prim = |z: f64| z - softplus(la + pe * z) / pe;
    let dz = 1.0 / nb as f64;
    (0..nb)
        .map(|j| (prim((j + 1) as f64 * dz) - prim(j as f64 * dz)) / dz)
        .collect()
}

/// Bin averages of the linear steady state `c = cbar Pe e^{-Pe z} / (1 - e^{-Pe})`.
fn linear_bins(pe: f64, cbar: f64, nb: usize) -> Vec<f64> {
    let dz = 1.0 / nb as f64;
    let norm = cbar / (-(-pe).exp_m1());
    (0..nb)
        .map(|j| {
            let z0 = j as f64 * dz;
            norm * ((-pe * z0).exp() - (-pe * (z0 + dz)).exp()) / dz
        })
        .collect()
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn linear_steady_state_is_the_exponential() {
    // The exponentially fitted flux is exact for this profile: the discrete steady state's
    // bin averages equal the exact ones to rounding, on any grid.
    for &(beta, cbar) in &[(2.5, 0.5), (0.3, 0.2), (40.0, 0.5)] {
        let model = Model::linear();
        let problem = Problem::well_mixed(mixture(), FlowProfile::uniform(H, NBINS, 20.0), cbar);
        let exact = linear_bins(peclet(beta), cbar, NBINS);
        for k in [1, 2, 5] {
            let s = solve_steady(&model, &[beta], &problem, &plain(k)).unwrap();
            let err = max_abs_diff(&s.c_bins, &exact);
            let scale = exact.iter().fold(0.0f64, |a, &v| a.max(v));
            assert!(err <= 1e-10 * scale, "beta={beta} k={k}: {err:e}");
        }
    }
}

#[test]
fn saturation_steady_state_converges_at_second_order() {
    let (beta, cbar) = (1.0, 0.6);
    let model = Model::from_names(&["saturation"]).unwrap();
    let problem = Problem::well_mixed(mixture(), FlowProfile::uniform(H, NBINS, 20.0), cbar);
    let exact = saturation_bins(peclet(beta), cbar, NBINS);
    let errs: Vec<f64> = [1, 2, 4, 8, 16]
        .iter()
        .map(|&k| {
            let s = solve_steady(&model, &[beta], &problem, &plain(k)).unwrap();
            max_abs_diff(&s.c_bins, &exact)
        })
        .collect();
    println!("saturation steady-state errors, k = 1, 2, 4, 8, 16 cells per bin: {errs:?}");
    for w in errs.windows(2).skip(1) {
        let order = (w[0] / w[1]).log2();
        assert!(
            (1.8..2.2).contains(&order),
            "observed order {order} from {errs:?}"
        );
    }
    // Richardson extrapolation of two grids is far more accurate than either.
    let opts = SolverOptions {
        cells_per_bin: 3,
        ..SolverOptions::default()
    };
    let c3 = solve_steady(&model, &[beta], &problem, &plain(3)).unwrap();
    let c6 = solve_steady(&model, &[beta], &problem, &plain(6)).unwrap();
    let rich: Vec<f64> = c3
        .c_bins
        .iter()
        .zip(&c6.c_bins)
        .map(|(a, b)| (4.0 * b - a) / 3.0)
        .collect();
    assert!(opts.extrapolate);
    assert!(max_abs_diff(&rich, &exact) < 0.05 * max_abs_diff(&c6.c_bins, &exact));
}

#[test]
fn transient_approaches_the_saturation_steady_state() {
    let (beta, cbar) = (3.0, 0.6);
    let model = Model::from_names(&["saturation"]).unwrap();
    let problem = Problem::well_mixed(mixture(), FlowProfile::uniform(H, NBINS, 20.0), cbar);
    let exact = saturation_bins(peclet(beta), cbar, NBINS);
    let sol = solve_bins(
        &model,
        &[beta],
        &problem,
        &[2000.0],
        &SolverOptions::default(),
    )
    .unwrap();
    let err = max_abs_diff(&sol.c[0], &exact);
    assert!(err < 1e-4, "{err:e}");
    assert!(
        !sol.left_unit_interval,
        "min {} max {}",
        sol.min_c, sol.max_c
    );
}

#[test]
fn linear_profiles_that_leave_the_unit_interval_are_flagged() {
    let problem = Problem::well_mixed(mixture(), FlowProfile::uniform(H, NBINS, 20.0), 0.5);
    let sol = solve_bins(
        &Model::linear(),
        &[2.5],
        &problem,
        &[0.0, 240.0],
        &SolverOptions::default(),
    )
    .unwrap();
    assert!(sol.left_unit_interval);
    assert!(sol.max_c > 8.0, "{}", sol.max_c);
    assert_eq!(sol.c[0], vec![0.5; NBINS]);
}

fn total(c: &[f64]) -> f64 {
    c.iter().sum()
}

#[test]
fn mass_is_conserved_to_rounding_over_a_run() {
    let flow = FlowProfile {
        temperature: Some((0..NBINS).map(|j| 1e-3 * (1.0 + 0.1 * j as f64)).collect()),
        diffusivity: None,
        pressure: None,
        ..FlowProfile::uniform(H, NBINS, 20.0)
    };
    let c0: Vec<f64> = (0..NBINS)
        .map(|j| 0.2 + 0.6 * ((j * 7) % 5) as f64 / 4.0)
        .collect();
    let problem = Problem::new(mixture(), flow, c0.clone());
    let all = Model::from_names(&[
        "asymmetric",
        "saturation",
        "local_shear_diffusion",
        "local_shear_segregation",
        "mixture_diffusion",
        "diffusion_scale",
        "thermal_diffusion",
    ])
    .unwrap();
    let cases: Vec<(Model, Vec<f64>)> = vec![
        (Model::linear(), vec![2.5]),
        (Model::from_names(&["saturation"]).unwrap(), vec![3.0]),
        (all, vec![2.0, 1.5, 0.02, 3.0]),
    ];
    let m0 = total(&c0);
    for (model, p) in cases {
        for scheme in [TimeScheme::Esdirk4, TimeScheme::Trbdf2] {
            let opts = SolverOptions {
                time_scheme: scheme,
                ..plain(3)
            };
            let sol = solve_cells(&model, &p, &problem, &[60.0, 600.0], &opts).unwrap();
            for c in &sol.c {
                // 3 cells per bin: the cell sum is 3x the bin sum.
                let rel = (total(c) / 3.0 - m0).abs() / m0;
                assert!(
                    rel < 1e-12,
                    "{:?} {scheme:?}: {rel:e}",
                    model.effect_names()
                );
            }
        }
    }
}

fn tight() -> SolverOptions {
    SolverOptions {
        rtol: 1e-12,
        atol: 1e-14,
        ..plain(2)
    }
}

/// Fixed-step errors over 30 s against a tightly controlled reference. The runs start from
/// the smooth state at t = 10 s so that the boundary layer of the well-mixed start does not
/// dominate.
fn fixed_step_errors(model: &Model, beta: f64, scheme: TimeScheme, steps: &[f64]) -> Vec<f64> {
    let mixed = Problem::well_mixed(mixture(), FlowProfile::uniform(H, NBINS, 20.0), 0.5);
    let start = solve_bins(model, &[beta], &mixed, &[10.0], &tight()).unwrap();
    let problem = Problem {
        c_initial: start.c[0].clone(),
        ..mixed
    };
    let reference = solve_bins(model, &[beta], &problem, &[30.0], &tight()).unwrap();
    steps
        .iter()
        .map(|&h| {
            let opts = SolverOptions {
                fixed_step: Some(h),
                time_scheme: scheme,
                newton_tol: 1e-6,
                ..plain(2)
            };
            let sol = solve_bins(model, &[beta], &problem, &[30.0], &opts).unwrap();
            max_abs_diff(&sol.c[0], &reference.c[0])
        })
        .collect()
}

#[test]
fn time_integration_converges_at_design_order() {
    let steps = [2.0, 1.0, 0.5];
    for (model, beta) in [
        (Model::linear(), 2.5),
        (Model::from_names(&["saturation"]).unwrap(), 3.0),
    ] {
        for (scheme, order) in [(TimeScheme::Trbdf2, 2.0), (TimeScheme::Esdirk4, 4.0)] {
            let e = fixed_step_errors(&model, beta, scheme, &steps);
            println!("{:?} {scheme:?}: errors {e:?}", model.effect_names());
            for w in e.windows(2) {
                let observed = (w[0] / w[1]).log2();
                assert!(
                    (observed - order).abs() < 0.35,
                    "{scheme:?}: observed order {observed} from {e:?}"
                );
            }
        }
    }
}

#[test]
fn thermal_diffusion_steady_state_follows_the_temperature() {
    // beta = 0: F = -D0 c' + D0 tau c (1 - c) dlnT/dy = 0  =>  c/(1-c) = K T^tau.
    let tau = 1.5;
    let temps: Vec<f64> = (0..NBINS).map(|j| 1e-3 * (1.0 + 0.15 * j as f64)).collect();
    let flow = FlowProfile {
        temperature: Some(temps),
        diffusivity: None,
        pressure: None,
        ..FlowProfile::uniform(H, NBINS, 20.0)
    };
    let cbar = 0.4;
    let problem = Problem::well_mixed(mixture(), flow.clone(), cbar);
    let model = Model::from_names(&["thermal_diffusion"]).unwrap();
    let s = solve_steady(&model, &[0.0, tau], &problem, &plain(8)).unwrap();
    // Exact cell values from c/(1-c) = K T(y)^tau with K fixed by the mass.
    let prof = |k: f64, y: f64| {
        let q = k * flow.temperature_at(y).unwrap().powf(tau);
        q / (1.0 + q)
    };
    let mean = |k: f64| {
        let n = 4000;
        (0..n)
            .map(|i| prof(k, (i as f64 + 0.5) * H / n as f64))
            .sum::<f64>()
            / n as f64
    };
    let (mut lo, mut hi) = (1e-6f64, 1e12f64);
    for _ in 0..200 {
        let mid = (lo * hi).sqrt();
        if mean(mid) < cbar { lo = mid } else { hi = mid }
    }
    let k = lo;
    let mut worst = 0.0f64;
    for (i, (&y, &c)) in s.y.iter().zip(&s.c_cells).enumerate() {
        // Skip the outermost half bins where T is held constant (kink of the interpolant).
        if i < 8 || i >= s.y.len() - 8 {
            continue;
        }
        worst = worst.max((c - prof(k, y)).abs());
    }
    assert!(worst < 2e-3, "{worst:e}");
    // Small particles gather where the temperature is higher (the top here).
    assert!(s.c_bins[NBINS - 1] > s.c_bins[0] + 0.1);
}

#[test]
fn bad_inputs_are_typed_errors() {
    let problem = Problem::well_mixed(mixture(), FlowProfile::uniform(H, NBINS, 20.0), 0.5);
    let opts = SolverOptions::default();
    let m = Model::from_names(&["asymmetric"]).unwrap();
    assert!(matches!(
        solve_bins(&m, &[1.0], &problem, &[1.0], &opts),
        Err(SolveError::ParamCount {
            expected: 2,
            got: 1,
            ..
        })
    ));
    let m = Model::from_names(&["diffusion_scale"]).unwrap();
    assert!(matches!(
        solve_bins(&m, &[1.0, -0.1], &problem, &[1.0], &opts),
        Err(SolveError::ParamOutOfRange { .. })
    ));
    let m = Model::from_names(&["thermal_diffusion"]).unwrap();
    let e = solve_bins(&m, &[1.0, 1.0], &problem, &[1.0], &opts).unwrap_err();
    assert!(matches!(e, SolveError::MissingTemperature { .. }), "{e}");
    let e = solve_bins(&Model::linear(), &[1.0], &problem, &[2.0, 1.0], &opts).unwrap_err();
    assert!(e.to_string().contains("times[1]"), "{e}");
}

#[test]
fn results_do_not_depend_on_the_thread() {
    let problem = Problem::well_mixed(mixture(), FlowProfile::uniform(H, NBINS, 20.0), 0.5);
    let m = Model::from_names(&["saturation", "asymmetric"]).unwrap();
    let run = move || {
        solve_bins(
            &m,
            &[1.0, 2.0],
            &problem,
            &[30.0, 90.0],
            &SolverOptions::default(),
        )
        .unwrap()
    };
    let a = run.clone()();
    let b = std::thread::spawn(run).join().unwrap();
    assert_eq!(a, b);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, failure_persistence: None, ..ProptestConfig::default() })]
    /// Mass conservation and finiteness for random profiles and parameters.
    #[test]
    fn random_runs_conserve_mass(
        beta in -20.0f64..60.0,
        alpha in -2.0f64..5.0,
        c0 in proptest::collection::vec(0.0f64..1.0, NBINS),
        sat in any::<bool>(),
    ) {
        let names: Vec<&str> = if sat { vec!["asymmetric", "saturation"] } else { vec!["asymmetric"] };
        let model = Model::from_names(&names).unwrap();
        let problem = Problem::new(mixture(), FlowProfile::uniform(H, NBINS, 20.0), c0.clone());
        let sol = solve_cells(&model, &[beta, alpha], &problem, &[100.0], &plain(2)).unwrap();
        let m0: f64 = c0.iter().sum::<f64>() * 2.0;
        let m1 = total(&sol.c[0]);
        prop_assert!((m1 - m0).abs() <= 1e-12 * m0.max(1e-3), "{} vs {}", m1, m0);
        prop_assert!(sol.c[0].iter().all(|v| v.is_finite()));
    }
}
