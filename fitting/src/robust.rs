//! A covariance of the fitted parameters that holds for residuals correlated in time and in
//! depth: the sandwich (heteroscedasticity- and autocorrelation-consistent, HAC) estimator.
//!
//! The fitted values are a grid, `nt` profiles of `nb` bins, flattened `[time][bin]`. With
//! weighted residuals `r_i` and weighted Jacobian rows `J_i` at the optimum, `H = J^T J` and
//! score contributions `g_i = J_i r_i`,
//!
//! `M = sum_{i,j} w(|t_i - t_j| / S_t) w(|y_i - y_j| / S_y) g_i g_j^T`,
//! `Cov_rob(u) = n / (n - k) H^{-1} M H^{-1}`,
//!
//! lags counted in profiles (`t`) and bins (`y`) of the fitted grid (a lag in profiles is a
//! lag in time where the profiles are evenly spaced, as a simulation writes them; for an
//! unevenly spaced record the fit records the spacing, `Fit::profile_spacing`, and the
//! report says the interval is approximate), `w` the Bartlett kernel
//! `w(x) = 1 - x` for `x < 1`, else 0 (Newey & West 1987; its product over the two lags is the
//! spatial form of Conley 1999, and it is positive semi-definite, since the Bartlett kernel's
//! transform, the Fejer kernel, is non-negative). With independent residuals of unit variance
//! `M -> H` and `Cov_rob -> H^{-1}`; with a homogeneous misfit of variance `chi2_red` it tends
//! to `chi2_red H^{-1}`, the model-based covariance `max(1, chi2_red) H^{-1}` of the engine.
//!
//! Correlation along `t` is long (the same particles sit in a bin for many consecutive
//! profiles: an AR(1)-like decay over ~10 profiles), and a kernel estimate alone is then
//! biased far low: the scores sum to zero at the optimum, so a bandwidth that reaches the
//! correlation length of a short record removes most of the variance it should measure.
//! The scores are therefore prewhitened along `t` first (Andrews & Monahan 1992):
//! `rho_t` the lag-1 autocorrelation of `r` pooled over the bins (clamped to
//! `[-0.9, 0.97]`; none with fewer than 3 profiles), `h_{i,k} = g_{i,k} - rho_t g_{i-1,k}`
//! for the profiles after the first, the kernel estimate `M_h` of the whitened scores, and
//! `M = n / n_h M_h / (1 - rho_t)^2` (recoloured; `n_h` the whitened values). Correlation
//! along `y` is short (neighbouring bins overlap and share particles over a few bins) and is
//! left to the kernel alone: prewhitening it too, an AR(1) model of a short moving average,
//! overstated the variance about twofold on the synthetic data of docs/fitting.md.
//!
//! Bandwidths from the whitened residuals (Andrews 1991, the AR(1) plug-in for the Bartlett
//! kernel): `rho` their lag-1 autocorrelation pooled over the sequences (along `t` within
//! every bin, along `y` within every profile), `a = 4 rho^2 / ((1 - rho)^2 (1 + rho)^2)`,
//! `S = 1.1447 (a N)^{1/3}` with `N` the sequence length, at least 1 (lag 0 only) and at
//! most `N`. Uncorrelated residuals give `S` near 1: lag 0 and a little of lag 1, so the
//! estimator reduces to the independent-errors sandwich `H^{-1} (sum g g^T) H^{-1}`.
//! The cost is `O(n S_t S_y k^2)`: the loop runs over the lags, never over all pairs.

use crate::linalg::Mat;
use serde::Serialize;

/// The bandwidths of a robust covariance and the correlations they come from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Bandwidths {
    /// Bartlett bandwidth along `t`, in profiles, of the prewhitened scores (lags below it get
    /// weight `1 - lag / S_t`).
    pub t: f64,
    /// Bartlett bandwidth along `y`, in bins.
    pub y: f64,
    /// Pooled lag-1 autocorrelation of the weighted residuals along `t` (within each bin):
    /// the prewhitening coefficient (0 with fewer than 3 profiles).
    pub rho_t: f64,
    /// Pooled lag-1 autocorrelation along `y` (within each profile), for the record.
    pub rho_y: f64,
}

/// The pooled lag-1 autocorrelation of `r` (`nt` rows of `nb`), along `t` (within each
/// column) or along `y` (within each row): `sum r_a r_b / sum r^2` over neighbouring pairs
/// and all values (the residuals of a least-squares fit are centred by the fit itself).
pub fn lag1(r: &[f64], nb: usize, along_t: bool) -> f64 {
    let nt = r.len() / nb.max(1);
    let den: f64 = r.iter().map(|x| x * x).sum();
    if den <= 0.0 || !den.is_finite() {
        return 0.0;
    }
    let mut num = 0.0;
    if along_t {
        for i in 1..nt {
            for k in 0..nb {
                num += r[(i - 1) * nb + k] * r[i * nb + k];
            }
        }
    } else {
        for i in 0..nt {
            for k in 1..nb {
                num += r[i * nb + k - 1] * r[i * nb + k];
            }
        }
    }
    num / den
}

/// Andrews' (1991) AR(1) plug-in bandwidth of the Bartlett kernel for a sequence of `len`
/// values with lag-1 autocorrelation `rho` (clamped to `[-0.97, 0.97]`), within `[1, len]`.
pub fn bartlett_bandwidth(rho: f64, len: usize) -> f64 {
    let rho = if rho.is_finite() {
        rho.clamp(-0.97, 0.97)
    } else {
        0.0
    };
    let a = 4.0 * rho * rho / ((1.0 - rho).powi(2) * (1.0 + rho).powi(2));
    let s = 1.1447 * (a * len as f64).cbrt();
    s.clamp(1.0, (len as f64).max(1.0))
}

/// Bartlett weight of lag `l` with bandwidth `s`.
fn bartlett(l: usize, s: f64) -> f64 {
    (1.0 - l as f64 / s).max(0.0)
}

/// The meat `M` of the sandwich for score rows `g` (`n = nt nb` rows of `q` components,
/// flattened `[time][bin]`) with bandwidths `st` (profiles) and `sy` (bins).
pub fn meat(g: &[Vec<f64>], nb: usize, st: f64, sy: f64) -> Mat {
    let q = g.first().map_or(0, Vec::len);
    let nt = g.len() / nb.max(1);
    let mut m = vec![vec![0.0; q]; q];
    let lt = (st.ceil() as usize).min(nt);
    let ly = (sy.ceil() as usize).min(nb);
    // Lags in t: 0 and both signs (dt > 0 counted with its transpose); in y both signs.
    for dt in 0..lt {
        let wt = bartlett(dt, st);
        if wt <= 0.0 {
            continue;
        }
        for dy in -(ly as isize - 1)..=(ly as isize - 1) {
            let wy = bartlett(dy.unsigned_abs(), sy);
            if wy <= 0.0 || (dt == 0 && dy < 0) {
                continue;
            }
            // Pairs (i, k) and (i + dt, k + dy); for dt = 0, dy > 0 also gives its transpose.
            let w = wt * wy;
            let twice = dt > 0 || dy > 0;
            let mut acc = vec![vec![0.0; q]; q];
            for i in 0..nt - dt {
                for k in 0..nb {
                    let k2 = k as isize + dy;
                    if k2 < 0 || k2 >= nb as isize {
                        continue;
                    }
                    let (a, b) = (&g[i * nb + k], &g[(i + dt) * nb + k2 as usize]);
                    for x in 0..q {
                        for y in 0..q {
                            acc[x][y] += a[x] * b[y];
                        }
                    }
                }
            }
            for x in 0..q {
                for y in 0..q {
                    m[x][y] += w * if twice {
                        acc[x][y] + acc[y][x]
                    } else {
                        acc[x][y]
                    };
                }
            }
        }
    }
    m
}

/// The robust covariance of the parameters `free` (indices into the Jacobian's columns) from
/// the Jacobian `jac` (`n` rows) and residuals `r` of a grid of `nb` bins per profile, given
/// `h_inv`, the (pseudo-)inverse of `J^T J` over `free`; `k` is the number of parameters of
/// the model (the small-sample factor `n / (n - k)`). Returns the covariance over `free` and
/// the bandwidths; `None` where the values do not form whole profiles of `nb` bins.
pub fn sandwich(
    jac: &[Vec<f64>],
    r: &[f64],
    nb: usize,
    free: &[usize],
    h_inv: &Mat,
    k: usize,
) -> Option<(Mat, Bandwidths)> {
    let n = r.len();
    if nb == 0 || !n.is_multiple_of(nb) || n <= k || jac.len() != n {
        return None;
    }
    let nt = n / nb;
    // AR(1) prewhitening along t (Andrews & Monahan 1992), where there are at least 3 profiles.
    let rho_t = if nt >= 3 {
        lag1(r, nb, true).clamp(-0.9, MAX_RHO)
    } else {
        0.0
    };
    let rho_y = lag1(r, nb, false);
    let st = usize::from(rho_t != 0.0);
    let nt2 = nt - st;
    // The filter (1 - rho_t L_t) on the value of profile i, bin k.
    let white = |f: &dyn Fn(usize) -> f64, i: usize, k: usize| -> f64 {
        if st == 1 {
            f(i * nb + k) - rho_t * f((i - 1) * nb + k)
        } else {
            f(i * nb + k)
        }
    };
    let mut rw = Vec::with_capacity(nt2 * nb);
    let mut g = Vec::with_capacity(nt2 * nb);
    for i in st..nt {
        for k in 0..nb {
            rw.push(white(&|m| r[m], i, k));
            g.push(
                free.iter()
                    .map(|&j| white(&|m| jac[m][j] * r[m], i, k))
                    .collect::<Vec<f64>>(),
            );
        }
    }
    // Bandwidths for what correlation the AR(1) filters leave.
    let bw = Bandwidths {
        t: bartlett_bandwidth(lag1(&rw, nb, true), nt2),
        y: bartlett_bandwidth(lag1(&rw, nb, false), nb),
        rho_t,
        rho_y,
    };
    let mut m = meat(&g, nb, bw.t, bw.y);
    // Recolour, and count the profile the filter used up.
    let recolour = n as f64 / g.len() as f64 / (1.0 - rho_t).powi(2);
    for row in &mut m {
        for x in row.iter_mut() {
            *x *= recolour;
        }
    }
    let q = free.len();
    let factor = n as f64 / (n - k) as f64;
    // H^{-1} M H^{-1}.
    let hm: Mat = (0..q)
        .map(|a| {
            (0..q)
                .map(|b| (0..q).map(|c| h_inv[a][c] * m[c][b]).sum())
                .collect()
        })
        .collect();
    let cov: Mat = (0..q)
        .map(|a| {
            (0..q)
                .map(|b| factor * (0..q).map(|c| hm[a][c] * h_inv[c][b]).sum::<f64>())
                .collect()
        })
        .collect();
    Some((cov, bw))
}

/// The largest lag-1 correlation the prewhitening uses (`1 / (1 - rho)^2` = 1100 there).
const MAX_RHO: f64 = 0.97;

/// The reported covariance: `robust` rescaled so that no parameter's variance falls below
/// its model-based one, `C = F R F` with `F = diag(max(1, sqrt(m_ii / r_ii)))` (`R` robust,
/// `m` model-based). It keeps the robust correlations and stays positive semi-definite (a
/// congruence). The model-based covariance is the floor because the stated `c_err` already
/// sets a precision the data cannot beat; the robust one is a noisy estimate that may fall
/// below it by chance where the residuals are in fact independent (docs/fitting.md,
/// "Correlated residuals").
pub fn at_least(robust: &Mat, model: &Mat) -> Mat {
    let p = robust.len();
    let f: Vec<f64> = (0..p)
        .map(|i| {
            let (r, m) = (robust[i][i], model[i][i]);
            if r > 0.0 && m > r {
                (m / r).sqrt()
            } else {
                1.0
            }
        })
        .collect();
    (0..p)
        .map(|i| (0..p).map(|j| f[i] * robust[i][j] * f[j]).collect())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bandwidth_follows_the_correlation() {
        // Uncorrelated: lag 0 only; AR(1) 0.85 over 40 profiles: a = 37.5, S = 1.1447 (1500)^(1/3).
        assert_eq!(bartlett_bandwidth(0.0, 40), 1.0);
        let a = 4.0 * 0.85f64.powi(2) / (0.15f64.powi(2) * 1.85f64.powi(2));
        let want = 1.1447 * (a * 40.0).cbrt();
        assert!((bartlett_bandwidth(0.85, 40) - want).abs() < 1e-12);
        assert!(bartlett_bandwidth(0.99, 10) <= 10.0);
    }

    #[test]
    fn meat_of_lag_zero_is_the_sum_of_outer_products_and_lags_add_cross_terms() {
        // Two profiles of two bins, one score component: g = [1, 2; 3, 4].
        let g = vec![vec![1.0], vec![2.0], vec![3.0], vec![4.0]];
        let m0 = meat(&g, 2, 1.0, 1.0);
        assert!((m0[0][0] - 30.0).abs() < 1e-12);
        // S_t = 2: lag 1 in t with weight 1/2, pairs (1,3), (2,4): 2 * 0.5 * (3 + 8) = 11.
        let mt = meat(&g, 2, 2.0, 1.0);
        assert!((mt[0][0] - 41.0).abs() < 1e-12, "{mt:?}");
        // S_y = 2: lag 1 in y, pairs (1,2), (3,4): 2 * 0.5 * (2 + 12) = 14.
        let my = meat(&g, 2, 1.0, 2.0);
        assert!((my[0][0] - 44.0).abs() < 1e-12, "{my:?}");
        // Both: adds the diagonal lags (1,4) and (2,3) with weight 1/4: 2 * 0.25 * (4 + 6).
        let mb = meat(&g, 2, 2.0, 2.0);
        assert!(
            (mb[0][0] - (30.0 + 11.0 + 14.0 + 5.0)).abs() < 1e-12,
            "{mb:?}"
        );
    }

    #[test]
    fn independent_unit_residuals_give_about_the_inverse_of_jtj() {
        use rand::SeedableRng;
        use rand_distr_free::normal;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        // A straight line through 40 profiles of 10 bins: c = a + b y.
        let (nt, nb) = (40, 10);
        let jac: Vec<Vec<f64>> = (0..nt * nb)
            .map(|i| vec![1.0, (i % nb) as f64 / nb as f64])
            .collect();
        let r: Vec<f64> = (0..nt * nb).map(|_| normal(&mut rng)).collect();
        let h: Mat = (0..2)
            .map(|a| {
                (0..2)
                    .map(|b| jac.iter().map(|j| j[a] * j[b]).sum())
                    .collect()
            })
            .collect();
        let (h_inv, _) = crate::linalg::spd_inverse(&h, 1e-12);
        let (cov, bw) = sandwich(&jac, &r, nb, &[0, 1], &h_inv, 2).unwrap();
        assert!(bw.t < 2.0 && bw.y < 2.0, "{bw:?}");
        for a in 0..2 {
            let ratio = cov[a][a] / h_inv[a][a];
            assert!((0.75..1.3).contains(&ratio), "{a}: {ratio}");
        }
    }

    #[test]
    fn time_correlated_residuals_widen_the_covariance_by_the_long_run_factor() {
        use rand::SeedableRng;
        use rand_distr_free::normal;
        // A constant (one parameter, J = 1) seen in 5 bins over 400 profiles, the noise
        // AR(1) in time with rho = 0.8: Var(mean) grows by (1 + rho) / (1 - rho) = 9.
        let (nt, nb, rho) = (400, 5, 0.8f64);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut e = vec![0.0; nb];
        let mut r = Vec::new();
        for i in 0..nt {
            for x in e.iter_mut() {
                let z = normal(&mut rng);
                *x = if i == 0 {
                    z
                } else {
                    rho * *x + (1.0 - rho * rho).sqrt() * z
                };
            }
            r.extend(&e);
        }
        let mean = r.iter().sum::<f64>() / r.len() as f64;
        r.iter_mut().for_each(|x| *x -= mean);
        let jac = vec![vec![1.0]; nt * nb];
        let h_inv = vec![vec![1.0 / (nt * nb) as f64]];
        let (cov, bw) = sandwich(&jac, &r, nb, &[0], &h_inv, 1).unwrap();
        assert!((bw.rho_t - rho).abs() < 0.05, "{bw:?}");
        let ratio = cov[0][0] / h_inv[0][0];
        assert!((6.0..13.0).contains(&ratio), "{ratio}");
    }

    #[test]
    fn the_reported_covariance_has_the_larger_variance_and_the_robust_correlation() {
        let robust = vec![vec![4.0, 1.0], vec![1.0, 1.0]];
        let model = vec![vec![1.0, 0.0], vec![0.0, 4.0]];
        let c = at_least(&robust, &model);
        assert_eq!(c[0][0], 4.0);
        assert!((c[1][1] - 4.0).abs() < 1e-12);
        // Correlation 1 / sqrt(4 * 1) = 0.5 kept.
        assert!((c[0][1] / (c[0][0] * c[1][1]).sqrt() - 0.5).abs() < 1e-12);
    }

    /// A standard normal draw (Box-Muller), as the synthetic datasets draw.
    mod rand_distr_free {
        use rand::Rng;
        pub fn normal(rng: &mut rand_chacha::ChaCha8Rng) -> f64 {
            let u1: f64 = rng.random();
            let u2: f64 = rng.random();
            (-2.0 * (1.0 - u1).ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
        }
    }
}
