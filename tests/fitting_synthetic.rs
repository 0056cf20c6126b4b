//! The diagnosis on data it has never seen, generated here with the continuum solver and seeded
//! noise: other parameters and no effect (must stay adequate), two hidden effects at once
//! (found by --auto), and an effect in no library (must end unexplained, never adequate).

use continuum::{Effect, Model, ParamSpec, Site};
use fitting::synth::{SynthSpec, synthesize};
use fitting::{DiagnoseOptions, Verdict, diagnose, diagnose_auto};

/// An effect in no library: small particles lifted off the base within a few diameters,
/// an upward drift `v = lambda w0 exp(-y / (3 d_small))`.
#[derive(Debug)]
struct WallLift;

impl Effect for WallLift {
    fn name(&self) -> &str {
        "wall_lift"
    }
    fn explanation(&self) -> &str {
        "small particles are lifted off the base within a few diameters"
    }
    fn params(&self) -> Vec<ParamSpec> {
        vec![ParamSpec::new(
            "lambda",
            1.0,
            0.0,
            100.0,
            false,
            "lift strength (dimensionless)",
        )]
    }
    fn drift(&self, p: &[f64], s: &Site, _c: f64) -> f64 {
        p[0] * s.w0 * (-s.y / (3.0 * s.d_small)).exp()
    }
}

fn spec(name: &str, seed: u64) -> SynthSpec {
    SynthSpec::reference_layout(name, seed)
}

#[test]
fn no_effect_with_other_parameters_stays_adequate() {
    // Other mixture, depth, bins, shear rate, noise and times than any reference dataset.
    let s = SynthSpec {
        name: "syn-none".into(),
        d_small: 0.003,
        d_large: 0.005,
        c_mean: 0.35,
        height: 0.05,
        gamma_dot: vec![12.0; 16],
        temperature: None,
        times: (1..=12).map(|i| 15.0 * i as f64).collect(),
        noise_sigma: 0.02,
        seed: 11,
    };
    let ds = synthesize(&Model::linear(), &[6.0], &s).unwrap();
    let d = diagnose(&ds, &Model::linear(), &DiagnoseOptions::default()).unwrap();
    assert_eq!(d.verdict, Verdict::Adequate, "{}", d.summary);
    assert!(d.candidates.iter().all(|c| !c.accepted));
    let beta = d.base.param("beta").unwrap();
    let [lo, hi] = beta.ci95.unwrap();
    assert!(lo <= 6.0 && 6.0 <= hi, "beta {} [{lo}, {hi}]", beta.value);
}

#[test]
fn two_hidden_effects_are_found_by_auto() {
    // asymmetric + local_shear_diffusion on a shear rate that falls towards the surface.
    let mut s = spec("syn-two", 5);
    s.gamma_dot = (0..20)
        .map(|k| 30.0 * (1.0 - 0.7 * (k as f64 + 0.5) / 20.0))
        .collect();
    let truth = Model::from_names(&["asymmetric", "local_shear_diffusion"]).unwrap();
    let ds = synthesize(&truth, &[1.5, 2.0], &s).unwrap();
    let a = diagnose_auto(&ds, &Model::linear(), &DiagnoseOptions::default()).unwrap();
    let last = a.last();
    assert_eq!(last.verdict, Verdict::Adequate, "{}", last.summary);
    let mut found = last.base.effects.clone();
    found.sort();
    assert_eq!(found, vec!["asymmetric", "local_shear_diffusion"]);
    // The error falls at every step.
    for w in a.steps.windows(2) {
        assert!(w[1].chi2_red < w[0].chi2_red && w[1].rmse < w[0].rmse);
    }
    assert!(a.steps.last().unwrap().chi2_red <= 1.3);
    for (p, v) in [("beta", 1.5), ("alpha", 2.0)] {
        let [lo, hi] = last.base.param(p).unwrap().ci95.unwrap();
        assert!(lo <= v && v <= hi, "{p}: [{lo}, {hi}]");
    }
}

#[test]
fn an_effect_in_no_library_ends_unexplained() {
    let truth = Model::linear().with_effect(Box::new(WallLift)).unwrap();
    let ds = synthesize(&truth, &[2.0, 1.0], &spec("syn-lift", 3)).unwrap();
    let a = diagnose_auto(&ds, &Model::linear(), &DiagnoseOptions::default()).unwrap();
    let last = a.last();
    assert_eq!(last.verdict, Verdict::Unexplained, "{}", last.summary);
    assert!(last.summary.contains("where:"), "{}", last.summary);
    assert!(a.history.iter().all(|d| d.verdict != Verdict::Adequate));
    // With the effect in the library the diagnosis finds it.
    let opts = DiagnoseOptions {
        library: fitting::Library::standard().with(std::sync::Arc::new(|| Box::new(WallLift))),
        ..DiagnoseOptions::default()
    };
    let d = diagnose(&ds, &Model::linear(), &opts).unwrap();
    assert_eq!(d.suggested.as_deref(), Some("wall_lift"), "{}", d.summary);
    let c = &d.candidates[0];
    assert!(c.fit.chi2_red <= 1.3, "{}", c.fit.chi2_red);
}
