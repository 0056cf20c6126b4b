//! The steady chute marcher and the periodic-inversion solver.

use continuum::chute::{ChuteProblem, critical_length, solve_chute};
use continuum::periodic::{periodic_inversion, suppression_frequency};
use continuum::theory::ChuteTheory;
use continuum::{
    FlowProfile, Mixture, Model, Problem, SegregationMeasure, SolverOptions, solve_bins,
};

const H: f64 = 0.03;
const NB: usize = 20;

fn mixture() -> Mixture {
    Mixture {
        d_small: 0.002,
        d_large: 0.004,
    }
}

fn opts() -> SolverOptions {
    SolverOptions {
        cells_per_bin: 2,
        extrapolate: false,
        rtol: 1e-7,
        atol: 1e-9,
        ..SolverOptions::default()
    }
}

fn section(c: f64) -> Problem {
    Problem::well_mixed(mixture(), FlowProfile::uniform(H, NB, 20.0), c)
}

#[test]
fn plug_flow_chute_is_the_transient_at_t_equal_x_over_u() {
    let u = 0.8;
    let chute = ChuteProblem {
        section: section(0.5),
        velocity: vec![u; NB],
    };
    let model = Model::from_names(&["saturation"]).unwrap();
    let xs = [8.0, 40.0, 160.0];
    let sol = solve_chute(
        &model,
        &[3.0],
        &chute,
        &xs,
        SegregationMeasure::Intensity,
        &opts(),
    )
    .unwrap();
    let times: Vec<f64> = xs.iter().map(|x| x / u).collect();
    let tr = solve_bins(&model, &[3.0], &chute.section, &times, &opts()).unwrap();
    for (a, b) in sol.c.iter().zip(&tr.c) {
        for (p, q) in a.iter().zip(b) {
            assert!((p - q).abs() < 1e-5, "{p} vs {q}");
        }
    }
    assert!(sol.measure[0] < sol.measure[1] && sol.measure[1] < sol.measure[2]);
    assert!((sol.measure[2] - sol.developed_measure[0]).abs() < 0.05);
}

#[test]
fn critical_length_scales_with_the_velocity_and_conserves_flux() {
    let model = Model::from_names(&["asymmetric"]).unwrap();
    let p = [2.0, 2.1];
    // Linear velocity profile v = gamma_dot y with a slip velocity at the base.
    let flow = FlowProfile::uniform(H, NB, 20.0);
    let v: Vec<f64> = flow.y.iter().map(|y| 0.05 + 20.0 * y).collect();
    let chute = ChuteProblem {
        section: Problem::well_mixed(mixture(), flow, 0.5),
        velocity: v.clone(),
    };
    let l1 = critical_length(
        &model,
        &p,
        &chute,
        SegregationMeasure::Intensity,
        0.9,
        &opts(),
    )
    .unwrap();
    let fast = ChuteProblem {
        velocity: v.iter().map(|x| 2.0 * x).collect(),
        ..chute.clone()
    };
    let l2 = critical_length(
        &model,
        &p,
        &fast,
        SegregationMeasure::Intensity,
        0.9,
        &opts(),
    )
    .unwrap();
    assert!(l1.length > 0.0);
    assert!(
        (l2.length / l1.length - 2.0).abs() < 1e-3,
        "{} {}",
        l1.length,
        l2.length
    );
    // The measure at L_crit is the fraction of the developed value asked for.
    let sol = solve_chute(
        &model,
        &p,
        &chute,
        &[l1.length],
        SegregationMeasure::Intensity,
        &opts(),
    )
    .unwrap();
    assert!(
        (sol.measure[0] / l1.developed - 0.9).abs() < 1e-3,
        "{}",
        sol.measure[0] / l1.developed
    );
    // Theory (eq. 4.9 with the mean velocity) for comparison; the model counts the time to
    // segregate across the whole layer, the theory across one particle radius.
    let th = ChuteTheory {
        beta: 2.0,
        alpha: 2.1,
        c: 0.5,
        dbar: 0.5,
        gamma_dot: 20.0,
    };
    let l_theory = th.critical_length_from_velocity(chute.u_avg()).unwrap();
    println!(
        "L_crit model (90% of developed IS) = {:.4} m, theory eq. 4.9 = {l_theory:.4} m",
        l1.length
    );
}

#[test]
fn fast_inversion_suppresses_segregation() {
    let model = Model::linear();
    // A thin layer (8 bins, 12 mm): the periodic regime is reached within a few diffusion times.
    let problem = Problem::well_mixed(mixture(), FlowProfile::uniform(0.012, 8, 20.0), 0.5);
    let m = SegregationMeasure::Intensity;
    let slow = periodic_inversion(&model, &[2.5], &problem, 0.001, m, &opts()).unwrap();
    let mid = periodic_inversion(&model, &[2.5], &problem, 0.05, m, &opts()).unwrap();
    let fast = periodic_inversion(&model, &[2.5], &problem, 2.0, m, &opts()).unwrap();
    println!(
        "IS: f=0.001 {:.4}, f=0.05 {:.4}, f=2 {:.4}",
        slow.mean_measure, mid.mean_measure, fast.mean_measure
    );
    assert!(slow.converged && mid.converged && fast.converged);
    assert!(slow.mean_measure > mid.mean_measure && mid.mean_measure > fast.mean_measure);
    assert!(fast.mean_measure < 0.1 * slow.mean_measure);
    let s = suppression_frequency(&model, &[2.5], &problem, m, 0.5, 1e-3, 2.0, &opts()).unwrap();
    let f_crit = ChuteTheory {
        beta: 2.5,
        alpha: 0.0,
        c: 0.5,
        dbar: 0.5,
        gamma_dot: 20.0,
    }
    .critical_frequency()
    .unwrap();
    println!(
        "suppression (IS < 50% of unforced {:.4}) above f = {:.4} Hz; theory f_crit = {f_crit:.4} Hz",
        s.unforced, s.frequency
    );
    assert!(s.frequency > 1e-3 && s.frequency < 2.0);
    // At the found frequency the response is at the threshold.
    let at = periodic_inversion(&model, &[2.5], &problem, s.frequency * 1.01, m, &opts()).unwrap();
    assert!(at.mean_measure <= 0.5 * s.unforced * 1.01);
}
