//! The time-correlated errors of the window means (step 4 of the module docs).

use super::*;

/// Time-correlated errors of the window means (module docs, step 4): `series[s][b]` is `c` of
/// bin `b` in flow snapshot `s`, `ranges[w]` the snapshots of window `w` in the series;
/// returns `c_err[w][b]` and the model.
pub(super) fn correlated_errors(
    series: &[Vec<f64>],
    ranges: &[std::ops::Range<usize>],
    interval: f64,
) -> (Vec<Vec<f64>>, CorrelatedErrors) {
    use dem::fields::correlation::{detrend, pooled_integrated_time, window_mean_error};
    let ns = series.len();
    let nb = series.first().map_or(0, Vec::len);
    let mut lens: Vec<usize> = ranges.iter().map(|r| r.len()).collect();
    lens.sort_unstable();
    let m_typ = lens.get(lens.len() / 2).copied().unwrap_or(1).max(1);
    let half = (DETREND_WINDOWS * m_typ).max(2);
    let detrended: Vec<Vec<f64>> = (0..nb)
        .map(|b| {
            let x: Vec<f64> = series.iter().map(|r| r[b]).collect();
            detrend(&x, half)
        })
        .collect();
    let max_lag = (ns / 4).max(2);
    let (tau, window) = pooled_integrated_time(&detrended, max_lag).unwrap_or((0.5, 0));
    let errs = ranges
        .iter()
        .map(|r| {
            let a = r.start.saturating_sub(half);
            let e = (r.end + half).min(ns);
            (0..nb)
                .map(|b| {
                    let d = &detrended[b][a.min(e)..e];
                    let sigma = if d.is_empty() {
                        0.0
                    } else {
                        (d.iter().map(|v| v * v).sum::<f64>() / d.len() as f64).sqrt()
                    };
                    window_mean_error(sigma, tau, r.len().max(1))
                })
                .collect()
        })
        .collect();
    (
        errs,
        CorrelatedErrors {
            tau_samples: tau,
            tau_s: tau * interval,
            window,
            detrend_half_span: half,
            samples: ns,
        },
    )
}

/// The median interval between consecutive snapshot times [s] (0 with fewer than two): the
/// sample spacing of the correlated error model.
pub(super) fn median_interval(times: &[f64]) -> f64 {
    if times.len() < 2 {
        return 0.0;
    }
    let mut dts: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
    dts.sort_by(f64::total_cmp);
    dts[dts.len() / 2]
}
