//! The diagnosis refuses a candidate whose parameters are not identified against the
//! model's current terms: data generated with `asymmetric + jones_quadratic` at the point
//! where their product `(beta + alpha x)(1 + kappa x)` is symmetric (`alpha / beta = kappa`)
//! make `jones_quadratic` a large improvement over `asymmetric` alone by the acceptance rule,
//! but its `kappa` trades exactly against `alpha`: it is refused, with a reason naming the
//! term it duplicates, and the diagnosis does not suggest it. An identified candidate on the
//! same data (`saturation`, the factor `1 - c` alone) is not refused.

use continuum::Model;
use fitting::synth::{SynthSpec, synthesize};
use fitting::{DiagnoseOptions, Library, diagnose};

#[test]
fn a_candidate_that_duplicates_a_term_is_refused() {
    let s = SynthSpec::reference_layout("syn-degenerate-pair", 61);
    let truth_model = Model::from_names(&["asymmetric", "jones_quadratic"]).unwrap();
    // beta = 2, alpha = 4, kappa = 2: alpha / beta = kappa.
    let ds = synthesize(&truth_model, &[2.0, 4.0, 2.0], &s).unwrap();
    let opts = DiagnoseOptions {
        library: Library::literature(),
        refuse_unidentified: true,
        ..DiagnoseOptions::default()
    };
    let start = Model::from_names(&["asymmetric"]).unwrap();
    let dg = diagnose(&ds, &start, &opts).unwrap();
    let jones = dg
        .candidates
        .iter()
        .find(|c| c.effect == "jones_quadratic")
        .unwrap_or_else(|| panic!("jones_quadratic not tried: {:?}", dg.skipped));
    // By its statistics it would be taken ...
    assert!(
        jones.delta_aic <= opts.accept_delta_aic && jones.p_value.is_some_and(|p| p < 1e-3),
        "delta AIC {} p {:?}",
        jones.delta_aic,
        jones.p_value
    );
    // ... but it is refused, naming the term it duplicates.
    let why = jones
        .refused
        .as_deref()
        .unwrap_or_else(|| panic!("not refused: {}", dg.summary));
    assert!(!jones.accepted);
    assert!(
        why.contains("`kappa`") && why.contains("`alpha` of `asymmetric`"),
        "{why}"
    );
    assert_ne!(
        dg.suggested.as_deref(),
        Some("jones_quadratic"),
        "{}",
        dg.summary
    );
    assert!(dg.summary.contains("jones_quadratic"), "{}", dg.summary);
    // The identified candidates keep their verdicts.
    let sat = dg
        .candidates
        .iter()
        .find(|c| c.effect == "saturation")
        .expect("saturation tried");
    assert!(sat.refused.is_none(), "{:?}", sat.refused);
}
