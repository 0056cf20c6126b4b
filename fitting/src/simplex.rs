//! The engine's derivative-free mode, for objectives that are not sums of squared residuals
//! or are only piecewise smooth (the peg walk under common random numbers: a parameter
//! change moves each trial continuously or flips one of its discrete choices, so finite
//! differences, and with them Levenberg-Marquardt, see steps and flats).
//!
//! - Parameters live in a box; argmin's Nelder-Mead simplex works on optimiser coordinates
//!   `u` mapped onto the box by MINUIT's transform ([`to_natural`]), so every point it tries
//!   is valid and a fit can start and end on a bound.
//! - [`minimise`]: multi-start (the caller's start, then the two best points of a screening
//!   grid, or the box centre where the budget is small), each start restarted from its best
//!   point with a smaller simplex (a collapsed simplex can stall short of the minimum of a
//!   piecewise-smooth objective), all within one budget of objective evaluations.
//! - [`curvature`]: the Hessian at the optimum by central differences and `2 H^-1`, the
//!   covariance where the objective is a chi^2 (one unit of objective = one standard error).
//!
//! The least-squares engine ([`crate::engine`]) and this mode share the crate's parameter
//! conventions (natural units at the interface, bounds as boxes), its linear algebra
//! ([`crate::spd_inverse_diagonal`]) and argmin as the driver.

use argmin::core::{
    CostFunction, Executor, IterState, KV, Problem, Solver, State, TerminationReason,
    TerminationStatus,
};
use argmin::solver::neldermead::NelderMead;
use std::sync::Mutex;

/// An objective of parameters in a box (natural units).
pub trait Objective: Sync {
    /// Why an evaluation failed.
    type Error: Send;
    /// The box `(lower, upper)` of each parameter.
    fn bounds(&self) -> &[(f64, f64)];
    /// The objective at `p` (one value per parameter, inside the box).
    fn value(&self, p: &[f64]) -> Result<f64, Self::Error>;
}

/// Why a minimisation failed.
#[derive(Debug)]
pub enum SimplexError<E> {
    /// The objective failed.
    Objective(E),
    /// The optimiser failed (argmin's message).
    Optimiser(String),
    /// The budget does not allow one simplex run.
    Budget {
        /// The budget given.
        given: usize,
        /// The least that works for this number of parameters.
        needed: usize,
    },
}

/// Maps an optimiser coordinate `u` (any real) onto the box `[lo, hi]`:
/// `p = lo + (hi - lo) (1 + sin u) / 2`, the transform MINUIT uses for a parameter with two
/// bounds (F. James, M. Roos, Comput. Phys. Commun. 10, 343, 1975). Unlike a logistic map
/// it reaches both bounds at finite `u`, so a fit can start on a bound and end on one.
pub fn to_natural(u: f64, (lo, hi): (f64, f64)) -> f64 {
    lo + (hi - lo) * 0.5 * (1.0 + u.sin())
}

/// Inverse of [`to_natural`] on `u` in `[-pi/2, pi/2]` (values outside the box are clamped).
pub fn to_internal(p: f64, (lo, hi): (f64, f64)) -> f64 {
    (2.0 * (p - lo) / (hi - lo) - 1.0).clamp(-1.0, 1.0).asin()
}

/// The objective as an argmin cost of optimiser coordinates. argmin's Nelder-Mead cannot
/// pass an error on from its initial simplex: the cost is then infinite and the first error
/// is returned after the run.
struct Cost<'a, O: Objective> {
    objective: &'a O,
    error: Mutex<Option<O::Error>>,
}

impl<O: Objective> Cost<'_, O> {
    fn natural(&self, u: &[f64]) -> Vec<f64> {
        u.iter()
            .zip(self.objective.bounds())
            .map(|(&ui, &b)| to_natural(ui, b))
            .collect()
    }

    fn take_error(&self) -> Option<O::Error> {
        self.error.lock().map(|mut e| e.take()).unwrap_or(None)
    }
}

impl<O: Objective> CostFunction for &Cost<'_, O> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, u: &Vec<f64>) -> Result<f64, argmin::core::Error> {
        match self.objective.value(&self.natural(u)) {
            Ok(v) => Ok(v),
            Err(e) => {
                if let Ok(mut slot) = self.error.lock() {
                    slot.get_or_insert(e);
                }
                Ok(f64::INFINITY)
            }
        }
    }
}

/// argmin's [`NelderMead`] with a budget of objective evaluations (argmin stops on
/// iterations; a shrink step costs `n` evaluations, a reflection one or two), recording the
/// best objective after every iteration.
struct BudgetedNelderMead {
    inner: NelderMead<Vec<f64>, f64>,
    max_evaluations: u64,
    history: Vec<f64>,
}

type NmState = IterState<Vec<f64>, (), (), (), (), f64>;

impl<C> Solver<C, NmState> for BudgetedNelderMead
where
    C: CostFunction<Param = Vec<f64>, Output = f64>,
{
    fn name(&self) -> &str {
        "Nelder-Mead with an evaluation budget"
    }

    fn init(
        &mut self,
        problem: &mut Problem<C>,
        state: NmState,
    ) -> Result<(NmState, Option<KV>), argmin::core::Error> {
        let (state, kv) = self.inner.init(problem, state)?;
        self.history.push(state.get_cost());
        Ok((state, kv))
    }

    fn next_iter(
        &mut self,
        problem: &mut Problem<C>,
        state: NmState,
    ) -> Result<(NmState, Option<KV>), argmin::core::Error> {
        let (state, kv) = self.inner.next_iter(problem, state)?;
        self.history.push(state.get_cost());
        Ok((state, kv))
    }

    fn terminate(&mut self, state: &NmState) -> TerminationStatus {
        let inner =
            <NelderMead<Vec<f64>, f64> as Solver<C, NmState>>::terminate(&mut self.inner, state);
        if inner.terminated() {
            return inner;
        }
        let used = state.get_func_counts().get("cost_count").copied();
        if used.unwrap_or(0) + 2 > self.max_evaluations {
            return TerminationStatus::Terminated(TerminationReason::SolverExit(
                "evaluation budget spent".into(),
            ));
        }
        TerminationStatus::NotTerminated
    }
}

/// One simplex run.
struct Run {
    u: Vec<f64>,
    f: f64,
    history: Vec<f64>,
    evaluations: usize,
}

/// Absolute tolerance on the standard deviation of the simplex's objective values.
const SD_TOLERANCE: f64 = 1e-9;

/// argmin's Nelder-Mead (reflection 1, expansion 2, contraction 1/2, shrink 1/2) from `u0`
/// with an initial simplex of `u0` plus `step` along each coordinate.
fn simplex_run<O: Objective>(
    cost: &Cost<'_, O>,
    u0: &[f64],
    step: f64,
    budget: usize,
) -> Result<Run, SimplexError<O::Error>> {
    let optimiser = |e: argmin::core::Error| SimplexError::Optimiser(e.to_string());
    let mut simplex = vec![u0.to_vec()];
    for i in 0..u0.len() {
        let mut v = u0.to_vec();
        v[i] += step;
        simplex.push(v);
    }
    let solver = BudgetedNelderMead {
        inner: NelderMead::new(simplex)
            .with_sd_tolerance(SD_TOLERANCE)
            .map_err(optimiser)?,
        max_evaluations: budget as u64,
        history: Vec::new(),
    };
    let res = Executor::new(cost, solver)
        .configure(|s| s.max_iters(budget as u64).counting(true))
        .run()
        .map_err(optimiser)?;
    if let Some(e) = cost.take_error() {
        return Err(SimplexError::Objective(e));
    }
    let state = res.state();
    let evaluations = state
        .get_func_counts()
        .get("cost_count")
        .copied()
        .unwrap_or(0) as usize;
    let u = state
        .get_best_param()
        .cloned()
        .ok_or_else(|| SimplexError::Optimiser("Nelder-Mead returned no best point".into()))?;
    Ok(Run {
        u,
        f: state.get_best_cost(),
        history: res.solver.history.clone(),
        evaluations,
    })
}

/// The best point [`minimise`] found.
#[derive(Debug, Clone, PartialEq)]
pub struct SimplexFit {
    /// The parameters at the optimum (natural units).
    pub p: Vec<f64>,
    /// The objective there.
    pub f: f64,
    /// Best objective after each simplex iteration of the winning start, restarts included
    /// (never rises).
    pub history: Vec<f64>,
    /// Objective evaluations used (screening included).
    pub evaluations: usize,
}

/// The least budget [`minimise`] accepts for `n` parameters.
pub fn min_budget(n: usize) -> usize {
    4 * (n + 1)
}

/// Minimises `objective` from `start` (natural units) within `max_evaluations`.
///
/// Starts: `start`, then the two best points of a screening grid of `4^n` points (0, 1/3,
/// 2/3 and 1 of each box, bounds included; used when the budget is at least
/// `4^n + 6 (n + 1)`: objectives such as the walk's have several basins and a simplex stays
/// in the one it starts in), or the box centre instead. The starts share what is left of
/// the budget (each the same part of what remains; overrun by at most one shrink, `n`
/// evaluations). Each start restarts its simplex up to three times from its best point with
/// a smaller simplex. The best start wins.
pub fn minimise<O: Objective>(
    objective: &O,
    start: &[f64],
    max_evaluations: usize,
) -> Result<SimplexFit, SimplexError<O::Error>> {
    let bounds = objective.bounds().to_vec();
    let n = bounds.len();
    assert_eq!(start.len(), n, "one start value per parameter");
    let cost = Cost {
        objective,
        error: Mutex::new(None),
    };
    let internal = |p: &[f64]| -> Vec<f64> {
        p.iter()
            .zip(&bounds)
            .map(|(&pi, &b)| to_internal(pi, b))
            .collect()
    };
    let run_budget = 2 * (n + 1);
    let grid_points = 4usize.saturating_pow(n as u32);
    let mut starts = vec![internal(start)];
    let mut used = 0usize;
    if max_evaluations >= grid_points.saturating_add(3 * run_budget) {
        const LEVELS: [f64; 4] = [0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0];
        let mut scored = Vec::with_capacity(grid_points);
        for k in 0..grid_points {
            let p: Vec<f64> = bounds
                .iter()
                .enumerate()
                .map(|(i, &(lo, hi))| lo + LEVELS[(k / 4usize.pow(i as u32)) % 4] * (hi - lo))
                .collect();
            scored.push((objective.value(&p).map_err(SimplexError::Objective)?, p));
        }
        used += grid_points;
        scored.sort_by(|a, b| a.0.total_cmp(&b.0));
        starts.extend(scored.iter().take(2).map(|(_, p)| internal(p)));
    } else {
        starts.push(vec![0.0; n]);
    }
    let mut best: Option<Run> = None;
    for (k, u0) in starts.iter().enumerate() {
        let budget = max_evaluations.saturating_sub(used) / (starts.len() - k);
        if budget < run_budget {
            break;
        }
        let mut run = simplex_run(&cost, u0, 0.5, budget)?;
        for _ in 0..3 {
            let left = budget.saturating_sub(run.evaluations);
            if left < run_budget {
                break;
            }
            let again = simplex_run(&cost, &run.u, 0.2, left)?;
            let improved = again.f < run.f - 1e-12 * run.f.abs().max(1e-300);
            run.evaluations += again.evaluations;
            if !improved {
                break;
            }
            run.history.extend(again.history);
            run.u = again.u;
            run.f = again.f;
        }
        used += run.evaluations;
        best = match best {
            Some(b) if b.f <= run.f => Some(b),
            _ => Some(run),
        };
    }
    let run = best.ok_or(SimplexError::Budget {
        given: max_evaluations,
        needed: min_budget(n),
    })?;
    Ok(SimplexFit {
        p: cost.natural(&run.u),
        f: run.f,
        history: run.history,
        evaluations: used,
    })
}

/// The curvature of an objective at a point ([`curvature`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Curvature {
    /// Finite-difference step of each parameter (natural units).
    pub steps: Vec<f64>,
    /// Hessian in natural units over the parameters more than one step inside their box
    /// (zero rows and columns for the others).
    pub hessian: Vec<Vec<f64>>,
    /// Which parameters lie more than one step inside their box.
    pub inside: Vec<bool>,
    /// `sqrt(2 [H^-1]_ii)`: the change that raises the objective by one (a standard error
    /// where the objective is a chi^2); `None` for a parameter within a step of a bound, or
    /// for all when `H` is not positive definite.
    pub standard_errors: Vec<Option<f64>>,
    /// Whether the Hessian over the inside parameters was positive definite.
    pub positive_definite: bool,
}

/// The Hessian of `objective` at `p0` by central differences (step `relative_step` times
/// the width of each box; `1 + 2n + 2n(n-1)` evaluations), inverted by Cholesky over the
/// parameters more than one step inside their box (the others held at `p0`: a minimum on a
/// bound has no curvature error). The covariance is `2 H^-1`, exact for a chi^2 objective.
pub fn curvature<O: Objective>(
    objective: &O,
    p0: &[f64],
    relative_step: f64,
) -> Result<Curvature, O::Error> {
    let bounds = objective.bounds();
    let n = bounds.len();
    let steps: Vec<f64> = bounds
        .iter()
        .map(|&(lo, hi)| relative_step * (hi - lo))
        .collect();
    let inside: Vec<bool> = (0..n)
        .map(|i| {
            let (lo, hi) = bounds[i];
            p0[i] - steps[i] >= lo && p0[i] + steps[i] <= hi
        })
        .collect();
    let idx: Vec<usize> = (0..n).filter(|&i| inside[i]).collect();
    let f0 = objective.value(p0)?;
    let at = |moves: &[(usize, f64)]| -> Result<f64, O::Error> {
        let mut p = p0.to_vec();
        for &(i, s) in moves {
            p[i] += s * steps[i];
        }
        objective.value(&p)
    };
    let mut hessian = vec![vec![0.0; n]; n];
    for (a, &i) in idx.iter().enumerate() {
        let (fp, fm) = (at(&[(i, 1.0)])?, at(&[(i, -1.0)])?);
        hessian[i][i] = (fp - 2.0 * f0 + fm) / (steps[i] * steps[i]);
        for &j in &idx[..a] {
            let h = (at(&[(i, 1.0), (j, 1.0)])?
                - at(&[(i, 1.0), (j, -1.0)])?
                - at(&[(i, -1.0), (j, 1.0)])?
                + at(&[(i, -1.0), (j, -1.0)])?)
                / (4.0 * steps[i] * steps[j]);
            hessian[i][j] = h;
            hessian[j][i] = h;
        }
    }
    let sub: Vec<Vec<f64>> = idx
        .iter()
        .map(|&i| idx.iter().map(|&j| hessian[i][j]).collect())
        .collect();
    let mut standard_errors = vec![None; n];
    let inverse = crate::spd_inverse_diagonal(&sub);
    if let Some(d) = &inverse {
        for (&i, di) in idx.iter().zip(d) {
            standard_errors[i] = Some((2.0 * di).sqrt());
        }
    }
    Ok(Curvature {
        steps,
        hessian,
        inside,
        standard_errors,
        positive_definite: inverse.is_some(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_transform_maps_the_real_line_onto_the_box_and_back() {
        let b = (-1.0, 3.0);
        for p in [-1.0, -0.3, 0.0, 1.7, 3.0] {
            let u = to_internal(p, b);
            assert!((to_natural(u, b) - p).abs() < 1e-12, "{p} -> {u}");
        }
        for u in [-100.0, -2.0, 0.3, 7.0, 1e3] {
            let p = to_natural(u, b);
            assert!((-1.0..=3.0).contains(&p), "{u} -> {p}");
        }
        // Both bounds are reached at finite u.
        assert_eq!(to_natural(-std::f64::consts::FRAC_PI_2, b), -1.0);
        assert_eq!(to_natural(std::f64::consts::FRAC_PI_2, b), 3.0);
    }

    /// `(p0 - 0.3)^2 + 10 (p1 - 0.7)^2` on the box [0, 1]^2 (a chi^2 with sigma 1 and
    /// sqrt(0.1): curvature errors 1 and 0.316).
    struct Quadratic([(f64, f64); 2]);
    impl Objective for Quadratic {
        type Error = String;
        fn bounds(&self) -> &[(f64, f64)] {
            &self.0
        }
        fn value(&self, p: &[f64]) -> Result<f64, String> {
            if p.iter().any(|v| !v.is_finite()) {
                return Err("not finite".into());
            }
            Ok((p[0] - 0.3).powi(2) + 10.0 * (p[1] - 0.7).powi(2))
        }
    }

    #[test]
    fn minimise_finds_the_minimum_within_its_budget() {
        let q = Quadratic([(0.0, 1.0), (0.0, 1.0)]);
        let fit = minimise(&q, &[0.9, 0.1], 2000).unwrap();
        assert!(
            (fit.p[0] - 0.3).abs() < 1e-4 && (fit.p[1] - 0.7).abs() < 1e-4,
            "{:?}",
            fit.p
        );
        assert!(fit.history.windows(2).all(|w| w[1] <= w[0]));
        assert!(fit.evaluations <= 2000 + 2);
        // a small budget is kept (a shrink may overrun by n = 2 evaluations)
        let small = minimise(&q, &[0.9, 0.1], 30).unwrap();
        assert!(small.evaluations <= 32, "{}", small.evaluations);
        assert!(small.f < q.value(&[0.9, 0.1]).unwrap());
        assert!(matches!(
            minimise(&q, &[0.9, 0.1], 3),
            Err(SimplexError::Budget { needed: 12, .. })
        ));
    }

    #[test]
    fn a_minimum_on_a_bound_is_reached_and_has_no_curvature_error() {
        // the minimum p1 = 0.7 lies outside [0, 0.5]: the fit ends on the bound
        let q = Quadratic([(0.0, 1.0), (0.0, 0.5)]);
        let fit = minimise(&q, &[0.5, 0.1], 2000).unwrap();
        assert!((fit.p[1] - 0.5).abs() < 1e-6, "{:?}", fit.p);
        let c = curvature(&q, &fit.p, 0.01).unwrap();
        assert_eq!(c.inside, vec![true, false]);
        assert!(c.standard_errors[1].is_none());
        assert!((c.standard_errors[0].unwrap() - 1.0).abs() < 1e-6);
    }

    #[test]
    fn curvature_of_a_chi2_gives_its_standard_errors() {
        let q = Quadratic([(0.0, 1.0), (0.0, 1.0)]);
        let c = curvature(&q, &[0.3, 0.7], 0.01).unwrap();
        assert!(c.positive_definite);
        assert!((c.standard_errors[0].unwrap() - 1.0).abs() < 1e-6);
        assert!((c.standard_errors[1].unwrap() - 0.1f64.sqrt()).abs() < 1e-6);
        assert!((c.hessian[0][1]).abs() < 1e-6);
    }
}
