//! Helpers shared by the integration tests of this folder (`mod common;` in each).

// Each test file uses some of them.
#![allow(dead_code)]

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

/// A fit started at `start` alone (no screening, one polishing run): for tests of the
/// statistics at a known optimum, not of the search; `noise` as [`fitting::FitOptions::noise`].
pub fn fit_from(
    ds: &fitting::Dataset,
    profiles: &fitting::Profiles,
    model: &continuum::Model,
    start: &[f64],
    noise: Option<fitting::data::NoiseGrid>,
) -> fitting::Fit {
    let opts = fitting::FitOptions {
        engine: fitting::engine::EngineOptions {
            screen_per_param: 0,
            max_polish: 1,
            ..fitting::engine::EngineOptions::default()
        },
        noise: noise.map(std::sync::Arc::new),
        ..fitting::FitOptions::default()
    };
    let starts = fitting::engine::Starts {
        informed: vec![start.to_vec()],
        screen_only: None,
    };
    fitting::fit::fit_with_starts(ds, profiles, model, &starts, &opts).unwrap()
}

/// Independent noise of the synthetic datasets (`fitting::synth::synthesize_correlated`).
pub const INDEPENDENT: fitting::synth::CorrelatedNoise = fitting::synth::CorrelatedNoise {
    rho_t: 0.0,
    smooth_y: 0.0,
};

/// Noise correlated like coarse-grained particle data: AR(1) 0.85 between consecutive
/// profiles, neighbouring bins at half weight (lag-1 correlation across depth 2/3).
pub const CORRELATED: fitting::synth::CorrelatedNoise = fitting::synth::CorrelatedNoise {
    rho_t: 0.85,
    smooth_y: 0.5,
};
