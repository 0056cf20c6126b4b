//! The measured flow as a function of time (`Problem::flow_history`).
//!
//! With a flow whose shear rate is `s(t) g(y)` everywhere, `D0` and the segregation velocity
//! scale with `s(t)` and every effect of the model sees the same shape `g(y) / gbar`, so the
//! solution is the constant-flow solution at the sheared time `tau(t) = int_0^t s dt'`. A
//! linear ramp is integrated exactly by the midpoint pieces, so this holds to the solver's
//! tolerance.

use continuum::{FlowHistory, FlowProfile, Mixture, Model, Problem, SolverOptions, solve_bins};

const H: f64 = 0.02;
const NB: usize = 10;

fn problem() -> Problem {
    let mut flow = FlowProfile::uniform(H, NB, 20.0);
    // A shear rate falling with height, so local-shear effects are exercised.
    flow.gamma_dot = flow.y.iter().map(|y| 30.0 - 15.0 * y / H).collect();
    let mix = Mixture {
        d_small: 0.002,
        d_large: 0.004,
    };
    Problem::well_mixed(mix, flow, 0.5)
}

fn scaled(p: &Problem, s: f64) -> Vec<f64> {
    p.flow.gamma_dot.iter().map(|g| s * g).collect()
}

#[test]
fn a_doubled_shear_rate_runs_the_clock_twice_as_fast() {
    let model =
        Model::from_names(&["asymmetric", "saturation", "local_shear_segregation"]).unwrap();
    let params = [1.5, 2.0];
    let base = problem();
    let mut fast = base.clone();
    fast.flow_history = Some(FlowHistory {
        times: vec![0.0, 100.0],
        gamma_dot: vec![scaled(&base, 2.0), scaled(&base, 2.0)],
        temperature: None,
        diffusivity: None,
        pressure: None,
        pieces: 3,
    });
    let opts = SolverOptions::default();
    let a = solve_bins(&model, &params, &fast, &[1.0, 3.0], &opts).unwrap();
    let b = solve_bins(&model, &params, &base, &[2.0, 6.0], &opts).unwrap();
    for (x, y) in a.c.iter().flatten().zip(b.c.iter().flatten()) {
        assert!((x - y).abs() < 2e-5, "{x} vs {y}");
    }
}

#[test]
fn a_spin_up_ramp_is_the_constant_flow_at_the_sheared_time() {
    let model = Model::from_names(&["asymmetric"]).unwrap();
    let params = [3.0, 1.0];
    let base = problem();
    // s(t) rises linearly from 0.1 at t = 0 to 1 at t = 2 s, then stays.
    let mut ramp = base.clone();
    ramp.flow_history = Some(FlowHistory {
        times: vec![0.0, 2.0],
        gamma_dot: vec![scaled(&base, 0.1), scaled(&base, 1.0)],
        temperature: None,
        diffusivity: None,
        pressure: None,
        pieces: 4,
    });
    let opts = SolverOptions::default();
    let t = [1.0, 2.0, 4.0];
    // tau = 0.1 t + 0.45 t^2 / 2 up to 2 s, then 1.1 + (t - 2).
    let tau = [0.1 + 0.225, 0.2 + 0.9, 1.1 + 2.0];
    let a = solve_bins(&model, &params, &ramp, &t, &opts).unwrap();
    let b = solve_bins(&model, &params, &base, &tau, &opts).unwrap();
    let mut moved = 0.0f64;
    for ((x, y), c0) in
        a.c.iter()
            .flatten()
            .zip(b.c.iter().flatten())
            .zip(std::iter::repeat(0.5))
    {
        assert!((x - y).abs() < 2e-5, "{x} vs {y}");
        moved = moved.max((x - c0).abs());
    }
    assert!(moved > 0.05, "the test must segregate visibly ({moved})");
    // The time-mean flow gives a different answer: the history matters.
    let mean = solve_bins(&model, &params, &base, &t, &opts).unwrap();
    let d = mean
        .c
        .iter()
        .flatten()
        .zip(a.c.iter().flatten())
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    assert!(d > 0.01, "{d}");
}

#[test]
fn a_bad_history_is_refused_with_its_field() {
    let model = Model::from_names(&["asymmetric"]).unwrap();
    let base = problem();
    let mut p = base.clone();
    p.flow_history = Some(FlowHistory {
        times: vec![0.0, 1.0],
        gamma_dot: vec![scaled(&base, 1.0)],
        temperature: None,
        diffusivity: None,
        pressure: None,
        pieces: 4,
    });
    let e = solve_bins(&model, &[1.0, 1.0], &p, &[1.0], &SolverOptions::default()).unwrap_err();
    assert!(e.to_string().contains("flow_history.gamma_dot"), "{e}");
}
