//! Stability of a discovery: time-block resamples of the problem linearised around the final
//! fit, with the found terms removed linearly, selected afresh from the base model with the
//! same forward selection and thresholds.

use super::context::Ctx;
use super::*;

/// The found terms at the end of the search.
pub(super) struct Found<'a> {
    /// The found terms, in order.
    pub terms: &'a [Term],
    /// The parameter values of the final fit (the base model's, then the terms').
    pub values: &'a [f64],
    /// Library index of each found term.
    pub chosen: &'a [usize],
    /// Labels of every library term.
    pub labels: &'a [String],
    /// Number of the base model's own parameters.
    pub n_base: usize,
}

/// How often the same set is selected, the selection frequency of every term selected in at
/// least 5 % of the resamples (highest first), and that of each found term.
pub(super) type Frequencies = (Option<f64>, Vec<(String, f64)>, Option<Vec<f64>>);

/// Runs `opts.resamples` time-block resamples (seeded by `opts.seed`; the draws are made
/// before the parallel selection, so the result does not depend on the thread count).
pub(super) fn resample(
    ctx: &Ctx<'_>,
    opts: &DiscoverOptions,
    found: &Found<'_>,
    min_drop: f64,
) -> Result<Frequencies, FitError> {
    let (cur_terms, chosen, labels, n_base) =
        (found.terms, found.chosen, found.labels, found.n_base);
    let k_all = ctx.lib.terms.len();
    let want = vec![true; k_all];
    let mut want_new = want.clone();
    for &k in chosen {
        want_new[k] = false;
    }
    let lin = ctx.linearise(cur_terms, found.values, &want_new)?;
    let mut cand: Vec<Option<Vec<f64>>> = lin.cand.clone();
    let mut r0 = lin.r.clone();
    for (i, &k) in chosen.iter().enumerate() {
        let c = &lin.params[n_base + i];
        let th = cur_terms[i].value;
        for (a, b) in r0.iter_mut().zip(c) {
            *a += th * b;
        }
        cand[k] = Some(c.clone());
    }
    let usable: Vec<usize> = (0..k_all).filter(|&k| cand[k].is_some()).collect();
    let nb = ctx.observe.len();
    let nt = ctx.train_prof.times.len() - 1;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(opts.seed);
    let mut counts = vec![0usize; k_all];
    let mut same = 0usize;
    let draws: Vec<Vec<usize>> = (0..opts.resamples)
        .map(|_| (0..nt).map(|_| rng.random_range(0..nt)).collect())
        .collect();
    let picks: Vec<Vec<usize>> = draws
        .par_iter()
        .map(|blocks| {
            let rows: Vec<usize> = blocks
                .iter()
                .flat_map(|&b| (b * nb)..((b + 1) * nb))
                .collect();
            let take = |v: &[f64]| rows.iter().map(|&i| v[i]).collect::<Vec<f64>>();
            let base_cols: Vec<Vec<f64>> = lin.params[..n_base].iter().map(|c| take(c)).collect();
            let cols: Vec<Vec<f64>> = usable
                .iter()
                .map(|&k| take(cand[k].as_ref().expect("usable")))
                .collect();
            select::forward(&base_cols, &cols, &take(&r0), min_drop, opts.max_terms)
                .into_iter()
                .map(|i| usable[i])
                .collect()
        })
        .collect();
    for p in &picks {
        for &k in p {
            counts[k] += 1;
        }
        let mut a = p.clone();
        let mut b = chosen.to_vec();
        a.sort_unstable();
        b.sort_unstable();
        if a == b {
            same += 1;
        }
    }
    let b = opts.resamples as f64;
    let mut freq: Vec<(String, f64)> = (0..k_all)
        .filter(|&k| counts[k] as f64 >= 0.05 * b)
        .map(|k| (labels[k].clone(), counts[k] as f64 / b))
        .collect();
    freq.sort_by(|a, b| b.1.total_cmp(&a.1));
    let term_freq: Vec<f64> = chosen.iter().map(|&k| counts[k] as f64 / b).collect();
    Ok((Some(same as f64 / b), freq, Some(term_freq)))
}
