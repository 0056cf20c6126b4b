//! The evidence for an added term when the residuals are correlated: a likelihood ratio
//! scaled by the variance inflation of the added parameters.
//!
//! `chi^2`, `AIC` and the likelihood-ratio test count every fitted value as independent with
//! the stated error. On DEM data the values are not independent: the same particles sit in
//! a bin for many consecutive profiles and neighbouring bins share particles, so a term that
//! follows one slow fluctuation of the record lowers `chi^2` by far more than an independent
//! realisation of the noise would let it. Under a nested null the likelihood ratio of the
//! added parameters `N` is then not `chi^2_df` but `sum_j lambda_j chi^2_1`, with `lambda_j`
//! the eigenvalues of `[(J^T J)^{-1}]_NN^{-1} [V_rob]_NN`: the robust (sandwich) covariance of
//! the added parameters ([`crate::robust`]) against the one that independent errors of the
//! stated size give (White 1982; Foutz & Srivastava 1977). The first-order correction divides
//! the ratio by their mean (Satorra & Bentler 1994; Rotnitzky & Jewell 1990 for working
//! independence),
//!
//! `s = tr([(J^T J)^{-1}]_NN^{-1} [V_rob]_NN) / |N|`,  `LR_s = LR / s`,
//!
//! and the information criterion follows it as the quasi-AIC of Burnham & Anderson (2002,
//! section 6.2), `delta AIC_s = -LR_s + 2 df`. Both come from the larger of the two models,
//! the one whose residuals are closest to the noise (as the F test takes the larger model's
//! residual variance). With independent residuals `s` is about 1.
//!
//! **The noise alone.** The residuals of a model that still misses physics hold that misfit
//! too, smooth in `t` and `y`, and `s` from them counts it as noise correlation: the scaled
//! rule is then conservative while the model is incomplete. Where a realisation of the
//! noise alone is given on the same grid ([`crate::fit::FitOptions::noise`]: a replica
//! diagnosis gives each realisation the standardised difference from the mean of the
//! others, `(c_i - mean_j c_j) / sqrt(e_i^2 + sum_j e_j^2 / (N - 1)^2)`, which holds no
//! misfit), the meat of the sandwich is built from that noise with the candidate's own
//! Jacobian instead of from its residuals, and so are the pre-test's correlations.
//!
//! The scaling is applied only where the larger model's residuals are correlated beyond
//! chance: their pooled lag-1 autocorrelation along `t` or along `y` ([`crate::robust::Bandwidths`])
//! exceeds `2.576 / sqrt(n)` in size, the two-sided 1 % level of Bartlett's standard error of
//! an autocorrelation of independent values. Otherwise `s = 1`: the sandwich of independent
//! residuals is itself a noisy estimate (its ratio to the model-based variance scatters by
//! 10-20 % on a few hundred values), and scaling by it there would only add that noise to
//! the evidence. `s` is never taken below 1: correlated errors do not make the data say more
//! than independent ones of the stated size. Where no added parameter is free (on a bound,
//! undetermined) or the model adds none, the trace runs over all the larger model's free
//! parameters; without a robust covariance (values that do not form whole profiles) `s = 1`.

use crate::fit::Fit;
use crate::linalg::cholesky_solve;
use crate::stats::chi2_sf;
use serde::Serialize;

/// Which evidence the diagnosis and the discovery accept a candidate by.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum EvidenceRule {
    /// `Scaled` where the scale comes from a realisation of the noise alone
    /// ([`crate::fit::FitOptions::noise`], a replica diagnosis), else `Independent`.
    Auto,
    /// Every value counted as independent with its stated error (the likelihood's own
    /// assumption; the default). The scaled figures are reported beside.
    #[default]
    Independent,
    /// The likelihood ratio divided by the variance inflation `s` of the larger model's
    /// residuals. `s` counts misfit structure left in those residuals as correlation, so on
    /// a model that still misses physics it is conservative (docs/fitting.md).
    Scaled,
}

impl EvidenceRule {
    /// `auto`, `independent` or `scaled`.
    pub fn as_str(&self) -> &'static str {
        match self {
            EvidenceRule::Auto => "auto",
            EvidenceRule::Independent => "independent",
            EvidenceRule::Scaled => "scaled",
        }
    }
}

/// Two-sided 1 % point of the standard normal: the correlation pre-test's threshold in units
/// of `1 / sqrt(n)`.
pub const CORRELATION_Z: f64 = 2.576;

/// The evidence for the larger model `cand` against the nested `base`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Evidence {
    /// Parameters added.
    pub df: usize,
    /// `chi^2(base) - chi^2(cand)`, the values counted as independent.
    pub lr: f64,
    /// The variance inflation `s >= 1` of the added parameters (1 where the pre-test finds
    /// no correlation).
    pub scale: f64,
    /// `lr / scale`.
    pub lr_scaled: f64,
    /// `AIC(cand) - AIC(base)` with the values counted as independent.
    pub delta_aic_independent: f64,
    /// `-lr_scaled + 2 df`: the quasi-AIC difference.
    pub delta_aic: f64,
    /// Upper-tail probability of `lr_scaled` under `chi^2_df` (`None` with `df = 0`).
    pub p_value: Option<f64>,
    /// Upper-tail probability of `lr` under `chi^2_df` (`None` with `df = 0`).
    pub p_value_independent: Option<f64>,
    /// Whether `scale` comes from a realisation of the noise alone
    /// ([`crate::fit::FitOptions::noise`]) rather than from the residuals.
    pub from_noise: bool,
}

impl Evidence {
    /// Whether `rule` takes the scaled evidence here (`Auto`: where the scale is the
    /// noise's).
    pub fn scaled_by(&self, rule: EvidenceRule) -> bool {
        match rule {
            EvidenceRule::Auto => self.from_noise,
            EvidenceRule::Independent => false,
            EvidenceRule::Scaled => true,
        }
    }

    /// `(delta AIC, p-value)` by `rule`.
    pub fn by(&self, rule: EvidenceRule) -> (f64, Option<f64>) {
        if self.scaled_by(rule) {
            (self.delta_aic, self.p_value)
        } else {
            (self.delta_aic_independent, self.p_value_independent)
        }
    }
}

/// Whether the values behind `bw` (`n` of them) are correlated beyond chance (the pre-test
/// above).
fn correlated(bw: &crate::robust::Bandwidths, n: usize) -> bool {
    let rho = bw.rho_t.abs().max(bw.rho_y.abs());
    rho.is_finite() && rho * (n as f64).sqrt() > CORRELATION_Z
}

/// The sandwich `s` is taken from: that of a given noise realisation where the fit has one
/// ([`crate::fit::FitOptions::noise`]), else that of the residuals.
fn sandwich_of(cand: &Fit) -> Option<(&Vec<Vec<f64>>, &crate::robust::Bandwidths)> {
    if let Some((c, bw)) = cand.cov_noise_u.as_ref() {
        return Some((c, bw));
    }
    Some((cand.cov_robust_u.as_ref()?, cand.bandwidths.as_ref()?))
}

/// The variance inflation of the parameters of `cand` named in `added` (all its free
/// parameters where none of them is free), at least 1; 1 without a robust covariance or
/// where the pre-test finds the values uncorrelated.
pub fn inflation(cand: &Fit, added: &[usize]) -> f64 {
    let Some((rob, bw)) = sandwich_of(cand) else {
        return 1.0;
    };
    if !correlated(bw, cand.n_points) {
        return 1.0;
    }
    let free = |i: &usize| {
        let p = &cand.params[*i];
        p.at_bound.is_none()
            && !p.undetermined
            && cand.cov_model_u[*i][*i] > 0.0
            && rob[*i][*i] > 0.0
    };
    let mut set: Vec<usize> = added.iter().copied().filter(free).collect();
    if set.is_empty() {
        set = (0..cand.params.len()).filter(free).collect();
    }
    if set.is_empty() {
        return 1.0;
    }
    // A = [(J^T J)^{-1}]_NN (the model-based covariance without its chi2_red factor),
    // B = [V_rob]_NN; tr(A^{-1} B) column by column.
    let scale = cand.cov_scale.max(f64::MIN_POSITIVE);
    let a: Vec<Vec<f64>> = set
        .iter()
        .map(|&i| {
            set.iter()
                .map(|&j| cand.cov_model_u[i][j] / scale)
                .collect()
        })
        .collect();
    let mut trace = 0.0;
    for (c, &j) in set.iter().enumerate() {
        let b: Vec<f64> = set.iter().map(|&i| rob[i][j]).collect();
        match cholesky_solve(&a, &b) {
            Some(x) => trace += x[c],
            // A singular block: the diagonal ratios instead.
            None => {
                trace = set
                    .iter()
                    .map(|&i| rob[i][i] / (cand.cov_model_u[i][i] / scale))
                    .sum();
                break;
            }
        }
    }
    let s = trace / set.len() as f64;
    if s.is_finite() { s.max(1.0) } else { 1.0 }
}

/// The indices of the parameters of `cand` that `base` does not have (by name).
pub fn added_params(base: &Fit, cand: &Fit) -> Vec<usize> {
    cand.params
        .iter()
        .enumerate()
        .filter(|(_, p)| !base.params.iter().any(|b| b.name == p.name))
        .map(|(i, _)| i)
        .collect()
}

/// The evidence for `cand` (the larger model) against `base`.
pub fn compare(base: &Fit, cand: &Fit) -> Evidence {
    let df = cand.n_params.saturating_sub(base.n_params);
    let lr = base.chi2 - cand.chi2;
    let scale = inflation(cand, &added_params(base, cand));
    let lr_scaled = lr / scale;
    let delta_aic_independent = cand.aic - base.aic;
    // The AICs differ by -LR + 2 df plus the change of the normalisation, which is zero for
    // the same observed values; keep it, scaled as the rest of -2 log L.
    let norm = delta_aic_independent + lr - 2.0 * df as f64;
    Evidence {
        df,
        lr,
        scale,
        lr_scaled,
        delta_aic_independent,
        delta_aic: norm / scale - lr_scaled + 2.0 * df as f64,
        p_value: (df > 0).then(|| chi2_sf(lr_scaled.max(0.0), df as f64)),
        p_value_independent: (df > 0).then(|| chi2_sf(lr.max(0.0), df as f64)),
        from_noise: cand.cov_noise_u.is_some(),
    }
}
