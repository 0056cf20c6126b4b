//! Add your own effect to the segregation model.
//!
//! Two user effects, combined with the library's `saturation`:
//!
//! - `overburden`: segregation grows with depth, `w` multiplied by `1 + kappa (1 - y/H)`
//!   (a pressure-dependent percolation rate); `kappa` free, analytic derivative (zero: the
//!   factor does not depend on `c`, so the effect declares itself linear).
//! - `collisional_lift`: an extra upward flux `F_x = lambda D0 c (1 - c) / R1` of small
//!   particles (a crude stand-in for a collisional lift); `lambda` free. Only the value is
//!   given: the solver's Newton Jacobian uses the trait's finite-difference fallback.
//!
//! Run with `cargo run --release -p segflow-continuum --example custom_effect`.

use continuum::{
    Effect, FlowProfile, Mixture, Model, ParamSpec, Problem, Site, SolverOptions, solve_bins,
};

/// `w -> w (1 + kappa (1 - y/H))`.
#[derive(Debug)]
struct Overburden;

impl Effect for Overburden {
    fn name(&self) -> &str {
        "overburden"
    }
    fn explanation(&self) -> &str {
        "segregation is faster deeper in the layer, where the overburden pressure opens more voids"
    }
    fn params(&self) -> Vec<ParamSpec> {
        vec![ParamSpec::new(
            "kappa",
            0.5,
            -0.9,
            10.0,
            false,
            "depth gradient of the segregation velocity (dimensionless)",
        )]
    }
    fn is_linear(&self) -> bool {
        true
    }
    fn velocity_factor(&self, p: &[f64], s: &Site, _c: f64) -> f64 {
        1.0 + p[0] * (1.0 - s.y / s.height)
    }
    fn velocity_factor_dc(&self, _p: &[f64], _s: &Site, _c: f64) -> f64 {
        0.0
    }
}

/// `F_x = lambda D0 c (1 - c) / R1` (m/s, upward).
#[derive(Debug)]
struct CollisionalLift;

impl Effect for CollisionalLift {
    fn name(&self) -> &str {
        "collisional_lift"
    }
    fn explanation(&self) -> &str {
        "an upward flux of small particles proportional to the local mixing c (1 - c)"
    }
    fn params(&self) -> Vec<ParamSpec> {
        vec![ParamSpec::new(
            "lambda",
            0.1,
            0.0,
            10.0,
            false,
            "strength of the lift relative to D0/R1 (dimensionless)",
        )]
    }
    fn flux(&self, p: &[f64], s: &Site, c: f64, _dcdy: f64) -> f64 {
        p[0] * s.d0 * c * (1.0 - c) / s.r1
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let model = Model::from_names(&["saturation"])?
        .with_effect(Box::new(Overburden))?
        .with_effect(Box::new(CollisionalLift))?;
    println!("effects: {:?}", model.effect_names());
    for p in model.param_specs() {
        println!(
            "  {:<7} default {:<6} in [{}, {}]  {}",
            p.name, p.default, p.lower, p.upper, p.description
        );
    }
    let mixture = Mixture {
        d_small: 0.002,
        d_large: 0.004,
    };
    let problem = Problem::well_mixed(mixture, FlowProfile::uniform(0.03, 20, 20.0), 0.5);
    let times = [0.0, 60.0, 240.0];
    let params = [3.0, 0.5, 0.5]; // beta, kappa, lambda
    let sol = solve_bins(&model, &params, &problem, &times, &SolverOptions::default())?;
    let base = solve_bins(
        &Model::from_names(&["saturation"])?,
        &[3.0],
        &problem,
        &times,
        &SolverOptions::default(),
    )?;
    println!("bin  y (mm)   c(240 s) with user effects   saturation only");
    for (j, y) in problem.flow.y.iter().enumerate() {
        println!(
            "{j:>3}  {:>6.2}   {:>10.6}                   {:>10.6}",
            y * 1e3,
            sol.c[2][j],
            base.c[2][j]
        );
    }
    println!(
        "steps {}, Newton iterations {}, left [0, 1]: {}",
        sol.steps, sol.newton_iterations, sol.left_unit_interval
    );
    Ok(())
}
