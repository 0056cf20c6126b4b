//! Identifiability of a candidate's parameters against the model's current terms.
//!
//! A candidate whose new parameters trade exactly against parameters already in the model
//! (or against each other) duplicates a term: its fit can lower `chi^2`, but the values it
//! reports are not determined by the data (for example `jones_quadratic` beside
//! `asymmetric`: the product `(beta + alpha x)(1 + kappa x)`, `x = 1 - c`, is symmetric in
//! `alpha / beta` and `kappa`, and as `kappa` grows the overall rate is carried by either
//! factor). Such a candidate is refused, whatever its statistics, with a reason naming the
//! term it duplicates.
//!
//! The test, at the candidate's optimum: the Fisher matrix `F = J^T J` of the weighted
//! residuals over every parameter, those held at a bound included (a central finite
//! difference in optimiser coordinates, one-sided inward at a bound, on the full solver),
//! and its pseudo-inverse `F^+`. The candidate is refused when a new parameter's multiple
//! correlation with all the other parameters, `R = sqrt(1 - 1 / (F_ii (F^+)_ii))`, exceeds
//! [`MAX_CORRELATION`] (the data fix it only through the others) while its 95 % interval is
//! wider than [`MAX_RELATIVE_HALF_WIDTH`] of its value or absent (at a bound), or it lies along a
//! direction of `F` whose eigenvalue is below [`MIN_EIGENVALUE_RATIO`] of the largest
//! (near-singular: not determined at all). The reason names the parameter of its largest
//! pairwise correlation `r_ij = (F^+)_ij / sqrt((F^+)_ii (F^+)_jj)` and its term.
//!
//! Structural, not practical: a degeneracy the data's design shows is tested again on the
//! same model with the times refined (five times before the first measured one, halving
//! towards the start, and the midpoint of every later interval). A duplicated term stays
//! degenerate on any sampling; a segregation so fast that every measured profile is
//! already near its steady state makes the strengths trade along the unresolved time
//! scale, and that lifts once the approach is sampled. Only the first is refused.

use super::Candidate;
use crate::data::{Dataset, Profiles};
use crate::fit::FitOptions;
use crate::problem::{ContinuumForward, Forward};

/// Multiple correlation of a candidate's new parameter with the model's other parameters
/// above which it counts as not identified (a variance inflation above 500; documented in
/// docs/fitting.md).
pub const MAX_CORRELATION: f64 = 0.999;

/// Half-width of a new parameter's 95 % interval, relative to its value, above which a
/// parameter that depends on the others ([`MAX_CORRELATION`]) is refused.
pub const MAX_RELATIVE_HALF_WIDTH: f64 = 0.5;

/// Eigenvalue of the Fisher matrix, relative to its largest, below which a direction is not
/// determined by the data (the rank test of the engine's covariance, `1e-12`, is for
/// rounding; this one is for a degeneracy of the model).
pub const MIN_EIGENVALUE_RATIO: f64 = 1e-10;

/// Which term owns each parameter of `model`: `beta` the base model (`linear`), then each
/// effect's parameters.
fn owners(model: &continuum::Model) -> Vec<String> {
    let mut out = vec!["linear".to_string()];
    for e in model.effects() {
        for _ in e.params() {
            out.push(e.name().to_string());
        }
    }
    out
}

/// Profiles the data would need to resolve the approach to the steady state: the data's own
/// times plus `t0 + (t1 - t0) / 2^m` (m = 1..=5) before the first measured time and the
/// midpoint of every later interval, each new time carrying the values, errors and flow of
/// the measured time after it. Used only for the sensitivities of a design, never as data.
fn refined_design(profiles: &Profiles) -> Profiles {
    let t = &profiles.times;
    let mut times: Vec<(f64, usize)> = vec![(t[0], 0)];
    for i in 1..t.len() {
        if i == 1 {
            for m in (1..=5).rev() {
                times.push((t[0] + (t[1] - t[0]) / f64::from(1u32 << m), 1));
            }
        } else {
            times.push((0.5 * (t[i - 1] + t[i]), i));
        }
        times.push((t[i], i));
    }
    let from: Vec<usize> = times.iter().map(|p| p.1).collect();
    profiles.at_times(times.iter().map(|p| p.0).collect(), &from)
}

/// Why the candidate is refused (`None`: identified). `n_old` is the number of parameters
/// before the candidate.
///
/// A degeneracy found on the data's design is tested again on [`refined_design`]: where the
/// new parameter is identified there, the data's times only fail to resolve the approach to
/// the steady state (a practical non-identifiability: the segregation is so fast that every
/// measured profile is already near steady, and its strength then trades against the
/// others along the time scale), not a duplicated term (a structural one, which no sampling
/// lifts); the candidate is then not refused, and its wide intervals say the rest.
pub(super) fn check(
    dataset: &Dataset,
    profiles: &Profiles,
    c: &Candidate,
    n_old: usize,
    opts: &FitOptions,
) -> Result<Option<String>, String> {
    let Some(why) = check_design(dataset, profiles, c, n_old, opts, true)? else {
        return Ok(None);
    };
    let refined = refined_design(profiles);
    Ok(check_design(dataset, &refined, c, n_old, opts, false)?.map(|_| why))
}

/// The test of the module doc on one design of times. `with_interval`: also require the
/// candidate's fitted interval to be loose (the data's own design; a refined design has no
/// fit of its own).
fn check_design(
    dataset: &Dataset,
    profiles: &Profiles,
    c: &Candidate,
    n_old: usize,
    opts: &FitOptions,
    with_interval: bool,
) -> Result<Option<String>, String> {
    let forward = ContinuumForward::with_measurement(
        c.model.clone(),
        dataset,
        profiles,
        opts.solver.clone(),
        &c.measurement,
    );
    let specs = forward.params();
    let k = specs.len();
    if k != c.fit.params.len() || n_old >= k {
        // A measurement parameter or none new: nothing of the candidate's own to test.
        return Ok(None);
    }
    let view = profiles.select_bins(&forward.observe);
    let sigma: Vec<f64> = view.c_err[1..].concat();
    let u0: Vec<f64> = c
        .fit
        .params
        .iter()
        .zip(specs)
        .map(|(p, s)| s.to_internal(p.value))
        .collect();
    let eval = |u: &[f64]| -> Result<Vec<f64>, String> {
        let nat: Vec<f64> = u.iter().zip(specs).map(|(&x, s)| s.to_natural(x)).collect();
        let out = forward.evaluate(&nat)?;
        let v: Vec<f64> = out.c.concat();
        if v.len() != sigma.len() {
            return Err(format!("{} model values for {} data", v.len(), sigma.len()));
        }
        Ok(v)
    };
    let h = opts.engine.fd_step.max(1e-6);
    let mut cols: Vec<Vec<f64>> = Vec::with_capacity(k);
    for (i, spec) in specs.iter().enumerate() {
        let (lo, hi) = spec.internal_bounds();
        let mut up = u0.clone();
        let mut dn = u0.clone();
        up[i] = (u0[i] + h).min(hi);
        dn[i] = (u0[i] - h).max(lo);
        let (fu, fd) = (eval(&up)?, eval(&dn)?);
        let du = up[i] - dn[i];
        if du <= 0.0 {
            return Ok(None);
        }
        cols.push(
            fu.iter()
                .zip(&fd)
                .zip(&sigma)
                .map(|((a, b), s)| (a - b) / du / s)
                .collect(),
        );
    }
    let fisher: Vec<Vec<f64>> = (0..k)
        .map(|i| {
            (0..k)
                .map(|j| cols[i].iter().zip(&cols[j]).map(|(a, b)| a * b).sum())
                .collect()
        })
        .collect();
    let names: Vec<String> = specs.iter().map(|s| s.name.clone()).collect();
    let owner = owners(&c.model);
    let term = |j: usize| -> String {
        let o = owner.get(j).map(String::as_str).unwrap_or("?");
        if o == "linear" {
            format!("`{}` of the base model", names[j])
        } else {
            format!("`{}` of `{o}`", names[j])
        }
    };
    let (inv, undetermined) = crate::linalg::spd_inverse(&fisher, MIN_EIGENVALUE_RATIO);
    if let Some(i) = (n_old..k).find(|&i| undetermined[i]) {
        let with: Vec<String> = (0..k)
            .filter(|&j| j != i && undetermined[j])
            .map(term)
            .collect();
        return Ok(Some(format!(
            "not identified: its parameter `{}` lies along a direction the data do not \
             determine (Fisher matrix near-singular at the optimum{}{})",
            names[i],
            if with.is_empty() {
                ""
            } else {
                ", together with "
            },
            with.join(", ")
        )));
    }
    // Per new parameter: its multiple correlation with all the others (from the variance
    // inflation `F_ii (F^+)_ii = 1 / (1 - R^2)`), and the partner of its largest pairwise
    // correlation (the term it trades against most).
    let mut worst: Option<(f64, usize, usize, f64)> = None;
    for i in n_old..k {
        let vif = fisher[i][i] * inv[i][i];
        if !(vif.is_finite() && vif >= 1.0) {
            continue;
        }
        let big_r = (1.0 - 1.0 / vif).sqrt();
        let mut partner: Option<(f64, usize)> = None;
        for j in (0..k).filter(|&j| j != i) {
            let d = (inv[i][i] * inv[j][j]).sqrt();
            if d > 0.0 {
                let r = inv[i][j] / d;
                if partner.is_none_or(|(w, _)| r.abs() > w.abs()) {
                    partner = Some((r, j));
                }
            }
        }
        if let Some((r, j)) = partner
            && worst.is_none_or(|(w, _, _, _)| big_r > w)
        {
            worst = Some((big_r, i, j, r));
        }
    }
    // Dependent on the others and, on its own scale, not determined: no interval (at a
    // bound), or a 95 % interval wider than the value itself (half-width above
    // MAX_RELATIVE_HALF_WIDTH of |value|).
    let loose = |i: usize| -> bool {
        let p = &c.fit.params[i];
        match p.ci95 {
            None => true,
            Some([lo, hi]) => 0.5 * (hi - lo) > MAX_RELATIVE_HALF_WIDTH * p.value.abs(),
        }
    };
    Ok(match worst {
        Some((big_r, i, j, r)) if big_r > MAX_CORRELATION && (!with_interval || loose(i)) => {
            Some(format!(
                "not identified: its parameter `{}` is determined by the model's other parameters \
             (multiple correlation {big_r:.5} > {MAX_CORRELATION}; most with {}, r = {r:.4}) \
             and not by the data on its own scale ({}): it duplicates `{}`",
                names[i],
                term(j),
                match c.fit.params[i].ci95 {
                    None => "no interval: at a bound".to_string(),
                    Some([lo, hi]) => format!("{:.4} [{lo:.4}, {hi:.4}]", c.fit.params[i].value),
                },
                owner.get(j).map(String::as_str).unwrap_or("?"),
            ))
        }
        _ => None,
    })
}
