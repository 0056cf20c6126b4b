//! Coverage of the 95 % intervals on synthetic data whose truth is known: the evidence for the
//! correlation-robust covariance (docs/fitting.md, "Correlated residuals").
//!
//! Profiles of `asymmetric` (beta = 2, alpha = 6) with (a) independent Gaussian noise and
//! (b) noise correlated like coarse-grained particle data (AR(1) between consecutive profiles,
//! a moving average across neighbouring bins), the stated `c_err` equal to the marginal sd in
//! both. Over seeded realisations, how often each 95 % interval contains the truth.

mod common;

use common::{CORRELATED, INDEPENDENT};
use continuum::Model;
use fitting::fit::ParamEstimate;
use fitting::synth::{CorrelatedNoise, SynthSpec, synthesize_correlated};

const TRUTH: [f64; 2] = [2.0, 6.0];

/// Whether `value +- t se` (on the log for a log-scaled parameter) holds `truth`.
fn covers(p: &ParamEstimate, se: Option<f64>, t: f64, truth: f64) -> bool {
    let Some(se) = se else { return false };
    if p.log_scale {
        (p.value / truth).ln().abs() <= t * se / p.value
    } else {
        (p.value - truth).abs() <= t * se
    }
}

/// Coverage counts `[model, robust, reported]` per parameter (beta, alpha) over `seeds`.
fn coverage(
    nt: usize,
    nb: usize,
    noise: CorrelatedNoise,
    seeds: std::ops::Range<u64>,
) -> [[usize; 3]; 2] {
    let model = Model::from_names(&["asymmetric"]).unwrap();
    let mut hits = [[0; 3]; 2];
    for seed in seeds {
        let mut s = SynthSpec::reference_layout(&format!("cov-{seed}"), seed);
        s.gamma_dot = vec![20.0; nb];
        s.times = (1..=nt).map(|i| 240.0 * i as f64 / nt as f64).collect();
        let ds = synthesize_correlated(&model, &TRUTH, &s, noise).unwrap();
        let p = ds.profiles().unwrap();
        // The optimiser starts at the truth (the test is of the intervals, not of the search).
        let f = common::fit_from(&ds, &p, &model, &TRUTH, None);
        let dof = (f.n_points - f.n_params) as f64;
        let t = fitting::stats::student_t_quantile(0.975, dof);
        for (q, name) in ["beta", "alpha"].iter().enumerate() {
            let e = f.param(name).unwrap();
            for (c, se) in [e.std_err_model, e.std_err_robust, e.std_err]
                .into_iter()
                .enumerate()
            {
                hits[q][c] += covers(e, se, t, TRUTH[q]) as usize;
            }
        }
    }
    hits
}

/// Realisations per case. With honest 95 % intervals the count of hits is Binomial(40, 0.95):
/// mean 38, sd 1.38; `P(hits <= 33) = 0.5 %` and `P(hits <= 32) = 0.1 %`.
const N: u64 = 40;
/// Fewer hits than this: not an honest 95 % interval (about 3.6 sd below the mean).
const HONEST: usize = 34;
/// At most this many hits: clearly too narrow (p = 0.001 under honest coverage).
const TOO_NARROW: usize = 32;

#[test]
fn intervals_cover_the_truth_with_independent_and_with_correlated_noise() {
    // A record of 40 profiles of 10 bins, like a coarse-grained particle run.
    let a = coverage(40, 10, INDEPENDENT, 0..N);
    let b = coverage(40, 10, CORRELATED, 1000..1000 + N);
    for (q, name) in ["beta", "alpha"].iter().enumerate() {
        let [model, robust, reported] = a[q];
        // (a) Independent noise: every interval is honest.
        assert!(
            model >= HONEST && robust >= HONEST && reported >= HONEST,
            "{name}, independent noise: model {model}, robust {robust}, reported {reported} of {N}"
        );
        let [model, robust, reported] = b[q];
        // (b) Correlated noise: the model-based interval is far too narrow, the robust and
        // the reported ones hold.
        assert!(
            model <= TOO_NARROW && robust >= HONEST && reported >= HONEST,
            "{name}, correlated noise: model {model}, robust {robust}, reported {reported} of {N}"
        );
    }
}

#[test]
fn the_reported_interval_holds_on_a_short_record_where_the_robust_one_alone_does_not() {
    // 12 profiles of 10 bins, independent noise: the robust estimate alone is noisy and low
    // (docs/fitting.md measured 24 and 17 of 40 for beta and alpha), the model-based floor
    // keeps the reported interval honest.
    let a = coverage(12, 10, INDEPENDENT, 0..N);
    for (q, name) in ["beta", "alpha"].iter().enumerate() {
        let [model, robust, reported] = a[q];
        assert!(
            reported >= HONEST && reported >= model && reported >= robust,
            "{name}: model {model}, robust {robust}, reported {reported} of {N}"
        );
    }
}

/// The coverage table of docs/fitting.md for other layouts and more realisations:
/// `COV_N=200 COV_NT=40 COV_NB=10 cargo test --release --test fitting_coverage -- --ignored
/// --nocapture` prints `[model, robust, reported]` hits for beta and alpha.
#[test]
#[ignore]
fn coverage_table() {
    let env = |k: &str, d: usize| {
        std::env::var(k)
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(d)
    };
    let (n, nt, nb) = (
        env("COV_N", 40) as u64,
        env("COV_NT", 40),
        env("COV_NB", 10),
    );
    println!("{n} realisations of {nt} profiles x {nb} bins, hits [model, robust, reported]");
    println!(
        "independent: beta, alpha {:?}",
        coverage(nt, nb, INDEPENDENT, 0..n)
    );
    println!(
        "correlated:  beta, alpha {:?}",
        coverage(nt, nb, CORRELATED, 1000..1000 + n)
    );
}
