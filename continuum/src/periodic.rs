//! Periodic flow inversion: the 1D model with the concentration profile flipped
//! `y -> H - y` once every period `1/f` (the flowing layer turned over, as a baffle or a
//! chute-to-chute transfer does). The hypothesis of sections 3.2 and 4.2 of the source:
//! forcing faster than `f_crit = 1/t_S` suppresses segregation.
//!
//! [`periodic_inversion`] integrates until the state at the end of a period repeats (the
//! periodic regime) and reports the segregation measure averaged over one period;
//! [`suppression_frequency`] finds the forcing frequency above which that asymptotic
//! measure stays below a fraction of the unforced (steady) value.

use crate::measure::SegregationMeasure;
use crate::model::Model;
use crate::solve::{
    Integrator, Problem, SolveError, SolverOptions, Stepper, bin_averages, cells_from_bins,
    discretise, solve_steady,
};

/// The asymptotic (periodic-regime) response to inversion at one frequency.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct PeriodicResponse {
    /// Forcing frequency `f` (1/s): one inversion every `1/f` seconds.
    pub frequency: f64,
    /// The measure averaged over two periods of the periodic regime (32 samples).
    pub mean_measure: f64,
    /// Its largest sample over that period.
    pub max_measure: f64,
    /// Periods integrated.
    pub periods: usize,
    /// Whether the end-of-period measure settled before the time cap (see
    /// [`periodic_inversion`]).
    pub converged: bool,
}

/// The frequency scan of [`suppression_frequency`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Suppression {
    /// The frequency (1/s) above which the asymptotic mean measure is below
    /// `fraction * unforced`.
    pub frequency: f64,
    /// The measure of the unforced steady state.
    pub unforced: f64,
    /// The fraction asked for.
    pub fraction: f64,
    /// Every frequency evaluated, in the order evaluated.
    pub scan: Vec<PeriodicResponse>,
}

fn relaxation_time(disc: &crate::flux::Discretisation, height: f64) -> f64 {
    // Slowest decay rate of drift-diffusion with zero-flux walls: D (pi/H)^2 + w^2 / (4 D).
    let d = disc.d0;
    let w = disc.w0 * disc.beta.abs();
    1.0 / (d * (std::f64::consts::PI / height).powi(2) + w * w / (4.0 * d))
}

/// The periodic regime of the model under inversion at `frequency` (1/s), from
/// `problem.c_initial`. Integrates whole periods until the end-of-period measure settles
/// (the mean over two successive periods changes by less than `1e-6 + 1e-4 m`, twice) or the
/// time cap `max(40 t_relax, 10 H^2/(pi^2 D0), 20/f)` is reached, `t_relax` the slowest
/// relaxation time of the unforced drift-diffusion operator. Under forcing the slowest mode
/// of the period map alternates in sign and relaxes on the diffusion time `H^2/(pi^2 D0)`.
pub fn periodic_inversion(
    model: &Model,
    params: &[f64],
    problem: &Problem,
    frequency: f64,
    measure: SegregationMeasure,
    opts: &SolverOptions,
) -> Result<PeriodicResponse, SolveError> {
    if !(frequency.is_finite() && frequency > 0.0) {
        return Err(SolveError::InvalidInput {
            field: "frequency".into(),
            value: frequency,
            allowed: "finite and > 0 (1/s)".into(),
        });
    }
    let opts = SolverOptions {
        extrapolate: false,
        ..opts.clone()
    };
    let disc = discretise(model, params, problem, &opts)?;
    let k = opts.cells_per_bin;
    let period = 1.0 / frequency;
    let big_h = problem.flow.height;
    let t_diffusion = big_h * big_h / (std::f64::consts::PI.powi(2) * disc.d0);
    let t_cap = (40.0 * relaxation_time(&disc, big_h))
        .max(10.0 * t_diffusion)
        .max(20.0 * period);
    let max_periods = ((t_cap / period).ceil() as usize).clamp(20, 200_000);
    let c0 = cells_from_bins(&problem.c_initial, k);
    let mut ig = Integrator::new(Stepper::new(disc, &opts), c0, &opts)?;
    let mut flipped = ig.c.clone();
    let mut periods = 0;
    let mut converged = false;
    let mut prev_m = f64::NAN;
    let mut prev_pair = f64::INFINITY;
    let mut settled = 0;
    while periods < max_periods {
        let t_end = (periods + 1) as f64 * period;
        ig.advance_to(t_end)?;
        periods += 1;
        let m = measure.of(&bin_averages(&ig.c, k));
        if periods % 2 == 0 {
            // The slowest mode of the period map alternates in sign: judge the mean of two
            // successive periods.
            let pair = 0.5 * (m + prev_m);
            if (pair - prev_pair).abs() <= 1e-6 + 1e-4 * pair {
                settled += 1;
            } else {
                settled = 0;
            }
            prev_pair = pair;
        }
        prev_m = m;
        for (dst, src) in flipped.iter_mut().zip(ig.c.iter().rev()) {
            *dst = *src;
        }
        ig.reset_state(&flipped)?;
        if settled >= 2 {
            converged = true;
            break;
        }
    }
    // Two more periods (the orientation alternates), sampled.
    let t0 = ig.t;
    let mut sum = 0.0;
    let mut max = 0.0f64;
    let samples = 16;
    for p in 0..2 {
        let start = t0 + p as f64 * period;
        for s in 1..=samples {
            ig.advance_to(start + s as f64 * period / samples as f64)?;
            let v = measure.of(&bin_averages(&ig.c, k));
            sum += v;
            max = max.max(v);
        }
        for (dst, src) in flipped.iter_mut().zip(ig.c.iter().rev()) {
            *dst = *src;
        }
        ig.reset_state(&flipped)?;
    }
    Ok(PeriodicResponse {
        frequency,
        mean_measure: sum / (2 * samples) as f64,
        max_measure: max,
        periods,
        converged,
    })
}

/// The forcing frequency above which the asymptotic mean measure stays below
/// `fraction * unforced`, found by bisection in `ln f` within `[f_lo, f_hi]` (1/s) to a
/// relative precision of `1e-3` (the response decreases with frequency).
#[allow(clippy::too_many_arguments)]
pub fn suppression_frequency(
    model: &Model,
    params: &[f64],
    problem: &Problem,
    measure: SegregationMeasure,
    fraction: f64,
    f_lo: f64,
    f_hi: f64,
    opts: &SolverOptions,
) -> Result<Suppression, SolveError> {
    if !(fraction > 0.0 && fraction < 1.0) {
        return Err(SolveError::InvalidInput {
            field: "fraction".into(),
            value: fraction,
            allowed: "(0, 1)".into(),
        });
    }
    if !(f_lo > 0.0 && f_hi > f_lo && f_hi.is_finite()) {
        return Err(SolveError::InvalidInput {
            field: "f_hi".into(),
            value: f_hi,
            allowed: "finite, > f_lo > 0 (1/s)".into(),
        });
    }
    let steady = solve_steady(model, params, problem, &opts.clone())?;
    let unforced = measure.of(&steady.c_bins);
    let target = fraction * unforced;
    let mut scan = Vec::new();
    let mut eval = |f: f64| -> Result<f64, SolveError> {
        let r = periodic_inversion(model, params, problem, f, measure, opts)?;
        scan.push(r);
        Ok(r.mean_measure)
    };
    let (mut lo, mut hi) = (f_lo, f_hi);
    if eval(hi)? > target {
        return Err(SolveError::InvalidInput {
            field: "f_hi".into(),
            value: f_hi,
            allowed: "a frequency at which segregation is suppressed (raise f_hi)".into(),
        });
    }
    if eval(lo)? <= target {
        return Err(SolveError::InvalidInput {
            field: "f_lo".into(),
            value: f_lo,
            allowed: "a frequency at which the flow still segregates (lower f_lo)".into(),
        });
    }
    while hi / lo > 1.001 {
        let mid = (lo * hi).sqrt();
        if eval(mid)? <= target {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Ok(Suppression {
        frequency: (lo * hi).sqrt(),
        unforced,
        fraction,
        scan,
    })
}
