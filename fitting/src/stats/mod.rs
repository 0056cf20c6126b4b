//! The workspace's statistics. Here: the tests on residuals (Wald-Wolfowitz runs test
//! stratified over sequences, lag-1 autocorrelation, Pearson correlation with its t-test) and
//! the distribution quantiles the fits need (statrs, without its default features). In
//! [`samples`]: moments, histograms, the two-sample Kolmogorov-Smirnov test, the first
//! Wasserstein distance and Spearman's rank correlation of samples, re-exported here.
//!
//! One home: `fitting` holds every statistic of the workspace. `dem` and `continuum` do not
//! depend on `fitting` (nor on each other); `dem` keeps only its mixing indices (IS, RSD,
//! Lacey, Poole), which are measures of a particle state, not statistics of samples.

mod samples;

pub use samples::{
    Histogram, KsMethod, KsTest, StatsError, kolmogorov_q, ks_asymptotic_p, ks_two_sample,
    mean_std, spearman, wasserstein1,
};

use serde::Serialize;
use statrs::distribution::{ChiSquared, ContinuousCDF, Normal, StudentsT};

/// Result of a runs test on residual signs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunsTest {
    /// Observed number of runs (summed over the sequences).
    pub runs: usize,
    /// Expected number under independence.
    pub expected: f64,
    /// `z = (runs - expected) / sqrt(variance)`; strongly negative: residuals cluster.
    pub z: f64,
    /// One-sided p-value for too few runs, `Phi(z)`.
    pub p_value: f64,
    /// Lag-1 autocorrelation of the residuals along the sequences (pooled).
    pub lag1_autocorrelation: f64,
}

/// Wald-Wolfowitz runs test over several independent sequences (for example every profile
/// ordered by height). In a sequence with `n1` positive and `n2` negative values
/// (`n = n1 + n2`), under independence `E[R] = 1 + 2 n1 n2 / n` and
/// `Var[R] = 2 n1 n2 (2 n1 n2 - n) / (n^2 (n - 1))` (Wald & Wolfowitz 1940); the sequences
/// are independent, so their means and variances add. Zero residuals count as positive.
pub fn runs_test(sequences: &[Vec<f64>]) -> RunsTest {
    let (mut runs, mut e, mut v) = (0usize, 0.0, 0.0);
    let (mut num, mut den) = (0.0, 0.0);
    for s in sequences {
        if s.is_empty() {
            continue;
        }
        let pos = s.iter().filter(|&&x| x >= 0.0).count() as f64;
        let neg = s.len() as f64 - pos;
        let n = s.len() as f64;
        runs += 1 + s
            .windows(2)
            .filter(|w| (w[0] >= 0.0) != (w[1] >= 0.0))
            .count();
        if pos > 0.0 && neg > 0.0 {
            e += 1.0 + 2.0 * pos * neg / n;
            if n > 1.0 {
                v += 2.0 * pos * neg * (2.0 * pos * neg - n) / (n * n * (n - 1.0));
            }
        } else {
            e += 1.0;
        }
        num += s.windows(2).map(|w| w[0] * w[1]).sum::<f64>();
        den += s.iter().map(|x| x * x).sum::<f64>();
    }
    let z = if v > 0.0 {
        (runs as f64 - e) / v.sqrt()
    } else {
        0.0
    };
    RunsTest {
        runs,
        expected: e,
        z,
        p_value: normal_cdf(z),
        lag1_autocorrelation: if den > 0.0 { num / den } else { 0.0 },
    }
}

/// Pearson correlation of two series with its two-sided p-value (t-test with `n - 2` degrees
/// of freedom); `None` when either series is constant or shorter than 3.
pub fn pearson(x: &[f64], y: &[f64]) -> Option<(f64, f64)> {
    let n = x.len().min(y.len());
    if n < 3 {
        return None;
    }
    let mx = x[..n].iter().sum::<f64>() / n as f64;
    let my = y[..n].iter().sum::<f64>() / n as f64;
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for i in 0..n {
        let (a, b) = (x[i] - mx, y[i] - my);
        sxy += a * b;
        sxx += a * a;
        syy += b * b;
    }
    // Relative threshold: a column constant up to rounding has no correlation to speak of.
    let tiny = |s: f64, m: f64| s <= 1e-20 * (n as f64) * m * m.max(1e-300) || s == 0.0;
    if tiny(sxx, mx.abs().max(1.0)) || tiny(syy, my.abs().max(1.0)) {
        return None;
    }
    let r = (sxy / (sxx * syy).sqrt()).clamp(-1.0, 1.0);
    let dof = (n - 2) as f64;
    let p = if r.abs() >= 1.0 {
        0.0
    } else {
        let t = r * (dof / (1.0 - r * r)).sqrt();
        2.0 * student_t_sf(t.abs(), dof)
    };
    Some((r, p))
}

/// Standard normal CDF.
pub fn normal_cdf(z: f64) -> f64 {
    Normal::new(0.0, 1.0).map(|n| n.cdf(z)).unwrap_or(f64::NAN)
}

/// Upper tail of Student's t with `dof` degrees of freedom.
pub fn student_t_sf(t: f64, dof: f64) -> f64 {
    StudentsT::new(0.0, 1.0, dof)
        .map(|d| d.sf(t))
        .unwrap_or(f64::NAN)
}

/// The `q` quantile of Student's t with `dof` degrees of freedom (the normal one for
/// `dof > 1e6`).
pub fn student_t_quantile(q: f64, dof: f64) -> f64 {
    if dof > 1e6 {
        return Normal::new(0.0, 1.0)
            .map(|n| n.inverse_cdf(q))
            .unwrap_or(f64::NAN);
    }
    StudentsT::new(0.0, 1.0, dof)
        .map(|d| d.inverse_cdf(q))
        .unwrap_or(f64::NAN)
}

/// Upper tail `P(X > x)` of a chi^2 distribution with `dof` degrees of freedom.
pub fn chi2_sf(x: f64, dof: f64) -> f64 {
    if x <= 0.0 {
        return 1.0;
    }
    ChiSquared::new(dof).map(|d| d.sf(x)).unwrap_or(f64::NAN)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn normals(seed: u64, n: usize) -> Vec<f64> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        (0..n)
            .map(|_| {
                let (u1, u2): (f64, f64) = (rng.random(), rng.random());
                (-2.0 * (1.0 - u1).ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
            })
            .collect()
    }

    #[test]
    fn runs_test_counts_and_expectation_are_exact_on_a_small_case() {
        // + + - + - - : 4 runs; n1 = 3, n2 = 3: E = 1 + 18/6 = 4, Var = 18*(18-6)/(36*5) = 1.2.
        let t = runs_test(&[vec![1.0, 2.0, -1.0, 0.5, -0.2, -3.0]]);
        assert_eq!(t.runs, 4);
        assert!((t.expected - 4.0).abs() < 1e-12);
        assert!(t.z.abs() < 1e-12);
    }

    #[test]
    fn runs_test_flags_smooth_residuals_and_passes_white_noise() {
        let white: Vec<Vec<f64>> = (0..12).map(|k| normals(k, 20)).collect();
        let t = runs_test(&white);
        assert!(t.p_value > 0.01, "white noise flagged: {t:?}");
        let smooth: Vec<Vec<f64>> = (0..12)
            .map(|k| {
                (0..20)
                    .map(|i| ((i as f64) * 0.3 + k as f64).sin())
                    .collect()
            })
            .collect();
        let t = runs_test(&smooth);
        assert!(t.p_value < 1e-6 && t.lag1_autocorrelation > 0.8, "{t:?}");
    }

    #[test]
    fn pearson_detects_a_trend_and_refuses_a_constant() {
        let x: Vec<f64> = (0..50).map(|i| i as f64).collect();
        let noise = normals(7, 50);
        let y: Vec<f64> = x.iter().zip(&noise).map(|(a, e)| 0.1 * a + e).collect();
        let (r, p) = pearson(&x, &y).unwrap();
        assert!(r > 0.7 && p < 1e-6, "r = {r}, p = {p}");
        assert!(pearson(&x, &vec![2.0; 50]).is_none());
        let (_, p) = pearson(&x, &noise).unwrap();
        assert!(p > 0.01);
    }

    #[test]
    fn quantiles_match_tables() {
        assert!((student_t_quantile(0.975, 10.0) - 2.228).abs() < 1e-3);
        assert!((student_t_quantile(0.975, 1e9) - 1.960).abs() < 1e-3);
        assert!((chi2_sf(3.841, 1.0) - 0.05).abs() < 1e-3);
    }
}
