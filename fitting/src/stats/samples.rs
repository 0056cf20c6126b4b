//! Statistics of samples: fixed-order moments, histograms, the two-sample
//! Kolmogorov-Smirnov test (exact and asymptotic p-values; section 4.4.1.1 and Table 4 of the
//! source) and the first Wasserstein distance. Used by the peg separator's walk fits and
//! comparisons and by the DEM comparisons of `cases`; the residual tests of the fits are in
//! the parent module.

use serde::Serialize;

/// Why a statistic could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum StatsError {
    /// No values where some are needed.
    #[error("{what}: no values")]
    Empty {
        /// What needed them.
        what: &'static str,
    },
    /// A value outside its allowed range.
    #[error("{field} = {value}: allowed {allowed}")]
    OutOfRange {
        /// The field.
        field: &'static str,
        /// The value.
        value: f64,
        /// The allowed range.
        allowed: String,
    },
}

/// Mean and sample standard deviation of `values`, summed in index order (so the result
/// does not depend on how the values were produced). `(NaN, NaN)` for an empty slice; the
/// standard deviation is 0 for a single value.
pub fn mean_std(values: &[f64]) -> (f64, f64) {
    let n = values.len();
    if n == 0 {
        return (f64::NAN, f64::NAN);
    }
    let mean = values.iter().sum::<f64>() / n as f64;
    if n == 1 {
        return (mean, 0.0);
    }
    let ss: f64 = values.iter().map(|v| (v - mean) * (v - mean)).sum();
    (mean, (ss / (n - 1) as f64).sqrt())
}

/// Ranks of `v` from 1, ties given their mean rank.
fn ranks(v: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..v.len()).collect();
    idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let mut r = vec![0.0; v.len()];
    let mut k = 0;
    while k < idx.len() {
        let mut e = k;
        while e + 1 < idx.len() && v[idx[e + 1]] == v[idx[k]] {
            e += 1;
        }
        for &i in &idx[k..=e] {
            r[i] = 0.5 * (k + e) as f64 + 1.0;
        }
        k = e + 1;
    }
    r
}

/// Spearman's rank correlation of the pairs (None below 3 pairs or with no spread).
pub fn spearman(pairs: &[(f64, f64)]) -> Option<f64> {
    if pairs.len() < 3 {
        return None;
    }
    let a = ranks(&pairs.iter().map(|p| p.0).collect::<Vec<_>>());
    let b = ranks(&pairs.iter().map(|p| p.1).collect::<Vec<_>>());
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let cov: f64 = a.iter().zip(&b).map(|(x, y)| (x - ma) * (y - mb)).sum();
    let va: f64 = a.iter().map(|x| (x - ma).powi(2)).sum();
    let vb: f64 = b.iter().map(|y| (y - mb).powi(2)).sum();
    if va <= 0.0 || vb <= 0.0 {
        return None;
    }
    Some(cov / (va * vb).sqrt())
}

/// A histogram with equal bins `[lower + i w, lower + (i + 1) w)`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Histogram {
    /// Lower edge of the first bin.
    pub lower: f64,
    /// Bin width `w`.
    pub bin_width: f64,
    /// Number of samples in each bin.
    pub counts: Vec<u64>,
    /// Probability density in each bin: `count / (n w)`.
    pub density: Vec<f64>,
}

impl Histogram {
    /// Bins `values` (all `>= lower`, finite) with width `bin_width > 0`; the last bin is the
    /// one holding the largest value.
    pub fn new(values: &[f64], lower: f64, bin_width: f64) -> Result<Self, StatsError> {
        if values.is_empty() {
            return Err(StatsError::Empty { what: "histogram" });
        }
        if !(bin_width.is_finite() && bin_width > 0.0) {
            return Err(StatsError::OutOfRange {
                field: "bin_width",
                value: bin_width,
                allowed: "(0, inf)".into(),
            });
        }
        let index = |v: f64| (((v - lower) / bin_width).floor().max(0.0)) as usize;
        let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let nbins = index(max) + 1;
        if nbins > 10_000_000 {
            return Err(StatsError::OutOfRange {
                field: "bin_width",
                value: bin_width,
                allowed: format!(
                    "at least {} for this data (10^7 bins at most)",
                    (max - lower) / 1e7
                ),
            });
        }
        let mut counts = vec![0u64; nbins];
        for &v in values {
            counts[index(v).min(nbins - 1)] += 1;
        }
        let norm = 1.0 / (values.len() as f64 * bin_width);
        let density = counts.iter().map(|&c| c as f64 * norm).collect();
        Ok(Self {
            lower,
            bin_width,
            counts,
            density,
        })
    }

    /// Centre of the fullest bin (the first one on a tie): the most probable value.
    pub fn mode(&self) -> f64 {
        let mut best = 0usize;
        for (i, &c) in self.counts.iter().enumerate() {
            if c > self.counts[best] {
                best = i;
            }
        }
        self.lower + (best as f64 + 0.5) * self.bin_width
    }
}

/// How the p-value of the two-sample K-S test is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum KsMethod {
    /// Exact when `n m <= 10,000`, asymptotic otherwise.
    Auto,
    /// Exact null distribution (counting lattice paths, no ties assumed).
    Exact,
    /// Asymptotic Kolmogorov distribution with the small-sample correction of Stephens.
    Asymptotic,
}

/// Result of a two-sample Kolmogorov-Smirnov test.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct KsTest {
    /// `D = sup_x |F_a(x) - F_b(x)|` (the `k` of Table 4 of the source).
    pub statistic: f64,
    /// `P(D' >= D)` under the null hypothesis that both samples come from one continuous
    /// distribution.
    pub p_value: f64,
    /// The method actually used (never `Auto`).
    pub method: KsMethod,
    /// Sizes of the two samples.
    pub n: (usize, usize),
}

/// The Kolmogorov survival function
/// `Q_KS(lambda) = 2 sum_{j>=1} (-1)^{j-1} exp(-2 j^2 lambda^2)` (1 at `lambda = 0`); for
/// `lambda < 1.18` the equivalent theta-function form
/// `1 - sqrt(2 pi)/lambda sum_{j>=1} exp(-(2j-1)^2 pi^2 / (8 lambda^2))` is summed instead,
/// because the first series converges slowly there.
pub fn kolmogorov_q(lambda: f64) -> f64 {
    if lambda <= 0.0 {
        return 1.0;
    }
    if lambda < 1.18 {
        let pi2 = std::f64::consts::PI * std::f64::consts::PI;
        let y = -pi2 / (8.0 * lambda * lambda);
        let s: f64 = (1..=8)
            .map(|j| {
                let k = (2 * j - 1) as f64;
                (k * k * y).exp()
            })
            .sum();
        (1.0 - (2.0 * std::f64::consts::PI).sqrt() / lambda * s).clamp(0.0, 1.0)
    } else {
        let mut s = 0.0;
        for j in 1..=100 {
            let jf = j as f64;
            let term = (-2.0 * jf * jf * lambda * lambda).exp();
            s += if j % 2 == 1 { term } else { -term };
            if term < 1e-17 {
                break;
            }
        }
        (2.0 * s).clamp(0.0, 1.0)
    }
}

/// Two-sample Kolmogorov-Smirnov test (section 4.4.1.1, Table 4).
///
/// Statistic: `D = sup_x |F_a(x) - F_b(x)|` over the empirical CDFs (ties are handled by
/// stepping over all equal values at once).
///
/// p-value:
/// - asymptotic: `p = Q_KS( (sqrt(n_e) + 0.12 + 0.11 / sqrt(n_e)) D )`, `n_e = n m / (n + m)`
///   (Stephens 1970; Press et al., Numerical Recipes, 14.3), [`kolmogorov_q`];
/// - exact: `p = P(D' >= D)` for two samples of sizes `n, m` drawn from one continuous
///   distribution, `1 -` the probability that a uniformly random interleaving of the samples
///   keeps `|i/n - j/m| < D` at every step (lattice-path recursion over `(i, j)` with the
///   transition probabilities of the random interleaving, `O(n m)`). With ties in the data
///   the exact value is that of the continuous null (conservative).
pub fn ks_two_sample(a: &[f64], b: &[f64], method: KsMethod) -> Result<KsTest, StatsError> {
    if a.is_empty() || b.is_empty() {
        return Err(StatsError::Empty {
            what: "two-sample K-S test",
        });
    }
    if let Some(&x) = a.iter().chain(b).find(|x| !x.is_finite()) {
        return Err(StatsError::OutOfRange {
            field: "ks_sample",
            value: x,
            allowed: "finite".into(),
        });
    }
    let mut xa = a.to_vec();
    let mut xb = b.to_vec();
    xa.sort_by(f64::total_cmp);
    xb.sort_by(f64::total_cmp);
    let (n, m) = (xa.len(), xb.len());
    let (mut i, mut j) = (0usize, 0usize);
    // D * n * m as an integer: |i m - j n|.
    let mut dmax: u64 = 0;
    while i < n || j < m {
        let x = match (xa.get(i), xb.get(j)) {
            (Some(&p), Some(&q)) => p.min(q),
            (Some(&p), None) => p,
            (None, Some(&q)) => q,
            (None, None) => unreachable!(),
        };
        while i < n && xa[i] == x {
            i += 1;
        }
        while j < m && xb[j] == x {
            j += 1;
        }
        let d = (i as i64 * m as i64 - j as i64 * n as i64).unsigned_abs();
        dmax = dmax.max(d);
    }
    let statistic = dmax as f64 / (n as f64 * m as f64);
    let use_exact = match method {
        KsMethod::Exact => true,
        KsMethod::Asymptotic => false,
        KsMethod::Auto => (n as u64) * (m as u64) <= 10_000,
    };
    if use_exact {
        Ok(KsTest {
            statistic,
            p_value: ks_exact_p(n, m, dmax),
            method: KsMethod::Exact,
            n: (n, m),
        })
    } else {
        Ok(KsTest {
            statistic,
            p_value: ks_asymptotic_p(n, m, statistic),
            method: KsMethod::Asymptotic,
            n: (n, m),
        })
    }
}

/// Asymptotic two-sample p-value with Stephens' correction (see [`ks_two_sample`]).
pub fn ks_asymptotic_p(n: usize, m: usize, d: f64) -> f64 {
    let ne = (n as f64 * m as f64) / (n + m) as f64;
    let s = ne.sqrt();
    kolmogorov_q((s + 0.12 + 0.11 / s) * d)
}

/// Exact `P(D' >= D)`, with `d_int = D n m` (an integer).
fn ks_exact_p(n: usize, m: usize, d_int: u64) -> f64 {
    if d_int == 0 {
        return 1.0;
    }
    let inside =
        |i: usize, j: usize| ((i as i64 * m as i64 - j as i64 * n as i64).unsigned_abs()) < d_int;
    let tot = n + m;
    // p[j] = probability that the random path reaches (i, j) staying inside.
    let mut p = vec![0.0f64; m + 1];
    p[0] = 1.0;
    for j in 1..=m {
        let left = tot - (j - 1); // elements left before step j (at i = 0)
        p[j] = if inside(0, j) {
            p[j - 1] * (m - (j - 1)) as f64 / left as f64
        } else {
            0.0
        };
    }
    for i in 1..=n {
        let mut prev = 0.0; // p at (i, j - 1)
        for (j, pj) in p.iter_mut().enumerate() {
            let left = tot - (i - 1 + j); // remaining before the step into (i, j) from (i-1, j)
            let from_below = *pj * (n - (i - 1)) as f64 / left as f64;
            let from_left = if j > 0 {
                let left2 = tot - (i + j - 1);
                prev * (m - (j - 1)) as f64 / left2 as f64
            } else {
                0.0
            };
            let v = if inside(i, j) {
                from_below + from_left
            } else {
                0.0
            };
            *pj = v;
            prev = v;
        }
    }
    (1.0 - p[m]).clamp(0.0, 1.0)
}

/// First Wasserstein (earth mover's) distance between two empirical distributions,
/// `W1 = integral |F_a(x) - F_b(x)| dx`, in the units of the samples. Unlike the K-S
/// statistic it moves continuously when the sample points move, which keeps a fit objective
/// built on common random numbers free of the jumps that atoms of the walk's exit-time
/// distribution cause in `D`.
pub fn wasserstein1(a: &[f64], b: &[f64]) -> Result<f64, StatsError> {
    if a.is_empty() || b.is_empty() {
        return Err(StatsError::Empty {
            what: "Wasserstein distance",
        });
    }
    let mut a = a.to_vec();
    let mut b = b.to_vec();
    a.sort_by(f64::total_cmp);
    b.sort_by(f64::total_cmp);
    let (na, nb) = (a.len() as f64, b.len() as f64);
    let (mut i, mut j) = (0usize, 0usize);
    let mut x = a[0].min(b[0]);
    let mut w = 0.0;
    while i < a.len() || j < b.len() {
        let next = match (a.get(i), b.get(j)) {
            (Some(&p), Some(&q)) => p.min(q),
            (Some(&p), None) => p,
            (None, Some(&q)) => q,
            (None, None) => break,
        };
        w += (i as f64 / na - j as f64 / nb).abs() * (next - x);
        x = next;
        while i < a.len() && a[i] <= x {
            i += 1;
        }
        while j < b.len() && b[j] <= x {
            j += 1;
        }
    }
    Ok(w)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spearman_of_monotone_pairs_is_one() {
        let p = [(0.1, 0.2), (0.3, 0.25), (0.2, 0.21), (0.5, 0.4)];
        assert!((spearman(&p).unwrap() - 1.0).abs() < 1e-12);
        let q: Vec<(f64, f64)> = p.iter().map(|&(a, b)| (a, -b)).collect();
        assert!((spearman(&q).unwrap() + 1.0).abs() < 1e-12);
        assert!(spearman(&p[..2]).is_none());
    }

    #[test]
    fn moments_and_histogram() {
        let (m, s) = mean_std(&[1.0, 2.0, 3.0, 4.0]);
        assert!((m - 2.5).abs() < 1e-15);
        assert!((s - (5.0f64 / 3.0).sqrt()).abs() < 1e-15);
        let h = Histogram::new(&[0.05, 0.15, 0.16, 0.31], 0.0, 0.1).unwrap();
        assert_eq!(h.counts, vec![1, 2, 0, 1]);
        assert!((h.mode() - 0.15).abs() < 1e-12);
        let total: f64 = h.density.iter().map(|d| d * h.bin_width).sum();
        assert!((total - 1.0).abs() < 1e-12);
        assert!(Histogram::new(&[], 0.0, 0.1).is_err());
        assert!(Histogram::new(&[1.0], 0.0, 0.0).is_err());
    }

    #[test]
    fn ks_statistic_of_known_samples() {
        // Disjoint samples: D = 1.
        let t = ks_two_sample(&[1.0, 2.0, 3.0], &[4.0, 5.0], KsMethod::Asymptotic).unwrap();
        assert!((t.statistic - 1.0).abs() < 1e-15);
        // Identical samples (with ties): D = 0, p = 1.
        let t = ks_two_sample(&[1.0, 1.0, 2.0], &[2.0, 1.0, 1.0], KsMethod::Asymptotic).unwrap();
        assert_eq!(t.statistic, 0.0);
        assert_eq!(t.p_value, 1.0);
        // Hand-computed: a = {1, 2, 3, 4}, b = {2.5, 3.5}: after 2 F_a = 0.5, F_b = 0 -> 0.5.
        let t = ks_two_sample(&[1.0, 2.0, 3.0, 4.0], &[2.5, 3.5], KsMethod::Asymptotic).unwrap();
        assert!((t.statistic - 0.5).abs() < 1e-15);
        assert!(ks_two_sample(&[], &[1.0], KsMethod::Auto).is_err());
    }

    #[test]
    fn wasserstein_distance_of_known_samples() {
        // A shift by 0.5 moves every point by 0.5.
        let a = [1.0, 2.0, 3.0];
        let b = [1.5, 2.5, 3.5];
        assert!((wasserstein1(&a, &b).unwrap() - 0.5).abs() < 1e-15);
        // {0} against {0, 1}: half the mass moves by 1.
        assert!((wasserstein1(&[0.0], &[0.0, 1.0]).unwrap() - 0.5).abs() < 1e-15);
        assert_eq!(wasserstein1(&a, &a).unwrap(), 0.0);
        assert!(wasserstein1(&a, &[]).is_err());
    }
}
