//! Replica-aware diagnosis on seeded synthetic realisations: the same truth, independent
//! noise at the stated level. Every realisation must select the same effects and the
//! consensus model's parameters must agree across them within their intervals.

use continuum::Model;
use fitting::synth::{SynthSpec, synthesize};
use fitting::{DiagnoseOptions, diagnose_replicas};

/// Three seeded realisations (seeds 31-33) of `effect` at `truth` on the reduced layout: 10
/// bins at a uniform shear rate of 20 1/s, 6 times, noise at the stated level.
fn realisations(effect: &str, truth: &[f64], name: &str) -> Vec<fitting::Dataset> {
    let model = Model::from_names(&[effect]).unwrap();
    [31, 32, 33]
        .iter()
        .map(|&seed| {
            let mut s = SynthSpec::reference_layout(&format!("{name}-{seed}"), seed);
            s.gamma_dot = vec![20.0; 10];
            s.times = (1..=6).map(|i| 40.0 * i as f64).collect();
            synthesize(&model, truth, &s).unwrap()
        })
        .collect()
}

#[test]
fn independent_realisations_select_the_same_model_and_agree() {
    // A composition-dependent segregation velocity (beta = 2, alpha = 6): every realisation
    // needs `asymmetric`. A reduced layout (10 bins, 6 times) keeps the three automatic
    // diagnoses fast. (Realisations of `diffusion_scale` with beta = 3, k_D = 0.03 on this
    // layout split 2 : 1 between `diffusion_scale` and `asymmetric`: the next test.)
    let truth = [2.0, 6.0];
    let sets = realisations("asymmetric", &truth, "syn-replica");
    let r = diagnose_replicas(&sets, &Model::linear(), &DiagnoseOptions::default()).unwrap();
    assert_eq!(r.datasets.len(), 3);
    assert_eq!(
        r.selected_by_all,
        vec!["asymmetric"],
        "{:?}",
        r.selected_by_some
    );
    assert!(r.selected_by_some.is_empty(), "{:?}", r.selected_by_some);
    assert!(r.joined.is_empty() && r.flagged.is_empty() && r.resolved.is_empty());
    assert_eq!(r.consensus_effects, vec!["asymmetric"]);
    for a in &r.agreement {
        assert!(a.agrees, "{a:?}");
    }
    assert!(r.reproducible);
    // The consensus estimates bracket the truth on every realisation.
    for f in &r.fits {
        for (name, t) in [("beta", truth[0]), ("alpha", truth[1])] {
            let [lo, hi] = f.param(name).unwrap().ci95.unwrap();
            assert!(lo <= t && t <= hi, "{name} [{lo}, {hi}] truth {t}");
        }
    }
}

#[test]
fn one_dataset_is_not_a_replica_diagnosis() {
    let s = SynthSpec::reference_layout("syn-one", 34);
    let ds = synthesize(&Model::from_names(&["saturation"]).unwrap(), &[6.0], &s).unwrap();
    let e = diagnose_replicas(&[ds], &Model::linear(), &DiagnoseOptions::default()).unwrap_err();
    assert!(e.to_string().contains("at least 2 datasets"), "{e}");
}

#[test]
fn a_split_between_alternatives_is_joined_on_the_consensus() {
    // A diffusivity stronger than Savage's (diffusion_scale, beta = 3, k_D = 0.03) on the
    // reduced layout: the greedy paths of the realisations split between `diffusion_scale`
    // and `asymmetric` (each absorbs part of the other), so neither is selected by all. The
    // joint round refits both on the (empty) consensus in every realisation: the truth is
    // accepted by all and joins; what is left is flagged or resolved, never dropped silently.
    let sets = realisations("diffusion_scale", &[3.0, 0.03], "syn-split");
    let r = diagnose_replicas(&sets, &Model::linear(), &DiagnoseOptions::default()).unwrap();
    let own: Vec<Vec<String>> = r.runs.iter().map(fitting::replicas::selected).collect();
    assert!(
        !r.selected_by_some.is_empty(),
        "the realisations no longer split: {own:?}"
    );
    assert!(
        r.consensus_effects.contains(&"diffusion_scale".to_string()),
        "{:?}",
        r.consensus_effects
    );
    assert!(
        r.joined.iter().any(|j| j.name == "diffusion_scale"),
        "{:?}",
        r.joined
    );
    for j in &r.joined {
        assert_eq!(j.delta_aic.len(), 3);
        assert!(j.delta_aic.iter().all(|d| *d <= -10.0), "{j:?}");
    }
    // Every disputed candidate ends joined, flagged or resolved.
    for (name, _) in &r.selected_by_some {
        let placed = r.joined.iter().any(|j| &j.name == name)
            || r.flagged.iter().any(|(f, _)| f == name)
            || r.resolved.contains(name);
        assert!(placed, "{name}");
    }
    assert_eq!(
        r.reproducible,
        r.flagged.is_empty() && r.agreement.iter().all(|a| a.agrees)
    );
}

/// Four seeded realisations (seeds 31-34) on the reduced layout with the noise `scale` times
/// the stated level; the first `plain` of them are of `asymmetric` alone (beta = 2,
/// alpha = 6), the rest of `asymmetric + mixture_diffusion` (no parameter of its own).
fn mixed_set(plain: usize, scale: f64) -> Vec<fitting::Dataset> {
    let with = Model::from_names(&["asymmetric", "mixture_diffusion"]).unwrap();
    let without = Model::from_names(&["asymmetric"]).unwrap();
    [31, 32, 33, 34]
        .iter()
        .enumerate()
        .map(|(k, &seed)| {
            let mut s = SynthSpec::reference_layout(&format!("pooled-{seed}"), seed);
            s.gamma_dot = vec![20.0; 10];
            s.times = (1..=6).map(|i| 40.0 * i as f64).collect();
            s.noise_sigma *= scale;
            let model = if k < plain { &without } else { &with };
            synthesize(model, &[2.0, 6.0], &s).unwrap()
        })
        .collect()
}

fn pooled_diagnosis(sets: &[fitting::Dataset]) -> fitting::ReplicaDiagnosis {
    let start = Model::from_names(&["asymmetric"]).unwrap();
    diagnose_replicas(sets, &start, &DiagnoseOptions::default()).unwrap()
}

#[test]
fn a_weak_effect_found_by_some_realisations_alone_joins_on_the_pooled_evidence() {
    // Every realisation has `mixture_diffusion`, at three times the stated noise: its own
    // evidence is delta AIC -20, -9, -4 and -12, so two realisations select it and two do
    // not. Pooled over the four (-45, and -25 without the strongest) it is supported: it
    // joins, and the realisations then agree on one model.
    let r = pooled_diagnosis(&mixed_set(0, 3.0));
    let name = "mixture_diffusion".to_string();
    assert!(
        r.selected_by_some.iter().any(|(e, k)| *e == name && *k < 4),
        "the realisations no longer split: {:?}",
        r.selected_by_some
    );
    let j = r.joined.iter().find(|j| j.name == name).expect("joined");
    assert!(
        j.pooled.supported && j.pooled.accepted_by < 4,
        "{:?}",
        j.pooled
    );
    assert!(j.pooled.delta_aic <= -10.0 && j.pooled.delta_aic_without_strongest <= -10.0);
    assert!(r.consensus_effects.contains(&name));
    assert!(r.flagged.is_empty(), "{:?}", r.flagged);
    assert!(r.reproducible, "{:?}", r.agreement);
}

#[test]
fn an_effect_resting_on_one_realisation_stays_flagged() {
    // Three realisations of `asymmetric` alone, one with `mixture_diffusion`, at twice the
    // stated noise. Only the odd one accepts it (delta AIC -27); the others barely mind it
    // (beta and alpha absorb it), so the summed delta AIC is -30, but without the odd
    // realisation it is -3: the support rests on one realisation, and the term stays
    // flagged. The set is not reproducible.
    let r = pooled_diagnosis(&mixed_set(3, 2.0));
    let name = "mixture_diffusion".to_string();
    assert!(r.joined.is_empty(), "{:?}", r.joined);
    assert_eq!(r.flagged, vec![(name.clone(), 1)]);
    let p = r
        .not_joined
        .iter()
        .find(|p| p.name == name)
        .expect("its pooled evidence");
    assert!(!p.supported && p.accepted_by == 1, "{p:?}");
    assert!(
        p.delta_aic <= -10.0 && p.delta_aic_without_strongest > -10.0,
        "{p:?}"
    );
    assert!(!r.reproducible);
}

#[test]
fn a_real_difference_survives_the_refits_from_the_other_optima() {
    // Two realisations of `asymmetric` whose time scales differ by 20 % (beta, alpha = 2, 6
    // and 1.6, 4.8): the parameters disagree, so each consensus fit is refitted from the
    // other's optimum first. That finds no lower minimum of the data (a refit that did would
    // be listed with its lower chi^2), and the disagreement stands.
    let model = Model::from_names(&["asymmetric"]).unwrap();
    let sets: Vec<fitting::Dataset> = [(41, 1.0), (42, 0.8)]
        .iter()
        .map(|&(seed, f)| {
            let mut s = SynthSpec::reference_layout(&format!("differ-{seed}"), seed);
            s.gamma_dot = vec![20.0; 10];
            s.times = (1..=6).map(|i| 40.0 * i as f64).collect();
            synthesize(&model, &[2.0 * f, 6.0 * f], &s).unwrap()
        })
        .collect();
    let r = diagnose_replicas(&sets, &Model::linear(), &DiagnoseOptions::default()).unwrap();
    assert_eq!(r.consensus_effects, vec!["asymmetric"]);
    for x in &r.restarted {
        assert!(x.chi2[1] < x.chi2[0] && x.replica != x.from, "{x:?}");
    }
    let beta = r.agreement.iter().find(|a| a.name == "beta").unwrap();
    assert!(!beta.agrees && beta.p_adjusted.unwrap() < 0.01, "{beta:?}");
    assert!(!r.reproducible);
}
