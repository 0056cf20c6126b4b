//! The evidence for an added effect with correlated residuals (docs/fitting.md, "Evidence
//! with correlated residuals"): on synthetic data whose truth is known, how often a spurious
//! effect passes the diagnosis's acceptance rule (delta AIC <= -10 and LR p < 0.001) when the
//! values are counted as independent and when the likelihood ratio is scaled by the variance
//! inflation of the added parameter (`fitting::evidence`), and that a real effect still
//! passes.
//!
//! The noise is that of the coverage test: (a) independent, (b) AR(1) with rho = 0.85 between
//! consecutive profiles and a moving average across neighbouring bins, `c_err` the marginal
//! sd. The truth is the linear model (beta = 2) and the spurious candidate `asymmetric`
//! (adds alpha, nested at alpha = 0); the real one is `asymmetric` with alpha = 6.

mod common;

use common::{CORRELATED, INDEPENDENT};
use continuum::Model;
use fitting::evidence::{Evidence, compare};
use fitting::fit::Fit;
use fitting::synth::{CorrelatedNoise, SynthSpec, synthesize_correlated};

fn accepted_by_rule(delta_aic: f64, p: Option<f64>) -> bool {
    delta_aic <= -10.0 && p.is_some_and(|p| p < 1e-3)
}

fn fit(ds: &fitting::Dataset, model: &Model, start: &[f64]) -> Fit {
    common::fit_from(ds, &ds.profiles().unwrap(), model, start, None)
}

/// The evidence for `asymmetric` against `linear` on data of `truth` (`[beta, alpha]`) over
/// `seeds`, on 40 profiles of 10 bins.
fn evidence(truth: [f64; 2], noise: CorrelatedNoise, seeds: std::ops::Range<u64>) -> Vec<Evidence> {
    let linear = Model::linear();
    let asym = Model::from_names(&["asymmetric"]).unwrap();
    seeds
        .map(|seed| {
            let mut s = SynthSpec::reference_layout(&format!("ev-{seed}"), seed);
            s.gamma_dot = vec![20.0; 10];
            s.times = (1..=40).map(|i| 240.0 * i as f64 / 40.0).collect();
            let ds = synthesize_correlated(&asym, &truth, &s, noise).unwrap();
            let base = fit(&ds, &linear, &truth[..1]);
            let cand = fit(&ds, &asym, &truth);
            compare(&base, &cand)
        })
        .collect()
}

/// Realisations per case.
const N: u64 = 30;

#[test]
fn a_spurious_effect_passes_on_correlated_noise_only_when_the_values_are_counted_independent() {
    let n = 2 * N;
    let ev = evidence([2.0, 0.0], CORRELATED, 0..n);
    let plain = ev
        .iter()
        .filter(|e| {
            let p = (e.df > 0).then(|| fitting::stats::chi2_sf(e.lr.max(0.0), e.df as f64));
            accepted_by_rule(e.delta_aic_independent, p)
        })
        .count();
    let scaled = ev
        .iter()
        .filter(|e| accepted_by_rule(e.delta_aic, e.p_value))
        .count();
    let mean = |f: &dyn Fn(&Evidence) -> f64| ev.iter().map(f).sum::<f64>() / ev.len() as f64;
    let (lr, lr_scaled, scale) = (mean(&|e| e.lr), mean(&|e| e.lr_scaled), mean(&|e| e.scale));
    eprintln!(
        "correlated, linear truth, {n} realisations: accepted plain {plain}, scaled {scaled}; \
         mean LR {lr:.2}, mean LR / s {lr_scaled:.2}, mean s {scale:.2}"
    );
    // Under the null the ratio of one added parameter is chi^2_1 (mean 1, the mean of 60
    // has sd 0.18) when the values are independent; on this noise it is inflated several
    // fold (the variance inflation of alpha, about 4-6), and the scaled one is back near 1.
    assert!(lr >= 2.5, "mean LR {lr}");
    assert!((0.4..=1.8).contains(&lr_scaled), "mean LR / s {lr_scaled}");
    // The rule's false-alarm rate is meant to be about 0.1 %: scaled, at most one of 60.
    assert!(scaled <= 1, "scaled {scaled} of {n}");
    assert!(plain >= scaled);
}

#[test]
fn on_independent_noise_the_evidence_is_the_plain_one() {
    let ev = evidence([2.0, 0.0], INDEPENDENT, 100..100 + N);
    // The pre-test leaves the evidence unscaled in nearly every realisation (1 % level).
    let unscaled = ev.iter().filter(|e| e.scale == 1.0).count();
    assert!(unscaled as u64 >= N - 2, "unscaled {unscaled} of {N}");
    for e in ev.iter().filter(|e| e.scale == 1.0) {
        assert!((e.delta_aic - e.delta_aic_independent).abs() < 1e-9);
    }
    let scaled = ev
        .iter()
        .filter(|e| accepted_by_rule(e.delta_aic, e.p_value))
        .count();
    assert!(scaled <= 1, "scaled {scaled} of {N}");
}

#[test]
fn a_real_effect_still_passes_on_correlated_noise() {
    let ev = evidence([2.0, 6.0], CORRELATED, 200..200 + 10);
    for e in &ev {
        assert!(
            accepted_by_rule(e.delta_aic, e.p_value),
            "{e:?}: the real alpha = 6 lost"
        );
        assert!(e.scale > 1.0, "{e:?}");
    }
}

/// Two realisations of `asymmetric` (beta = 2, alpha = 6) with independent noise; the model
/// `linear` against `diffusion_scale` (which cannot take alpha's share, so its residuals keep
/// that misfit): `s` from the candidate's residuals counts the misfit as correlation, `s`
/// from the noise of one realisation against the other (`replicas::noise_against_others`)
/// does not.
#[test]
fn the_noise_of_a_second_realisation_keeps_misfit_out_of_the_scale() {
    let linear = Model::linear();
    let cand = Model::from_names(&["diffusion_scale"]).unwrap();
    let truth = Model::from_names(&["asymmetric"]).unwrap();
    let (mut from_residuals, mut from_noise) = (Vec::new(), Vec::new());
    for seed in 0..8u64 {
        let realise = |k: u64| {
            let mut s = SynthSpec::reference_layout(&format!("mis-{seed}-{k}"), 300 + 2 * seed + k);
            s.gamma_dot = vec![20.0; 10];
            s.times = (1..=40).map(|i| 240.0 * i as f64 / 40.0).collect();
            synthesize_correlated(&truth, &[2.0, 6.0], &s, INDEPENDENT).unwrap()
        };
        let (a, b) = (realise(0), realise(1));
        let grids = [a.profiles().unwrap(), b.profiles().unwrap()];
        let noise = fitting::replicas::noise_against_others(&grids, 0).expect("one grid");
        let fit_on = |model: &Model, start: &[f64], noise: Option<&fitting::data::NoiseGrid>| {
            common::fit_from(&a, &grids[0], model, start, noise.cloned())
        };
        let base = fit_on(&linear, &[2.0], None);
        let plain = compare(&base, &fit_on(&cand, &[2.0, 0.01], None));
        let with_noise = compare(&base, &fit_on(&cand, &[2.0, 0.01], Some(&noise)));
        assert!(!plain.from_noise && with_noise.from_noise);
        assert_eq!(plain.lr, with_noise.lr, "the noise changes no fit");
        from_residuals.push(plain.scale);
        from_noise.push(with_noise.scale);
    }
    eprintln!("s from the residuals {from_residuals:.2?}, from the noise {from_noise:.2?}");
    let count = |v: &[f64], f: &dyn Fn(f64) -> bool| v.iter().filter(|&&x| f(x)).count();
    assert!(
        count(&from_residuals, &|s| s > 1.5) >= 7,
        "{from_residuals:?}"
    );
    assert!(count(&from_noise, &|s| s < 1.3) >= 7, "{from_noise:?}");
}
