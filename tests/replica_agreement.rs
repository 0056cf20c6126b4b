//! The false-alarm rate and the power of the replica agreement (docs/fitting.md,
//! "Reproducible diagnosis over realisations"), on seeded synthetic realisations whose truth
//! is known.
//!
//! A set is four realisations of `asymmetric` (beta = 2, alpha = 6) on a record of 12
//! profiles of 10 bins, independent noise at the stated level, each fitted with the true
//! model (their standard errors are about 0.9 % of the values). Under the null every
//! realisation has the same truth: a calibrated verdict calls the set discrepant in about 5 %
//! of the sets. The pairwise reading (every pair of every parameter within its own 95 %) is
//! counted beside it. Under the alternative one realisation of the four has beta and alpha 5 %
//! higher (the same ratio, so the same steady state: only the time scale differs, by about
//! 5 standard errors): the verdict must find that.

mod common;

use common::INDEPENDENT;
use continuum::Model;
use fitting::replicas::{Estimate, ParamAgreement, adjust_family, agreement};
use fitting::synth::{SynthSpec, synthesize_correlated};

const TRUTH: [f64; 2] = [2.0, 6.0];
/// Sets per case.
const SETS: u64 = 40;
/// Realisations per set.
const REPLICAS: u64 = 4;

/// The agreement of beta and alpha over one set of realisations, the `k`-th of which has its
/// truth multiplied by `factor[k]`.
fn one_set(set: u64, factor: &[f64]) -> Vec<ParamAgreement> {
    let model = Model::from_names(&["asymmetric"]).unwrap();
    let fits: Vec<fitting::Fit> = (0..REPLICAS)
        .map(|k| {
            let seed = 7000 + set * REPLICAS + k;
            let truth = TRUTH.map(|t| t * factor[k as usize]);
            let mut s = SynthSpec::reference_layout(&format!("agree-{seed}"), seed);
            s.gamma_dot = vec![20.0; 10];
            s.times = (1..=12).map(|i| 20.0 * i as f64).collect();
            let ds = synthesize_correlated(&model, &truth, &s, INDEPENDENT).unwrap();
            let p = ds.profiles().unwrap();
            common::fit_from(&ds, &p, &model, &truth, None)
        })
        .collect();
    let mut agree: Vec<ParamAgreement> = (0..fits[0].params.len())
        .map(|i| {
            let est: Vec<Estimate> = fits.iter().map(|f| Estimate::of(f, i)).collect();
            agreement(&fits[0].params[i].name, &est)
        })
        .collect();
    adjust_family(&mut agree);
    agree
}

/// Over `SETS` sets: how many the family-wise verdict calls discrepant, and how many the
/// pairwise reading does.
fn discrepant(factor: &[f64], first_set: u64) -> (usize, usize) {
    discrepant_over(factor, first_set..first_set + SETS)
}

fn discrepant_over(factor: &[f64], sets: std::ops::Range<u64>) -> (usize, usize) {
    let (mut family, mut pairwise) = (0, 0);
    for set in sets {
        let a = one_set(set, factor);
        family += !a.iter().all(|p| p.agrees) as usize;
        pairwise += !a.iter().all(|p| p.pairs_within_95) as usize;
    }
    (family, pairwise)
}

#[test]
fn the_agreement_calls_few_reproducible_sets_discrepant_and_finds_a_changed_time_scale() {
    // Null: with a calibrated 5 % verdict the count of discrepant sets is Binomial(40, 0.05),
    // mean 2; P(count >= 7) = 0.3 %.
    let (family, pairwise) = discrepant(&[1.0; 4], 0);
    println!("null: family-wise {family} of {SETS}, pairwise {pairwise} of {SETS}");
    assert!(
        family <= 6,
        "family-wise: {family} of {SETS} sets discrepant"
    );
    // The pairwise reading, 6 pairs of two parameters at 95 % each, calls several times more
    // reproducible sets discrepant (measured over 400 sets: 25 % against 5.0 %,
    // docs/fitting.md); here 10 against 4.
    assert!(
        pairwise >= 2 * family.max(3),
        "pairwise {pairwise}, family-wise {family}"
    );
    // Alternative: one realisation's time scale 5 % shorter (about 5 standard errors). Found in
    // nearly every set (at 3 %: 24 of these 40; the power curve is in docs/fitting.md).
    let (family, pairwise) = discrepant(&[1.0, 1.0, 1.0, 1.05], 1000);
    println!("one realisation off: family-wise {family} of {SETS}, pairwise {pairwise}");
    assert!(family >= 36, "family-wise found {family} of {SETS}");
}

/// The table of docs/fitting.md with more sets: `AGREE_SETS=400 cargo test --release -p
/// segflow-integration --test replica_agreement -- --ignored --nocapture` prints the
/// discrepant counts of both readings under the null and with one realisation off by the
/// factors 1.01 to 2 (at 2 the segregation is nearly over by the first profile, so beta and
/// alpha are less well determined, about 45 % standard errors, and the power falls again).
#[test]
#[ignore]
fn agreement_table() {
    let n: u64 = std::env::var("AGREE_SETS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(SETS);
    for f in [1.0, 1.01, 1.02, 1.03, 1.05, 2.0] {
        let (family, pairwise) = discrepant_over(&[1.0, 1.0, 1.0, f], 10_000..10_000 + n);
        println!("one realisation x {f}: family-wise {family} of {n}, pairwise {pairwise} of {n}");
    }
}

/// The whole replica verdict under the null: `n` sets of four realisations of `asymmetric`
/// (beta = 2, alpha = 6) on the reduced layout of `tests/fitting_replicas.rs` (10 bins, 6
/// profiles, noise at the stated level), each diagnosed from `linear` with the default
/// library and options. Returns (sets called not reproducible, sets with a term flagged, sets
/// whose consensus is not `asymmetric` alone).
fn verdict_under_the_null(sets: std::ops::Range<u64>) -> (usize, usize, usize) {
    let model = Model::from_names(&["asymmetric"]).unwrap();
    let (mut not_rep, mut flagged, mut other) = (0, 0, 0);
    for set in sets {
        let data: Vec<fitting::Dataset> = (0..REPLICAS)
            .map(|k| {
                let seed = 50_000 + set * REPLICAS + k;
                let mut s = SynthSpec::reference_layout(&format!("null-{seed}"), seed);
                s.gamma_dot = vec![20.0; 10];
                s.times = (1..=6).map(|i| 40.0 * i as f64).collect();
                fitting::synth::synthesize(&model, &TRUTH, &s).unwrap()
            })
            .collect();
        let r = fitting::diagnose_replicas(
            &data,
            &Model::linear(),
            &fitting::DiagnoseOptions::default(),
        )
        .unwrap();
        not_rep += !r.reproducible as usize;
        flagged += !r.flagged.is_empty() as usize;
        other += (r.consensus_effects != ["asymmetric"]) as usize;
    }
    (not_rep, flagged, other)
}

#[test]
fn the_whole_verdict_calls_reproducible_synthetic_cases_reproducible() {
    // Six sets (24 automatic diagnoses plus their joint rounds, about 30 s); over 100 sets
    // (the table below, docs/fitting.md) none was called not reproducible, none had a term
    // flagged and every consensus was the truth.
    let (not_rep, flagged, other) = verdict_under_the_null(0..6);
    assert!(
        not_rep <= 1 && flagged == 0 && other == 0,
        "not reproducible {not_rep}, flagged {flagged}, consensus not the truth {other} of 6"
    );
}

/// `NULL_SETS=100 cargo test --release -p segflow-integration --test replica_agreement
/// verdict_table -- --ignored --nocapture`: the counts of [`verdict_under_the_null`].
#[test]
#[ignore]
fn verdict_table() {
    let n: u64 = std::env::var("NULL_SETS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10);
    let (not_rep, flagged, other) = verdict_under_the_null(0..n);
    println!(
        "{n} sets: not reproducible {not_rep}, a term flagged {flagged}, consensus not the truth {other}"
    );
}
