//! The done-when of the fitting issue on the four reference datasets (tests/data/shared-*),
//! starting from `linear`: the effect of truth.toml ranks first (shared-saturation: it is
//! reported indistinguishable from the first); with it added chi2_red <= 1.3 and every true
//! parameter lies inside its 95 % interval; shared-control ends `adequate` with nothing
//! accepted.

use continuum::Model;
use fitting::{Dataset, DiagnoseOptions, Fit, Verdict, diagnose};
use std::path::{Path, PathBuf};

fn dir(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

/// `effects` and the parameter values of a truth.toml (flat `key = value` lines).
fn truth(name: &str) -> (Vec<String>, Vec<(String, f64)>) {
    let text = std::fs::read_to_string(dir(name).join("truth.toml")).unwrap();
    let mut effects = Vec::new();
    let mut params = Vec::new();
    for line in text.lines() {
        let Some((k, v)) = line.split_once('=') else {
            continue;
        };
        let (k, v) = (k.trim(), v.split('#').next().unwrap().trim());
        if k == "effects" {
            effects = v
                .trim_matches(|c| c == '[' || c == ']')
                .split(',')
                .map(|s| s.trim().trim_matches('"').to_string())
                .filter(|s| !s.is_empty())
                .collect();
        } else if k != "noise_sigma"
            && let Ok(x) = v.parse::<f64>()
        {
            params.push((k.to_string(), x));
        }
    }
    (effects, params)
}

fn assert_truth_inside(fit: &Fit, params: &[(String, f64)], name: &str) {
    assert!(fit.chi2_red <= 1.3, "{name}: chi2_red {}", fit.chi2_red);
    for (p, v) in params {
        let est = fit
            .param(p)
            .unwrap_or_else(|| panic!("{name}: no parameter {p}"));
        let [lo, hi] = est
            .ci95
            .unwrap_or_else(|| panic!("{name}: {p} has no interval"));
        assert!(
            lo <= *v && *v <= hi,
            "{name}: true {p} = {v} outside [{lo}, {hi}]"
        );
    }
}

fn check(name: &str) {
    let ds = Dataset::load(&dir(name)).unwrap();
    let (effects, params) = truth(name);
    let d = diagnose(&ds, &Model::linear(), &DiagnoseOptions::default()).unwrap();
    if effects.is_empty() {
        assert_eq!(d.verdict, Verdict::Adequate, "{name}: {}", d.summary);
        assert!(d.candidates.iter().all(|c| !c.accepted), "{name}");
        assert!(d.suggested.is_none());
        assert_truth_inside(&d.base, &params, name);
        return;
    }
    assert_eq!(effects.len(), 1);
    let truth_effect = &effects[0];
    let first = &d.candidates[0];
    assert!(
        &first.effect == truth_effect || d.indistinguishable.contains(truth_effect),
        "{name}: ranked {:?}",
        d.candidates.iter().map(|c| &c.effect).collect::<Vec<_>>()
    );
    if name != "shared-saturation" {
        assert_eq!(&first.effect, truth_effect, "{name}");
        assert_eq!(d.suggested.as_deref(), Some(truth_effect.as_str()));
    }
    assert_eq!(d.verdict, Verdict::Add, "{name}");
    let c = d
        .candidates
        .iter()
        .find(|c| &c.effect == truth_effect)
        .unwrap();
    assert!(c.accepted, "{name}: truth effect not accepted");
    assert_truth_inside(&c.fit, &params, name);
    // The base model's failure is located.
    assert!(!d.residuals.regions.is_empty(), "{name}: no region found");
    assert!(d.residuals.runs_y.p_value < 1e-3, "{name}");
}

#[test]
fn shared_control_is_adequate_with_nothing_accepted() {
    check("shared-control");
}

#[test]
fn shared_asymmetric_finds_asymmetric() {
    check("shared-asymmetric");
}

#[test]
fn shared_saturation_reports_saturation_first_or_indistinguishable() {
    check("shared-saturation");
    let ds = Dataset::load(&dir("shared-saturation")).unwrap();
    let d = diagnose(&ds, &Model::linear(), &DiagnoseOptions::default()).unwrap();
    assert!(d.indistinguishable.len() >= 2, "{:?}", d.indistinguishable);
    assert_eq!(d.distinguish.len(), d.indistinguishable.len() - 1);
}

#[test]
fn shared_local_shear_diffusion_finds_local_shear_diffusion() {
    check("shared-local-shear-diffusion");
}
