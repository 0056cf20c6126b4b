//! A bounded Levenberg-Marquardt solver implemented as an argmin [`Solver`].
//!
//! Each iteration solves `(J^T J + lambda D) delta = -J^T r` with Marquardt's scaling
//! `D = diag(J^T J)` (invariant to the units of each parameter), projects `u + delta` onto the
//! box `[lower, upper]` and accepts the step when `chi^2 = |r|^2` decreases; otherwise `lambda`
//! grows tenfold and the step is retried. A parameter sitting on a bound whose gradient points
//! out of the box is held fixed for the iteration (an active-set projection), so the others can
//! still move. Convergence: relative decrease of `chi^2` below `ftol` on an accepted step, or a
//! step below `xtol` in every coordinate, or `lambda` beyond `lambda_max` (no descent left),
//! or (with [`BoundedLevenbergMarquardt::chi2_tol`]) the Gauss-Newton model predicting less
//! than `chi2_tol * chi^2 / dof` of further decrease: the predicted decrease
//! `g^T (J^T J)^{-1} g` (`g = J^T r`, free parameters only) is the squared distance to the
//! minimum of the local quadratic model in units of the parameters' standard errors times
//! `chi^2_red`, so the point is within `sqrt(chi2_tol)` standard errors of it (no floor: on
//! data the model reproduces to round-off, `chi^2 -> 0`, it converges to round-off).
//! Reference: Nocedal & Wright, Numerical Optimization (2006), ch. 10.3; Moré (1978).

use crate::linalg::cholesky_solve;
use argmin::core::{
    Error as ArgminError, IterState, Jacobian, KV, Operator, Problem, Solver, State,
    TerminationReason, TerminationStatus,
};

/// The argmin state this solver uses: parameters, Jacobian and residuals as `Vec`s.
pub type LmState = IterState<Vec<f64>, (), Vec<Vec<f64>>, (), Vec<f64>, f64>;

/// Bounded Levenberg-Marquardt (see the module documentation).
#[derive(Debug, Clone)]
pub struct BoundedLevenbergMarquardt {
    /// Lower bounds in optimiser coordinates.
    pub lower: Vec<f64>,
    /// Upper bounds in optimiser coordinates.
    pub upper: Vec<f64>,
    /// Damping at the start (default 1e-3).
    pub lambda: f64,
    /// Damping above which the solver stops: no descent direction left (default 1e10).
    pub lambda_max: f64,
    /// Relative `chi^2` decrease that counts as converged (default 1e-9).
    pub ftol: f64,
    /// Step size (optimiser coordinates) that counts as converged (default 1e-7).
    pub xtol: f64,
    /// Statistical convergence: stop once the Gauss-Newton predicted decrease of `chi^2` is
    /// below `tol * chi^2 / dof`; `None` (default) leaves only the tests above.
    /// Given as `(tol, dof)`.
    pub chi2_tol: Option<(f64, f64)>,
    converged: bool,
}

impl BoundedLevenbergMarquardt {
    /// A solver for the box `[lower, upper]` (optimiser coordinates) with default settings.
    pub fn new(lower: Vec<f64>, upper: Vec<f64>) -> Self {
        Self {
            lower,
            upper,
            lambda: 1e-3,
            lambda_max: 1e10,
            ftol: 1e-9,
            xtol: 1e-7,
            chi2_tol: None,
            converged: false,
        }
    }

    fn clamp(&self, u: &[f64]) -> Vec<f64> {
        u.iter()
            .enumerate()
            .map(|(i, &x)| x.clamp(self.lower[i], self.upper[i]))
            .collect()
    }
}

fn sum_sq(r: &[f64]) -> f64 {
    r.iter().map(|x| x * x).sum()
}

impl<O> Solver<O, LmState> for BoundedLevenbergMarquardt
where
    O: Operator<Param = Vec<f64>, Output = Vec<f64>>
        + Jacobian<Param = Vec<f64>, Jacobian = Vec<Vec<f64>>>,
{
    fn name(&self) -> &str {
        "bounded Levenberg-Marquardt"
    }

    fn init(
        &mut self,
        problem: &mut Problem<O>,
        mut state: LmState,
    ) -> Result<(LmState, Option<KV>), ArgminError> {
        let u0 = state
            .take_param()
            .ok_or_else(|| argmin::core::ArgminError::NotInitialized {
                text: "bounded Levenberg-Marquardt needs a starting point".into(),
            })?;
        let u0 = self.clamp(&u0);
        let r = problem.apply(&u0)?;
        let cost = sum_sq(&r);
        self.converged = false;
        Ok((state.param(u0).residuals(r).cost(cost), None))
    }

    fn next_iter(
        &mut self,
        problem: &mut Problem<O>,
        state: LmState,
    ) -> Result<(LmState, Option<KV>), ArgminError> {
        let u = state.get_param().cloned().unwrap_or_default();
        let r = state.get_residuals().cloned().unwrap_or_default();
        let cost = sum_sq(&r);
        let jac = problem.jacobian(&u)?;
        let p = u.len();
        let mut g = vec![0.0; p];
        let mut a = vec![vec![0.0; p]; p];
        for (row, ri) in jac.iter().zip(&r) {
            for j in 0..p {
                g[j] += row[j] * ri;
                for k in 0..=j {
                    a[j][k] += row[j] * row[k];
                }
            }
        }
        for j in 0..p {
            for k in 0..j {
                a[k][j] = a[j][k];
            }
        }
        // Active set: on a bound with the descent direction (-g) pointing outward.
        let span = |i: usize| (self.upper[i] - self.lower[i]).abs().max(1e-300);
        let free: Vec<usize> = (0..p)
            .filter(|&i| {
                let at_lo = u[i] <= self.lower[i] + 1e-12 * span(i) && g[i] > 0.0;
                let at_hi = u[i] >= self.upper[i] - 1e-12 * span(i) && g[i] < 0.0;
                !(at_lo || at_hi)
            })
            .collect();
        if free.is_empty() {
            self.converged = true;
            return Ok((state, None));
        }
        let dmax = free.iter().map(|&i| a[i][i]).fold(0.0, f64::max);
        if let Some((tol, dof)) = self.chi2_tol {
            // Predicted decrease of the undamped (Gauss-Newton) step, g^T A^{-1} g.
            let m: Vec<Vec<f64>> = free
                .iter()
                .map(|&i| free.iter().map(|&j| a[i][j]).collect())
                .collect();
            let gf: Vec<f64> = free.iter().map(|&i| g[i]).collect();
            if let Some(x) = cholesky_solve(&m, &gf) {
                let predicted: f64 = gf.iter().zip(&x).map(|(a, b)| a * b).sum();
                if predicted.is_finite() && predicted <= tol * cost / dof.max(1.0) {
                    self.converged = true;
                    return Ok((state, None));
                }
            }
        }
        loop {
            let m: Vec<Vec<f64>> = free
                .iter()
                .map(|&i| {
                    free.iter()
                        .map(|&j| {
                            if i == j {
                                a[i][i] + self.lambda * a[i][i].max(1e-12 * dmax).max(1e-300)
                            } else {
                                a[i][j]
                            }
                        })
                        .collect()
                })
                .collect();
            let rhs: Vec<f64> = free.iter().map(|&i| -g[i]).collect();
            let step = cholesky_solve(&m, &rhs);
            if let Some(step) = step {
                let mut trial = u.clone();
                for (k, &i) in free.iter().enumerate() {
                    trial[i] += step[k];
                }
                let trial = self.clamp(&trial);
                let moved = trial
                    .iter()
                    .zip(&u)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                if moved <= self.xtol {
                    self.converged = true;
                    return Ok((state, None));
                }
                let r_new = problem.apply(&trial)?;
                let cost_new = sum_sq(&r_new);
                if cost_new.is_finite() && cost_new < cost {
                    self.lambda = (self.lambda * 0.3).max(1e-12);
                    if cost - cost_new <= self.ftol * cost {
                        self.converged = true;
                    }
                    let mut kv = KV::new();
                    kv.insert("lambda", self.lambda.into());
                    return Ok((state.param(trial).residuals(r_new).cost(cost_new), Some(kv)));
                }
            }
            self.lambda *= 10.0;
            if self.lambda > self.lambda_max {
                self.converged = true;
                return Ok((state, None));
            }
        }
    }

    fn terminate(&mut self, _state: &LmState) -> TerminationStatus {
        if self.converged {
            TerminationStatus::Terminated(TerminationReason::SolverConverged)
        } else {
            TerminationStatus::NotTerminated
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use argmin::core::Executor;

    /// Rosenbrock as residuals: r = (10 (u1 - u0^2), 1 - u0), minimum at (1, 1).
    struct Rosen;
    impl Operator for Rosen {
        type Param = Vec<f64>;
        type Output = Vec<f64>;
        fn apply(&self, u: &Vec<f64>) -> Result<Vec<f64>, ArgminError> {
            Ok(vec![10.0 * (u[1] - u[0] * u[0]), 1.0 - u[0]])
        }
    }
    impl Jacobian for Rosen {
        type Param = Vec<f64>;
        type Jacobian = Vec<Vec<f64>>;
        fn jacobian(&self, u: &Vec<f64>) -> Result<Vec<Vec<f64>>, ArgminError> {
            Ok(vec![vec![-20.0 * u[0], 10.0], vec![-1.0, 0.0]])
        }
    }

    fn solve(lo: Vec<f64>, hi: Vec<f64>, u0: Vec<f64>) -> Vec<f64> {
        let res = Executor::new(Rosen, BoundedLevenbergMarquardt::new(lo, hi))
            .configure(|s| s.param(u0).max_iters(500))
            .run()
            .unwrap();
        res.state().get_best_param().unwrap().clone()
    }

    #[test]
    fn finds_the_rosenbrock_minimum_through_its_narrow_valley() {
        let u = solve(vec![-5.0, -5.0], vec![5.0, 5.0], vec![-1.2, 1.0]);
        assert!(
            (u[0] - 1.0).abs() < 1e-6 && (u[1] - 1.0).abs() < 1e-6,
            "{u:?}"
        );
    }

    #[test]
    fn honours_an_active_bound_and_moves_along_it() {
        // With u0 <= 0.5 the constrained minimum is on the bound u0 = 0.5, u1 = 0.25.
        let u = solve(vec![-5.0, -5.0], vec![0.5, 5.0], vec![-1.2, 1.0]);
        assert!((u[0] - 0.5).abs() < 1e-12, "{u:?}");
        assert!((u[1] - 0.25).abs() < 1e-6, "{u:?}");
    }
}
