//! The 1D transient solver: finite volumes in `y`, TR-BDF2 in time with Newton iterations.
//!
//! - Space: `cells_per_bin` equal cells per measurement bin, so bin averages are exact sums of
//!   cell values; exponentially fitted face fluxes ([`crate::flux`]); zero flux at the base
//!   and the free surface, so mass is conserved to rounding.
//! - Time: TR-BDF2 (Bank et al. 1985; Hosea & Shampine 1996), an L-stable one-step method of
//!   order 2: a trapezoidal stage to `t + gamma h` and a BDF2 stage to `t + h`,
//!   `gamma = 2 - sqrt(2)`; both stages share the Newton matrix `I - (gamma/2) h J`. The local
//!   error is estimated from the three stage derivatives (filtered by that matrix, as
//!   Hosea & Shampine advise for stiff problems) and controls the step size. Every Newton
//!   iteration uses the analytic tridiagonal Jacobian and an O(n) Thomas solve; a linear model
//!   takes exactly one iteration per stage.
//! - Output: the integrator steps exactly onto every requested time.
//!
//! Files: [`discretisation`] (validation of the inputs, the grid and the face sites),
//! [`schemes`] (the time schemes: ESDIRK4 and TR-BDF2 with Newton, the step-size control),
//! [`steady`] (the steady state by pseudo-transient continuation); this file holds the
//! inputs, options, solutions, errors and the transient drivers.

mod discretisation;
mod schemes;
mod steady;

use discretisation::resolve_k_d;
pub(crate) use discretisation::{discretise, flow_sites};
pub use schemes::TimeScheme;
pub(crate) use schemes::{Integrator, Stepper};
pub use steady::solve_steady;
pub(crate) use steady::steady_from;

use crate::flux::{FluxFailure, FluxScheme};
use crate::model::{DEFAULT_K_D, FlowProfile, Mixture, Model, ModelError};

/// Deviation beyond `[0, 1]` that counts as leaving the unit interval (rounding below it is
/// not flagged).
pub const UNIT_INTERVAL_SLACK: f64 = 1e-9;

/// One solve's inputs besides the model and its parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    /// The mixture.
    pub mixture: Mixture,
    /// The flow profile (depth, bins, shear rate, optional temperature).
    pub flow: FlowProfile,
    /// Bin averages of `c` at `t = 0`, one per bin of `flow`.
    pub c_initial: Vec<f64>,
    /// `k_D` in `D0 = k_D R1^2 gbar` (default 0.01); the `diffusion_scale` effect overrides it.
    pub k_d: f64,
    /// The measured flow as a function of time ([`FlowHistory`]); `None` (default): the flow
    /// is `flow` at all times.
    pub flow_history: Option<FlowHistory>,
}

/// Measured flow profiles as a function of time: the shear rate (and temperature) of every
/// bin at a sequence of times, used instead of one time-mean profile so that a spin-up or a
/// drifting flow is not misread as segregation physics.
///
/// Between the history times the flow is the linear interpolation in `t` of the two
/// neighbouring profiles (held constant before the first and after the last). The solver
/// applies it piecewise constant: every interval between history times is cut into `pieces`
/// equal pieces, each with the interpolated flow at its midpoint (the midpoint rule of the
/// interpolated flow, second order in `1 / pieces`); `gbar`, and with it `D0 = k_D R1^2 gbar`
/// and the segregation velocity scale, is the depth mean at that time. The integrator
/// stops on every piece boundary and keeps its step size across it.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FlowHistory {
    /// Times (s, counted like the solve's times), ascending.
    pub times: Vec<f64>,
    /// Shear rate `[time][bin]` at the flow profile's bin centres (1/s), each `> 0`.
    pub gamma_dot: Vec<Vec<f64>>,
    /// Granular temperature `[time][bin]` (m^2/s^2), when measured.
    pub temperature: Option<Vec<Vec<f64>>>,
    /// Measured diffusivity `[time][bin]` (m^2/s), when measured (`measured_diffusion`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diffusivity: Option<Vec<Vec<f64>>>,
    /// Measured pressure `[time][bin]` (Pa, `>= 0`), when measured (`measured_pressure`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pressure: Option<Vec<Vec<f64>>>,
    /// Piecewise-constant pieces per interval between history times (>= 1, default 4).
    pub pieces: usize,
}

impl FlowHistory {
    /// The flow at time `t` on the bins of `base` (linear in `t`, constant beyond the ends).
    pub fn at(&self, base: &FlowProfile, t: f64) -> FlowProfile {
        let n = self.times.len();
        let (i, j, w) = if n == 0 || t <= self.times[0] {
            (0, 0, 0.0)
        } else if t >= self.times[n - 1] {
            (n - 1, n - 1, 0.0)
        } else {
            let j = self.times.partition_point(|&x| x <= t);
            let (a, b) = (self.times[j - 1], self.times[j]);
            (j - 1, j, if b > a { (t - a) / (b - a) } else { 0.0 })
        };
        let mix = |v: &[Vec<f64>]| -> Vec<f64> {
            v[i].iter()
                .zip(&v[j])
                .map(|(a, b)| a + w * (b - a))
                .collect()
        };
        FlowProfile {
            height: base.height,
            y: base.y.clone(),
            gamma_dot: mix(&self.gamma_dot),
            temperature: match (&self.temperature, &base.temperature) {
                (Some(tt), _) => Some(mix(tt)),
                (None, t0) => t0.clone(),
            },
            diffusivity: match (&self.diffusivity, &base.diffusivity) {
                (Some(dd), _) => Some(mix(dd)),
                (None, d0) => d0.clone(),
            },
            pressure: match (&self.pressure, &base.pressure) {
                (Some(pp), _) => Some(mix(pp)),
                (None, p0) => p0.clone(),
            },
        }
    }

    /// Checks the history against a flow profile of `nbins` bins.
    pub fn validate(&self, nbins: usize) -> Result<(), SolveError> {
        if self.times.is_empty() {
            return Err(invalid("flow_history.times", 0.0, "at least one time"));
        }
        if self.pieces == 0 {
            return Err(invalid("flow_history.pieces", 0.0, ">= 1"));
        }
        let mut prev = f64::NEG_INFINITY;
        for (k, &t) in self.times.iter().enumerate() {
            if !(t.is_finite() && t > prev) {
                return Err(invalid(
                    &format!("flow_history.times[{k}]"),
                    t,
                    "finite and increasing",
                ));
            }
            prev = t;
        }
        let check = |name: &str, v: &[Vec<f64>], zero_ok: bool| -> Result<(), SolveError> {
            if v.len() != self.times.len() {
                return Err(ModelError::LengthMismatch {
                    field: format!("flow_history.{name}"),
                    expected: self.times.len(),
                    got: v.len(),
                }
                .into());
            }
            for (k, row) in v.iter().enumerate() {
                if row.len() != nbins {
                    return Err(ModelError::LengthMismatch {
                        field: format!("flow_history.{name}[{k}]"),
                        expected: nbins,
                        got: row.len(),
                    }
                    .into());
                }
                for (b, &x) in row.iter().enumerate() {
                    if !(x.is_finite() && (x > 0.0 || (zero_ok && x == 0.0))) {
                        return Err(invalid(
                            &format!("flow_history.{name}[{k}][{b}]"),
                            x,
                            if zero_ok {
                                "finite and >= 0"
                            } else {
                                "finite and > 0"
                            },
                        ));
                    }
                }
            }
            Ok(())
        };
        check("gamma_dot", &self.gamma_dot, false)?;
        if let Some(t) = &self.temperature {
            check("temperature", t, false)?;
        }
        if let Some(d) = &self.diffusivity {
            check("diffusivity", d, false)?;
        }
        if let Some(p) = &self.pressure {
            check("pressure", p, true)?;
        }
        Ok(())
    }

    /// Piece boundaries in `(0, t_end)` (ascending).
    fn boundaries(&self, t_end: f64) -> Vec<f64> {
        let mut b = Vec::new();
        let first = self.times[0];
        if first > 0.0 && first < t_end {
            b.push(first);
        }
        for w in self.times.windows(2) {
            for k in 0..self.pieces {
                let t = w[0] + (w[1] - w[0]) * k as f64 / self.pieces as f64;
                if t > 0.0 && t < t_end && b.last().is_none_or(|&l| t > l) {
                    b.push(t);
                }
            }
        }
        let last = *self.times.last().expect("validated: not empty");
        if last > 0.0 && last < t_end && b.last().is_none_or(|&l| last > l) {
            b.push(last);
        }
        b
    }
}

impl Problem {
    /// A problem with the seed's `k_D = 0.01`.
    pub fn new(mixture: Mixture, flow: FlowProfile, c_initial: Vec<f64>) -> Problem {
        Problem {
            mixture,
            flow,
            c_initial,
            k_d: DEFAULT_K_D,
            flow_history: None,
        }
    }

    /// A well-mixed start: `c = c_mean` in every bin.
    pub fn well_mixed(mixture: Mixture, flow: FlowProfile, c_mean: f64) -> Problem {
        let n = flow.nbins();
        Problem::new(mixture, flow, vec![c_mean; n])
    }
}

/// Options of the 1D solver. The defaults come from the grid- and time-convergence study in
/// docs/validation.md (section "Continuum solver").
#[derive(Debug, Clone, PartialEq)]
pub struct SolverOptions {
    /// Cells per measurement bin (>= 1).
    pub cells_per_bin: usize,
    /// Relative tolerance of the local time-step error.
    pub rtol: f64,
    /// Absolute tolerance of the local time-step error (units of `c`).
    pub atol: f64,
    /// Fixed time step (s) instead of error control (for convergence studies).
    pub fixed_step: Option<f64>,
    /// First step (s); `None` chooses it from the initial rate of change.
    pub initial_step: Option<f64>,
    /// Largest step (s).
    pub max_step: f64,
    /// Largest number of attempted steps before giving up.
    pub max_steps: usize,
    /// Newton iterations allowed per stage before the step is retried smaller.
    pub max_newton_iterations: usize,
    /// Newton convergence threshold, in units of the error tolerance.
    pub newton_tol: f64,
    /// Face-flux scheme.
    pub scheme: FluxScheme,
    /// Time-integration scheme.
    pub time_scheme: TimeScheme,
    /// Richardson extrapolation in the cell size: solve on `cells_per_bin` and on twice as
    /// many cells and combine the bin averages as `(4 c_fine - c_coarse) / 3`, which removes
    /// the `O(h^2)` error term of the finite-volume scheme (fourth order observed, see
    /// docs/validation.md). Both solutions conserve mass, so the combination does too.
    pub extrapolate: bool,
}

impl Default for SolverOptions {
    fn default() -> SolverOptions {
        SolverOptions {
            cells_per_bin: 5,
            rtol: 3e-5,
            atol: 3e-7,
            fixed_step: None,
            initial_step: None,
            max_step: f64::INFINITY,
            max_steps: 1_000_000,
            max_newton_iterations: 10,
            newton_tol: 0.03,
            scheme: FluxScheme::ExponentialFitting,
            time_scheme: TimeScheme::Esdirk4,
            extrapolate: true,
        }
    }
}

/// Bin averages of `c` at the requested times, with run statistics.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct BinSolution {
    /// The requested output times (s).
    pub times: Vec<f64>,
    /// `c[time index][bin]`: bin averages.
    pub c: Vec<Vec<f64>>,
    /// Smallest cell value met over the run (all accepted steps).
    pub min_c: f64,
    /// Largest cell value met over the run.
    pub max_c: f64,
    /// Whether the profile left `[0, 1]` anywhere (by more than [`UNIT_INTERVAL_SLACK`]):
    /// flagged, not hidden (the `linear` flux does not vanish at `c = 1`).
    pub left_unit_interval: bool,
    /// Accepted time steps.
    pub steps: usize,
    /// Rejected step attempts (error too large or Newton not converged).
    pub rejected_steps: usize,
    /// Newton iterations over all stages.
    pub newton_iterations: usize,
}

/// Cell values at the requested times, with run statistics.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CellSolution {
    /// Cell centres (m).
    pub y: Vec<f64>,
    /// The requested output times (s).
    pub times: Vec<f64>,
    /// `c[time index][cell]`.
    pub c: Vec<Vec<f64>>,
    /// Statistics as in [`BinSolution`] (its `c` field empty).
    pub stats: BinSolution,
}

/// The steady state of the 1D model.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SteadySolution {
    /// Cell centres (m).
    pub y: Vec<f64>,
    /// Cell values.
    pub c_cells: Vec<f64>,
    /// Bin averages.
    pub c_bins: Vec<f64>,
    /// Pseudo-time steps taken.
    pub steps: usize,
    /// Newton iterations.
    pub newton_iterations: usize,
}

/// Errors of the solvers.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SolveError {
    /// Invalid mixture or flow profile.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// Wrong number of parameters.
    #[error("expected {expected} parameters ({names}), got {got}")]
    ParamCount {
        /// Number the model declares.
        expected: usize,
        /// Their names, comma-separated.
        names: String,
        /// Number given.
        got: usize,
    },
    /// A parameter outside its hard bounds (or not finite).
    #[error("parameter {name} = {value} outside its allowed range [{lower}, {upper}]")]
    ParamOutOfRange {
        /// Parameter name.
        name: String,
        /// Value given.
        value: f64,
        /// Lower bound.
        lower: f64,
        /// Upper bound.
        upper: f64,
    },
    /// The model needs a temperature profile the flow profile lacks.
    #[error(
        "effect `{effect}` needs a granular-temperature profile (column T), the flow profile has none"
    )]
    MissingTemperature {
        /// The effect that needs it.
        effect: String,
    },
    /// The model needs a measured diffusivity profile the flow profile lacks.
    #[error(
        "effect `{effect}` needs a measured diffusivity profile (dataset column D_msd), the flow          profile has none"
    )]
    MissingDiffusivity {
        /// The effect that needs it.
        effect: String,
    },
    /// The model needs a measured pressure profile the flow profile lacks.
    #[error(
        "effect `{effect}` needs a measured pressure profile (dataset column p), the flow \
         profile has none"
    )]
    MissingPressure {
        /// The effect that needs it.
        effect: String,
    },
    /// An invalid solver option or input value.
    #[error("invalid {field} = {value}: allowed {allowed}")]
    InvalidInput {
        /// Field name.
        field: String,
        /// Offending value.
        value: f64,
        /// Allowed range.
        allowed: String,
    },
    /// The diffusivity became zero or negative.
    #[error("diffusivity D = {value} m^2/s at y = {y} m is not positive")]
    NonPositiveDiffusivity {
        /// Height of the face (m).
        y: f64,
        /// Value (m^2/s).
        value: f64,
    },
    /// The solution became non-finite.
    #[error("solution became non-finite at t = {t} s (y = {y} m)")]
    NonFinite {
        /// Time (s).
        t: f64,
        /// Height (m).
        y: f64,
    },
    /// The step size fell below the resolvable minimum.
    #[error("time step {h} s too small at t = {t} s (Newton or error control failing)")]
    StepTooSmall {
        /// Time (s).
        t: f64,
        /// Step (s).
        h: f64,
    },
    /// The step budget is spent.
    #[error("more than {max_steps} steps needed (reached t = {t} s)")]
    TooManySteps {
        /// The budget.
        max_steps: usize,
        /// Time reached (s).
        t: f64,
    },
    /// A fixed-step run whose Newton iteration did not converge.
    #[error("Newton iteration did not converge with the fixed step {h} s at t = {t} s")]
    NewtonFailed {
        /// Time (s).
        t: f64,
        /// Step (s).
        h: f64,
    },
}

pub(crate) fn flux_error(f: FluxFailure, t: f64) -> SolveError {
    match f {
        FluxFailure::NonPositiveDiffusivity { y, value } => {
            SolveError::NonPositiveDiffusivity { y, value }
        }
        FluxFailure::NonFinite { y } => SolveError::NonFinite { t, y },
    }
}

fn invalid(field: &str, value: f64, allowed: &str) -> SolveError {
    SolveError::InvalidInput {
        field: field.to_string(),
        value,
        allowed: allowed.to_string(),
    }
}

fn check_times(times: &[f64]) -> Result<(), SolveError> {
    let mut prev = 0.0;
    for (k, &t) in times.iter().enumerate() {
        if !(t.is_finite() && t >= prev) {
            return Err(invalid(
                &format!("times[{k}]"),
                t,
                &format!("finite, >= 0 and >= the previous time ({prev} s)"),
            ));
        }
        prev = t;
    }
    Ok(())
}

/// Cell values from bin averages: each bin's value in each of its cells.
pub(crate) fn cells_from_bins(bins: &[f64], k: usize) -> Vec<f64> {
    bins.iter()
        .flat_map(|&v| std::iter::repeat_n(v, k))
        .collect()
}

/// Bin averages from cell values (`k` cells per bin, summed in a fixed order).
pub fn bin_averages(cells: &[f64], k: usize) -> Vec<f64> {
    cells
        .chunks(k)
        .map(|ch| ch.iter().sum::<f64>() / k as f64)
        .collect()
}

/// Solves the model and returns cell values at `times` (ascending, `>= 0`; `t = 0` gives the
/// initial cells).
pub fn solve_cells(
    model: &Model,
    params: &[f64],
    problem: &Problem,
    times: &[f64],
    opts: &SolverOptions,
) -> Result<CellSolution, SolveError> {
    check_times(times)?;
    let t_end = times.last().copied().unwrap_or(0.0);
    // With a measured flow history: the piece boundaries, and the flow of the first piece.
    let (bounds, first_flow) = match &problem.flow_history {
        Some(hist) => {
            hist.validate(problem.flow.nbins())?;
            let b = hist.boundaries(t_end);
            let end = b.first().copied().unwrap_or(t_end);
            let f = hist.at(&problem.flow, 0.5 * end);
            (b, Some(f))
        }
        None => (Vec::new(), None),
    };
    let disc = match &first_flow {
        Some(f) => {
            let mut p = problem.clone();
            p.flow = f.clone();
            discretise(model, params, &p, opts)?
        }
        None => discretise(model, params, problem, opts)?,
    };
    let k_d = resolve_k_d(model, params, problem)?;
    let n = disc.n;
    let h = disc.h;
    let c0 = cells_from_bins(&problem.c_initial, opts.cells_per_bin);
    let st = Stepper::new(disc, opts);
    let mut ig = Integrator::new(st, c0, opts)?;
    let mut out = Vec::with_capacity(times.len());
    let mut next = 0;
    for &t in times {
        while next < bounds.len() && bounds[next] <= t {
            let b = bounds[next];
            ig.advance_to(b)?;
            let end = bounds.get(next + 1).copied().unwrap_or(t_end.max(b));
            let hist = problem
                .flow_history
                .as_ref()
                .expect("bounds come from a history");
            let flow = hist.at(&problem.flow, 0.5 * (b + end));
            flow.validate()?;
            let (sites, d0, w0) = flow_sites(&flow, problem.mixture, k_d, n);
            ig.set_flow(sites, d0, w0)?;
            next += 1;
        }
        ig.advance_to(t)?;
        out.push(ig.c.clone());
    }
    let stats = BinSolution {
        times: times.to_vec(),
        c: Vec::new(),
        min_c: ig.min_c,
        max_c: ig.max_c,
        left_unit_interval: ig.min_c < -UNIT_INTERVAL_SLACK || ig.max_c > 1.0 + UNIT_INTERVAL_SLACK,
        steps: ig.steps,
        rejected_steps: ig.rejected,
        newton_iterations: ig.st.newton_iterations,
    };
    Ok(CellSolution {
        y: (0..n).map(|i| (i as f64 + 0.5) * h).collect(),
        times: times.to_vec(),
        c: out,
        stats,
    })
}

/// Solves the model and returns bin averages at `times` (ascending, `>= 0`; `t = 0` gives
/// `c_initial`). `params` are in the order of [`Model::param_specs`]. With
/// [`SolverOptions::extrapolate`] the result is the Richardson combination of two grids
/// (statistics summed over both runs; `min_c`/`max_c` from the finer grid).
pub fn solve_bins(
    model: &Model,
    params: &[f64],
    problem: &Problem,
    times: &[f64],
    opts: &SolverOptions,
) -> Result<BinSolution, SolveError> {
    let one = |o: &SolverOptions| -> Result<BinSolution, SolveError> {
        let cells = solve_cells(model, params, problem, times, o)?;
        let k = o.cells_per_bin;
        let mut sol = cells.stats;
        sol.c = cells.c.iter().map(|c| bin_averages(c, k)).collect();
        Ok(sol)
    };
    let mut sol = if opts.extrapolate {
        let coarse = one(opts)?;
        let fine_opts = SolverOptions {
            cells_per_bin: 2 * opts.cells_per_bin,
            ..opts.clone()
        };
        let mut fine = one(&fine_opts)?;
        for (f, c) in fine.c.iter_mut().zip(&coarse.c) {
            for (a, &b) in f.iter_mut().zip(c) {
                *a = (4.0 * *a - b) / 3.0;
            }
        }
        fine.steps += coarse.steps;
        fine.rejected_steps += coarse.rejected_steps;
        fine.newton_iterations += coarse.newton_iterations;
        fine
    } else {
        one(opts)?
    };
    for (c, &t) in sol.c.iter_mut().zip(times) {
        if t == 0.0 {
            c.clone_from(&problem.c_initial);
        }
    }
    Ok(sol)
}
