//! Helpers shared by the integration tests of this folder (`mod common;` in each).

/// Asserts that the fitted parameter `name` has a 95 % interval that holds `truth`.
pub fn within(fit: &fitting::Fit, name: &str, truth: f64) {
    let p = fit.param(name).unwrap();
    let [lo, hi] = p
        .ci95
        .unwrap_or_else(|| panic!("{name} has no interval: {p:?}"));
    assert!(
        lo <= truth && truth <= hi,
        "{name} = {} [{lo}, {hi}], truth {truth}",
        p.value
    );
}
