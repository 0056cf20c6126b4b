//! The agreement of the consensus parameters across the replicas (step 5 of the module
//! docs of [`crate::replicas`]): Cochran's `Q` per parameter, the bound pairs, and Holm over
//! the parameters.

use crate::fit::Fit;
use serde::Serialize;

/// The family-wise level of the agreement: the consensus parameters are judged together, so
/// that an exactly reproducible case is called "not reproducible" in at most 5 % of the
/// replica sets, however many parameters the model has.
pub const FAMILY_ALPHA: f64 = 0.05;

/// One parameter of the consensus model across the replicas.
#[derive(Debug, Clone, Serialize)]
pub struct ParamAgreement {
    /// Parameter name.
    pub name: String,
    /// Estimate per replica.
    pub values: Vec<f64>,
    /// Standard error per replica (`None` on a bound or undetermined).
    pub std_errs: Vec<Option<f64>>,
    /// Whether the comparison is made on the logarithm (a log-scaled parameter: its
    /// intervals are symmetric there).
    pub log_scale: bool,
    /// Largest `|z|` over the pairs of replicas with standard errors (on the log for a
    /// log-scaled parameter).
    pub max_abs_z: Option<f64>,
    /// The same with the model-based standard errors (independent errors), for comparison.
    pub max_abs_z_model: Option<f64>,
    /// Homogeneity p-value of this parameter across the replicas: Cochran's `Q` of the
    /// replicas with standard errors against `chi^2_{N-1}`, and for every pair with a replica
    /// on a bound the two-sided p of the other's estimate against that bound (both on the
    /// same bound: 1, on opposite bounds: 0), the smallest of these times their number
    /// (Bonferroni within the parameter). `None` where an error is missing otherwise
    /// (undetermined).
    pub p_value: Option<f64>,
    /// `p_value` adjusted over all the consensus parameters (Holm): the parameter agrees
    /// when it exceeds [`FAMILY_ALPHA`].
    pub p_adjusted: Option<f64>,
    /// The verdict: consistent across the replicas at the family-wise 5 % level
    /// (`p_adjusted > 0.05`); `false` where an error is missing (undetermined).
    pub agrees: bool,
    /// The stricter reading, kept for comparison: every pair on its own within 95 %
    /// (`|z| <= 1.96`, or the other's 95 % interval reaching a replica's bound). Its rate
    /// of false disagreement grows with the number of pairs and parameters (docs/fitting.md).
    pub pairs_within_95: bool,
    /// Pairs judged by the bound rule (one replica on a bound), with whether they agreed at
    /// 95 % on their own.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub bound_pairs: Vec<BoundPair>,
    /// Across-replica scatter over the stated errors, `Q / (N - 1)` (about 1 when they are
    /// honest).
    pub spread_ratio: Option<f64>,
}

/// One pair of replicas of which at least one ended on a bound of the parameter.
#[derive(Debug, Clone, Serialize)]
pub struct BoundPair {
    /// The replicas (indices into the datasets).
    pub replicas: [usize; 2],
    /// Whether the pair is consistent at 95 % on its own.
    pub agrees: bool,
    /// Its two-sided p-value (see [`ParamAgreement::p_value`]).
    pub p_value: Option<f64>,
}

/// One replica's estimate of a parameter as the agreement needs it.
#[derive(Debug, Clone, Copy)]
pub struct Estimate {
    /// The value (the bound itself where it ended on one).
    pub value: f64,
    /// Reported standard error (`None` on a bound or undetermined).
    pub std_err: Option<f64>,
    /// Model-based standard error.
    pub std_err_model: Option<f64>,
    /// The bound it ended on.
    pub at_bound: Option<crate::engine::Bound>,
    /// Whether the parameter is fitted on its logarithm.
    pub log_scale: bool,
}

impl Estimate {
    /// The estimate of parameter `i` of a fit.
    pub fn of(fit: &Fit, i: usize) -> Estimate {
        let p = &fit.params[i];
        Estimate {
            value: p.value,
            std_err: p.std_err,
            std_err_model: p.std_err_model,
            at_bound: p.at_bound,
            log_scale: p.log_scale,
        }
    }

    /// The value and a standard error on the scale of the comparison (the log for a
    /// log-scaled parameter, where `se / value` is the standard error of `ln value`).
    fn scaled(&self, se: Option<f64>) -> (f64, Option<f64>) {
        let se = se.filter(|s| *s > 0.0 && s.is_finite());
        if self.log_scale && self.value > 0.0 {
            (self.value.ln(), se.map(|s| s / self.value))
        } else {
            (self.value, se)
        }
    }

    fn bound_value(&self) -> f64 {
        self.scaled(None).0
    }
}

/// The two-sided p-value of a pair with `a` on a bound: `b` on the same bound (1) or on the
/// other (0), else how far `b`'s estimate lies from `a`'s bound, on the side the bound
/// allows, in its standard errors (`2 P(Z > s)`); `None` when `b` has no error (undetermined).
fn bound_pair_p(a: &Estimate, b: &Estimate) -> Option<f64> {
    use crate::engine::Bound;
    let bound = a.at_bound?;
    if let Some(other) = b.at_bound {
        let same = other == bound && (a.value - b.value).abs() <= 1e-9 * a.value.abs().max(1.0);
        return Some(if same { 1.0 } else { 0.0 });
    }
    let (x, se) = b.scaled(b.std_err);
    let s = match bound {
        Bound::Lower => (x - a.bound_value()) / se?,
        Bound::Upper => (a.bound_value() - x) / se?,
    };
    Some((2.0 * (1.0 - crate::stats::normal_cdf(s))).min(1.0))
}

/// `|z|` of replicas `a` and `b` on the scale of the comparison, where both have errors.
fn pair_z(v: &[(f64, Option<f64>)], a: usize, b: usize) -> Option<f64> {
    match (v[a].1, v[b].1) {
        (Some(sa), Some(sb)) => Some((v[a].0 - v[b].0).abs() / (sa * sa + sb * sb).sqrt()),
        _ => None,
    }
}

/// The largest pairwise `|z|`.
fn max_z(v: &[(f64, Option<f64>)]) -> Option<f64> {
    let n = v.len();
    (0..n)
        .flat_map(|a| (a + 1..n).filter_map(move |b| pair_z(v, a, b)))
        .reduce(f64::max)
}

/// Cochran's `Q = sum_i (x_i - x_w)^2 / se_i^2` of the values with errors (`x_w` their
/// inverse-variance mean) and the number of them; `None` with fewer than two.
fn cochran_q(v: &[(f64, Option<f64>)]) -> Option<(f64, usize)> {
    let known: Vec<(f64, f64)> = v.iter().filter_map(|&(x, s)| s.map(|s| (x, s))).collect();
    if known.len() < 2 {
        return None;
    }
    let w: f64 = known.iter().map(|(_, s)| 1.0 / (s * s)).sum();
    let mean = known.iter().map(|(x, s)| x / (s * s)).sum::<f64>() / w;
    let q = known.iter().map(|(x, s)| ((x - mean) / s).powi(2)).sum();
    Some((q, known.len()))
}

/// The agreement of one parameter across the replicas, before the adjustment over the
/// parameters ([`adjust_family`] sets `p_adjusted` and `agrees`). See
/// [`ParamAgreement::p_value`] for the test.
pub fn agreement(name: &str, est: &[Estimate]) -> ParamAgreement {
    let n = est.len();
    let reported: Vec<(f64, Option<f64>)> = est.iter().map(|e| e.scaled(e.std_err)).collect();
    let model: Vec<(f64, Option<f64>)> = est.iter().map(|e| e.scaled(e.std_err_model)).collect();
    // The replicas on no bound enter Q; each pair with one on a bound is its own test.
    let free: Vec<(f64, Option<f64>)> = est
        .iter()
        .zip(&reported)
        .filter(|(e, _)| e.at_bound.is_none())
        .map(|(_, v)| *v)
        .collect();
    let undetermined = free.iter().any(|(_, s)| s.is_none());
    let mut pairs_within_95 = n >= 2 && !undetermined;
    let mut tests: Vec<Option<f64>> = Vec::new();
    let mut bound_pairs = Vec::new();
    for a in 0..n {
        for b in a + 1..n {
            let p = if est[a].at_bound.is_some() {
                bound_pair_p(&est[a], &est[b])
            } else if est[b].at_bound.is_some() {
                bound_pair_p(&est[b], &est[a])
            } else {
                let within = pair_z(&reported, a, b).is_some_and(|z| z <= 1.96);
                pairs_within_95 &= within;
                continue;
            };
            let ok = p.is_some_and(|p| p >= 0.05);
            pairs_within_95 &= ok;
            bound_pairs.push(BoundPair {
                replicas: [a, b],
                agrees: ok,
                p_value: p,
            });
            tests.push(p);
        }
    }
    let q = if undetermined { None } else { cochran_q(&free) };
    if let Some((q, k)) = q {
        tests.push(Some(crate::stats::chi2_sf(q, (k - 1) as f64)));
    }
    let p_value = if undetermined || tests.is_empty() || tests.iter().any(Option::is_none) {
        None
    } else {
        let k = tests.len() as f64;
        let min = tests.iter().flatten().fold(1.0f64, |m, &p| m.min(p));
        Some((k * min).min(1.0))
    };
    ParamAgreement {
        name: name.to_string(),
        max_abs_z: max_z(&reported),
        max_abs_z_model: max_z(&model),
        values: est.iter().map(|e| e.value).collect(),
        std_errs: est.iter().map(|e| e.std_err).collect(),
        log_scale: est.first().is_some_and(|e| e.log_scale),
        p_adjusted: p_value,
        agrees: p_value.is_some_and(|p| p > FAMILY_ALPHA),
        p_value,
        pairs_within_95,
        bound_pairs,
        spread_ratio: q.map(|(q, k)| q / (k - 1) as f64),
    }
}

/// Holm's adjustment of the parameters' homogeneity p-values over the family (every
/// consensus parameter): the `r`-th smallest becomes `max_{s <= r} (m - s) p_(s)` (capped at
/// 1), which keeps the chance of calling any parameter of a reproducible case discrepant at
/// [`FAMILY_ALPHA`] under any dependence between them. A parameter without a p-value
/// (undetermined) counts in `m` and never agrees.
pub fn adjust_family(params: &mut [ParamAgreement]) {
    let m = params.len();
    let mut order: Vec<usize> = (0..m).filter(|&i| params[i].p_value.is_some()).collect();
    order.sort_by(|&a, &b| {
        params[a]
            .p_value
            .unwrap()
            .total_cmp(&params[b].p_value.unwrap())
    });
    let mut running = 0.0f64;
    for (r, &i) in order.iter().enumerate() {
        let p = params[i].p_value.unwrap();
        running = running.max(((m - r) as f64 * p).min(1.0));
        params[i].p_adjusted = Some(running);
        params[i].agrees = running > FAMILY_ALPHA;
    }
    for p in params.iter_mut().filter(|p| p.p_value.is_none()) {
        p.p_adjusted = None;
        p.agrees = false;
    }
}

/// The agreement of every consensus parameter across `fits`, adjusted over the family.
pub(super) fn agreement_of(fits: &[Fit]) -> Vec<ParamAgreement> {
    let mut a: Vec<ParamAgreement> = fits[0]
        .params
        .iter()
        .enumerate()
        .map(|(i, p0)| {
            let est: Vec<Estimate> = fits.iter().map(|f| Estimate::of(f, i)).collect();
            agreement(&p0.name, &est)
        })
        .collect();
    adjust_family(&mut a);
    a
}

#[cfg(test)]
mod tests {
    use super::*;

    fn est(value: f64, se: Option<f64>, model: Option<f64>) -> Estimate {
        Estimate {
            value,
            std_err: se,
            std_err_model: model,
            at_bound: None,
            log_scale: false,
        }
    }

    fn ests(values: &[f64], se: &[Option<f64>], model: &[Option<f64>]) -> Vec<Estimate> {
        (0..values.len())
            .map(|i| est(values[i], se[i], model[i]))
            .collect()
    }

    #[test]
    fn agreement_is_cochrans_q_with_the_pairwise_reading_beside_it() {
        // 1.0 +- 0.1 and 1.2 +- 0.1: z = 0.2 / 0.141 = 1.41, Q = z^2 = 2 on 1 dof, p = 0.157.
        let a = agreement(
            "beta",
            &ests(&[1.0, 1.2], &[Some(0.1), Some(0.1)], &[Some(0.05); 2]),
        );
        assert!(a.agrees && a.pairs_within_95);
        assert!((a.max_abs_z.unwrap() - 0.2 / 0.02f64.sqrt()).abs() < 1e-12);
        assert!((a.p_value.unwrap() - 0.157_299_207).abs() < 1e-6, "{a:?}");
        // Spread ratio: values 1.0, 1.2 with errors 0.1: mean 1.1, (1 + 1) / 1 = 2.
        assert!((a.spread_ratio.unwrap() - 2.0).abs() < 1e-12);
        // A third far off: Q = 12.67 on 2 dof, p = 0.0018.
        let b = agreement("beta", &ests(&[1.0, 1.2, 1.5], &[Some(0.1); 3], &[None; 3]));
        assert!(!b.agrees && !b.pairs_within_95 && b.max_abs_z.unwrap() > 3.0);
        assert!((b.p_value.unwrap() - (-12.666_666_7f64 / 2.0).exp()).abs() < 1e-6);
        // Four values whose largest pair is at |z| 2.12 but whose scatter is what four
        // honest estimates give (Q = 5.0 on 3 dof, p = 0.17): the pairwise reading says no,
        // the test of the four together yes.
        let c = agreement(
            "alpha",
            &ests(&[0.0, 1.0, 2.0, 3.0], &[Some(1.0); 4], &[None; 4]),
        );
        assert!(c.agrees && !c.pairs_within_95, "{c:?}");
        assert!((c.spread_ratio.unwrap() - 5.0 / 3.0).abs() < 1e-12);
        // A missing error (undetermined, not on a bound) cannot agree.
        let d = agreement("k_D", &ests(&[1.0, 1.0], &[Some(0.1), None], &[None; 2]));
        assert!(!d.agrees && d.p_value.is_none());
        // The model-based errors give their own |z|: 0.2 / sqrt(2 * 0.05^2) = 2.83.
        assert!((a.max_abs_z_model.unwrap() - 0.2 / 0.005f64.sqrt()).abs() < 1e-12);
        assert!(b.max_abs_z_model.is_none());
    }

    #[test]
    fn a_log_scaled_parameter_is_compared_on_its_logarithm() {
        // 1 +- 0.5 and 3 +- 1.5: the relative errors are 0.5 each, ln 3 / sqrt(0.5) = 1.55.
        let e = |v: f64, s: f64| Estimate {
            log_scale: true,
            ..est(v, Some(s), None)
        };
        let a = agreement("k_K", &[e(1.0, 0.5), e(3.0, 1.5)]);
        assert!(a.log_scale && (a.max_abs_z.unwrap() - 3f64.ln() / 0.5f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn holm_keeps_the_family_wise_level_over_the_parameters() {
        let with_p = |name: &str, p: Option<f64>| {
            let mut a = agreement(name, &ests(&[1.0, 1.0], &[Some(0.1); 2], &[None; 2]));
            a.p_value = p;
            a
        };
        // p = 0.02, 0.03, 0.5 over three parameters: Holm gives 0.06, 0.06, 0.5; none is
        // discrepant at 5 %, although two are below 0.05 on their own.
        let mut f = vec![
            with_p("a", Some(0.03)),
            with_p("b", Some(0.5)),
            with_p("c", Some(0.02)),
        ];
        adjust_family(&mut f);
        let adj: Vec<f64> = f.iter().map(|a| a.p_adjusted.unwrap()).collect();
        for (got, want) in adj.iter().zip([0.06, 0.5, 0.06]) {
            assert!((got - want).abs() < 1e-12, "{adj:?}");
        }
        assert!(f.iter().all(|a| a.agrees));
        // 0.001 times 3 is still discrepant; an undetermined one never agrees.
        let mut g = vec![
            with_p("a", Some(0.001)),
            with_p("b", Some(0.9)),
            with_p("c", None),
        ];
        adjust_family(&mut g);
        assert!(!g[0].agrees && g[1].agrees && !g[2].agrees);
        assert!((g[0].p_adjusted.unwrap() - 0.003).abs() < 1e-12);
    }

    #[test]
    fn a_replica_on_a_bound_agrees_when_the_other_interval_reaches_it() {
        use crate::engine::Bound;
        let on_lower = Estimate {
            value: 0.01,
            std_err: None,
            std_err_model: None,
            at_bound: Some(Bound::Lower),
            log_scale: false,
        };
        // the other replica's estimate 4.0 +- 13.5 lies 0.3 se above the bound: consistent
        let wide = est(4.0, Some(13.5), None);
        let a = agreement("p_0", &[wide, on_lower]);
        assert!(
            a.agrees && a.bound_pairs.len() == 1 && a.bound_pairs[0].agrees,
            "{a:?}"
        );
        // 4.0 +- 0.5 lies 8 se above it: the data of the two disagree
        let narrow = est(4.0, Some(0.5), None);
        let b = agreement("p_0", &[on_lower, narrow]);
        assert!(!b.agrees && b.p_value.unwrap() < 1e-10, "{b:?}");
        // both on the same bound agree; on opposite bounds they do not
        assert!(agreement("p_0", &[on_lower, on_lower]).agrees);
        let on_upper = Estimate {
            value: 1e6,
            at_bound: Some(Bound::Upper),
            ..on_lower
        };
        assert!(!agreement("p_0", &[on_lower, on_upper]).agrees);
        // Two free replicas and one on the bound: Q of the free ones and the two bound
        // pairs, the smallest p times three.
        let c = agreement("p_0", &[wide, est(3.0, Some(10.0), None), on_lower]);
        assert_eq!(c.bound_pairs.len(), 2);
        let ps: Vec<f64> = c.bound_pairs.iter().map(|b| b.p_value.unwrap()).collect();
        let q_p = crate::stats::chi2_sf((1.0f64 / (13.5f64.powi(2) + 100.0).sqrt()).powi(2), 1.0);
        let want = 3.0 * ps.iter().fold(q_p, |m, &p| m.min(p));
        assert!((c.p_value.unwrap() - want.min(1.0)).abs() < 1e-9, "{c:?}");
    }
}
