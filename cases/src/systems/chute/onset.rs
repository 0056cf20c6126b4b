//! Onset time of segregation from a mixing-index time series.
//!
//! The source reads the onset off its Figs. 44-46 as "the time after which the index becomes
//! flat" (6.0 s in its periodic chute). Made precise here (docs/models.md, "Onset of
//! segregation"): the index `I(t)` (IS, RSD or 1 - M_L) is fitted by unweighted least squares
//! with the saturating exponential
//!
//! ```text
//! I(t) = I_inf + (I_0 - I_inf) exp(-t / tau)          (t from the well-mixed start, s)
//! ```
//!
//! and the onset is the time at which 95 % of the change `I_inf - I_0` is reached,
//! `t_95 = tau ln 20`. Its uncertainty is the linearised standard error,
//! `sigma(t_95) = ln 20 sigma(tau)`, with the covariance `s^2 (J^T J)^-1` of the three
//! parameters and `s^2 = SSR / (n - 3)`. The fit is separable: for a given `tau` the model is
//! linear in `I_inf` and `A = I_0 - I_inf`, so `tau` is found by a log-spaced scan followed
//! by golden-section refinement of the residual sum of squares (variable projection), which
//! needs no starting guess.
//!
//! Applied here to the models as well: a fitted model's `IS(t)` from the 1D solver on the
//! dataset's bins ([`model_onset`]), and the DEM's and the model's on the bins and times the
//! fit compared ([`compared_onsets`]).

use super::analyse::AnalysisError;
use super::binning::Binning;
use continuum::Model;
use fitting::problem::Forward;

/// The onset fit of one index.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Onset {
    /// Fitted initial value `I_0`.
    pub i0: f64,
    /// Fitted plateau `I_inf`.
    pub i_inf: f64,
    /// Fitted time constant `tau` [s].
    pub tau: f64,
    /// Standard error of `tau` [s].
    pub tau_err: f64,
    /// Onset time `t_95 = tau ln 20` [s].
    pub t95: f64,
    /// Standard error of `t_95` [s].
    pub t95_err: f64,
    /// Root-mean-square residual of the fit.
    pub rms: f64,
    /// Whether `t_95` lies within the record (otherwise the index had not levelled off and
    /// `t_95` is an extrapolation).
    pub within_record: bool,
    /// Whether the change `|I_inf - I_0|` exceeds three times its standard error (otherwise
    /// no segregation is resolved).
    pub significant: bool,
}

/// Why no onset could be fitted.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum OnsetError {
    /// Fewer than 4 finite points, or times and values of different lengths.
    #[error("onset fit needs at least 4 finite (t, index) points with t >= 0, got {0}")]
    NotEnoughPoints(usize),
    /// All times equal.
    #[error("onset fit needs at least two distinct times")]
    NoTimeSpan,
}

const LN20: f64 = 2.995_732_273_553_991;

/// Linear least squares of `y ~ a + b e` for fixed `tau`: returns `(a, b, ssr)`.
fn linear_part(t: &[f64], y: &[f64], tau: f64) -> (f64, f64, f64) {
    let n = t.len() as f64;
    let (mut se, mut see, mut sy, mut sey) = (0.0, 0.0, 0.0, 0.0);
    for (&ti, &yi) in t.iter().zip(y) {
        let e = (-ti / tau).exp();
        se += e;
        see += e * e;
        sy += yi;
        sey += e * yi;
    }
    let det = n * see - se * se;
    let (a, b) = if det.abs() <= 1e-14 * n * see.max(1e-300) {
        // exp(-t/tau) is (nearly) constant over the record: the index is a constant.
        (sy / n, 0.0)
    } else {
        let a = (see * sy - se * sey) / det;
        let b = (n * sey - se * sy) / det;
        (a, b)
    };
    let ssr = t
        .iter()
        .zip(y)
        .map(|(&ti, &yi)| {
            let r = yi - a - b * (-ti / tau).exp();
            r * r
        })
        .sum();
    (a, b, ssr)
}

/// Fits the saturating exponential to `(t, index)` and returns the onset `t_95`.
///
/// Non-finite points are skipped. `tau` is searched over `[span / 1000, 100 span]` where
/// `span` is the largest time.
pub fn onset_time(t: &[f64], index: &[f64]) -> Result<Onset, OnsetError> {
    let (tt, yy): (Vec<f64>, Vec<f64>) = t
        .iter()
        .zip(index)
        .filter(|(a, b)| a.is_finite() && b.is_finite() && **a >= 0.0)
        .map(|(a, b)| (*a, *b))
        .unzip();
    if tt.len() < 4 || t.len() != index.len() {
        return Err(OnsetError::NotEnoughPoints(tt.len()));
    }
    let t_max = tt.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let t_min = tt.iter().cloned().fold(f64::INFINITY, f64::min);
    if t_max <= t_min {
        return Err(OnsetError::NoTimeSpan);
    }
    // scan log tau
    let (lo, hi) = ((t_max / 1000.0).ln(), (t_max * 100.0).ln());
    let m = 200;
    let ssr_at = |lt: f64| linear_part(&tt, &yy, lt.exp()).2;
    let mut best = (f64::INFINITY, 0usize);
    let grid: Vec<f64> = (0..=m)
        .map(|k| lo + (hi - lo) * k as f64 / m as f64)
        .collect();
    for (k, &g) in grid.iter().enumerate() {
        let s = ssr_at(g);
        if s < best.0 {
            best = (s, k);
        }
    }
    // golden section on the bracket around the best grid point
    let k = best.1;
    let (mut a, mut b) = (grid[k.saturating_sub(1)], grid[(k + 1).min(m)]);
    let gr = 0.5 * (5f64.sqrt() - 1.0);
    let mut c = b - gr * (b - a);
    let mut d = a + gr * (b - a);
    let (mut fc, mut fd) = (ssr_at(c), ssr_at(d));
    for _ in 0..100 {
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - gr * (b - a);
            fc = ssr_at(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + gr * (b - a);
            fd = ssr_at(d);
        }
        if (b - a).abs() < 1e-10 {
            break;
        }
    }
    let tau = (0.5 * (a + b)).exp();
    let (i_inf, amp, ssr) = linear_part(&tt, &yy, tau);
    let n = tt.len();
    let s2 = ssr / (n as f64 - 3.0).max(1.0);
    // Jacobian of the model w.r.t. (I_inf, A, tau)
    let mut jtj = [[0.0f64; 3]; 3];
    for &ti in &tt {
        let e = (-ti / tau).exp();
        let row = [1.0, e, amp * e * ti / (tau * tau)];
        for r in 0..3 {
            for q in 0..3 {
                jtj[r][q] += row[r] * row[q];
            }
        }
    }
    let cov = inverse3(&jtj).map(|inv| {
        let mut c = inv;
        for row in c.iter_mut() {
            for v in row.iter_mut() {
                *v *= s2;
            }
        }
        c
    });
    let (tau_err, amp_err) = match cov {
        Some(c) if c[2][2] >= 0.0 && c[1][1] >= 0.0 => (c[2][2].sqrt(), c[1][1].sqrt()),
        _ => (f64::INFINITY, f64::INFINITY),
    };
    let t95 = tau * LN20;
    Ok(Onset {
        i0: i_inf + amp,
        i_inf,
        tau,
        tau_err,
        t95,
        t95_err: tau_err * LN20,
        rms: (ssr / n as f64).sqrt(),
        within_record: t95 <= t_max,
        significant: amp.abs() > 3.0 * amp_err,
    })
}

/// Inverse of a symmetric 3x3 matrix by cofactors; `None` if singular.
fn inverse3(m: &[[f64; 3]; 3]) -> Option<[[f64; 3]; 3]> {
    let c00 = m[1][1] * m[2][2] - m[1][2] * m[2][1];
    let c01 = m[1][2] * m[2][0] - m[1][0] * m[2][2];
    let c02 = m[1][0] * m[2][1] - m[1][1] * m[2][0];
    let det = m[0][0] * c00 + m[0][1] * c01 + m[0][2] * c02;
    let scale = m.iter().flatten().map(|v| v.abs()).fold(0.0, f64::max);
    if det.abs() <= 1e-14 * scale * scale * scale || !det.is_finite() {
        return None;
    }
    let inv = [
        [
            c00 / det,
            (m[0][2] * m[2][1] - m[0][1] * m[2][2]) / det,
            (m[0][1] * m[1][2] - m[0][2] * m[1][1]) / det,
        ],
        [
            c01 / det,
            (m[0][0] * m[2][2] - m[0][2] * m[2][0]) / det,
            (m[0][2] * m[1][0] - m[0][0] * m[1][2]) / det,
        ],
        [
            c02 / det,
            (m[0][1] * m[2][0] - m[0][0] * m[2][1]) / det,
            (m[0][0] * m[1][1] - m[0][1] * m[1][0]) / det,
        ],
    ];
    Some(inv)
}

/// IS of bin values `c` for the binning's tracer.
fn index_of(c: &[f64], tracer_small: bool, tracer_mean: f64) -> f64 {
    let tr: Vec<f64> = if tracer_small {
        c.to_vec()
    } else {
        c.iter().map(|v| 1.0 - v).collect()
    };
    dem::fields::measures::intensity_of_segregation(&tr, tracer_mean).unwrap_or(f64::NAN)
}

/// The onsets of the DEM and of a fitted model on the bins and times the fit compared.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ComparedOnsets {
    /// The DEM's `t_95` of IS from the dataset's profiles (window means).
    pub dem: Option<Onset>,
    /// The model's, from its fitted values at the same bins and times.
    pub model: Option<Onset>,
    /// Bins compared.
    pub bins: usize,
    /// Profile times (the initial one included).
    pub times: usize,
}

/// Onsets like for like on what the fit compared: IS about the dataset's mean tracer
/// fraction over the fit's observed bins (boundary layers left out), at the profile times
/// (the initial profile, where model and data coincide, first), for the DEM's profiles and
/// for the fitted model's values (with its measurement terms). Where boundary layers are left
/// out of the fit, the model says nothing about them, so an onset over every bin compares it
/// partly with what it was not fitted to; this is the comparison on equal terms.
pub fn compared_onsets(
    profiles: &fitting::Profiles,
    fit: &fitting::Fit,
    tracer_small: bool,
    tracer_mean: f64,
) -> ComparedOnsets {
    let bins = &fit.observed_bins;
    let pick = |c: &[f64]| -> Vec<f64> { bins.iter().map(|&k| c[k]).collect() };
    let mut t = vec![profiles.times[0]];
    let c0 = index_of(&pick(&profiles.c[0]), tracer_small, tracer_mean);
    let (mut dem, mut model) = (vec![c0], vec![c0]);
    for (i, row) in fit.model.iter().enumerate() {
        t.push(profiles.times[i + 1]);
        dem.push(index_of(
            &pick(&profiles.c[i + 1]),
            tracer_small,
            tracer_mean,
        ));
        model.push(index_of(row, tracer_small, tracer_mean));
    }
    ComparedOnsets {
        dem: onset_time(&t, &dem).ok(),
        model: onset_time(&t, &model).ok(),
        bins: bins.len(),
        times: t.len(),
    }
}

/// Onset of the model's IS(t) from the 1D solver, on the dataset's bins and initial profile.
pub fn model_onset(
    dataset: &fitting::Dataset,
    model: &Model,
    params: &[f64],
    binning: &Binning,
    t_end: f64,
    measurement: &fitting::Measurement,
) -> Result<Onset, AnalysisError> {
    let profiles = dataset.profiles()?;
    let meas = fitting::Measurement {
        boundary: fitting::BoundaryUse::Include,
        layering: false,
        ..*measurement
    };
    let mut fw = fitting::ContinuumForward::with_measurement(
        model.clone(),
        dataset,
        &profiles,
        continuum::SolverOptions::default(),
        &meas,
    );
    let params = &params[..model.param_specs().len().min(params.len())];
    let n = 200;
    fw.times = (1..=n).map(|k| t_end * k as f64 / n as f64).collect();
    let out = fw.evaluate(params).map_err(AnalysisError::Solve)?;
    let mut t = vec![0.0];
    t.extend(fw.times.iter().copied());
    let mut is = vec![index_of(
        &profiles.c[0],
        binning.tracer_small,
        binning.tracer_mean,
    )];
    is.extend(
        out.c
            .iter()
            .map(|c| index_of(c, binning.tracer_small, binning.tracer_mean)),
    );
    onset_time(&t, &is).map_err(|e| AnalysisError::Solve(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn recovers_a_noise_free_exponential() {
        let t: Vec<f64> = (0..60).map(|k| k as f64 * 0.25).collect();
        let y: Vec<f64> = t
            .iter()
            .map(|&t| 0.35 - 0.3 * (-t / 2.0f64).exp())
            .collect();
        let o = onset_time(&t, &y).unwrap();
        assert!((o.tau - 2.0).abs() < 1e-6, "{o:?}");
        assert!((o.t95 - 2.0 * 20f64.ln()).abs() < 1e-5);
        assert!((o.i0 - 0.05).abs() < 1e-8 && (o.i_inf - 0.35).abs() < 1e-8);
        assert!(o.within_record && o.significant);
    }

    #[test]
    fn noisy_fit_interval_covers_the_truth() {
        // 200 noisy replicas: the 2-sigma interval of t95 covers the truth in most of them.
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let truth = 1.5 * 20f64.ln();
        let t: Vec<f64> = (0..40).map(|k| k as f64 * 0.3).collect();
        let mut covered = 0;
        for _ in 0..200 {
            let y: Vec<f64> = t
                .iter()
                .map(|&t| 0.4 - 0.35 * (-t / 1.5f64).exp() + 0.02 * (rng.random::<f64>() - 0.5))
                .collect();
            let o = onset_time(&t, &y).unwrap();
            if (o.t95 - truth).abs() < 2.0 * o.t95_err {
                covered += 1;
            }
        }
        assert!(covered >= 180, "covered {covered} of 200");
    }

    #[test]
    fn flat_index_is_not_significant() {
        let t: Vec<f64> = (0..20).map(|k| k as f64).collect();
        let y: Vec<f64> = (0..20)
            .map(|k| 0.1 + 0.01 * ((k * 7 % 5) as f64 - 2.0))
            .collect();
        let o = onset_time(&t, &y).unwrap();
        assert!(!o.significant, "{o:?}");
    }

    #[test]
    fn too_few_points_is_an_error() {
        assert_eq!(
            onset_time(&[0.0, 1.0, 2.0], &[0.0, 1.0, 1.0]),
            Err(OnsetError::NotEnoughPoints(3))
        );
    }
}
