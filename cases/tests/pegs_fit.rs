//! Fitting walk effects: recovery of known effect parameters from synthetic exit-time
//! distributions, and the seed's Table 10 experiment, which the walk reproduces only once
//! its straight free lanes are closed by `transverse_jitter`.

use cases::pegs::fit::{compare, table10_experiment};
use cases::pegs::{
    FitSpec, PegGeometry, Reading, Target, WalkEffect, WalkEffects, WalkModel, fit_effects,
};

#[test]
fn recovers_known_effects_from_synthetic_distributions() {
    let truth = WalkEffects::none()
        .with(WalkEffect::SpeedCarryover, Some(0.3))
        .with(WalkEffect::RollingAcceleration, Some(0.45));
    // Three particle sizes (d_eff = 0.25, 0.4, 0.55) in the seed's short DEM device.
    let targets: Vec<Target> = [0.25, 0.4, 0.55]
        .iter()
        .map(|&d| {
            let base = PegGeometry::table9_simulation(1e-3);
            let g = base.with_particle_diameter(base.particle_diameter_for_d_eff(d));
            let m = WalkModel::new(g, Reading::default(), truth).unwrap();
            let tu = m.unhindered_time();
            // An independent sample (other seed than the fit's common random numbers).
            let sample = m
                .run(3000, 777)
                .unwrap()
                .iter()
                .map(|o| o.exit_time / tu)
                .collect();
            Target::Distribution {
                geometry: g,
                scaled_exit_times: sample,
                x_release: None,
            }
        })
        .collect();
    let spec = FitSpec {
        free: vec![WalkEffect::SpeedCarryover, WalkEffect::RollingAcceleration],
        fixed: WalkEffects::none(),
        reading: Reading::default(),
        trials: 3000,
        seed: 5,
        max_evaluations: 300,
    };
    let fit = fit_effects(&targets, &spec).unwrap();
    let e = fit.effects.speed_carryover.unwrap();
    let k = fit.effects.rolling_acceleration.unwrap();
    assert!((e - 0.3).abs() < 0.08, "speed_carryover {e}");
    assert!((k - 0.45).abs() < 0.04, "rolling_acceleration {k}");
    assert!(fit.history.windows(2).all(|w| w[1] <= w[0]));
    // The walk's exit times have atoms (they depend only on which rows are struck), so the
    // K-S statistic can stay large when the atoms are slightly displaced; the Wasserstein
    // distance that is minimised must fall to the sampling level, and D must fall.
    for (b, a) in fit.before.iter().zip(&fit.after) {
        let (kb, ka) = (b.ks_statistic.unwrap(), a.ks_statistic.unwrap());
        let (wb, wa) = (b.wasserstein.unwrap(), a.wasserstein.unwrap());
        eprintln!("K-S {kb:.3} -> {ka:.3}, W1 {wb:.4} -> {wa:.4}");
        assert!(ka < kb, "K-S before {kb}, after {ka}");
        assert!(wa < 0.2 * wb && wa < 0.02, "W1 before {wb}, after {wa}");
    }
}

#[test]
fn table10_experiment_needs_transverse_jitter() {
    let targets = table10_experiment(0.05);
    let spec = |free: Vec<WalkEffect>| FitSpec {
        free,
        fixed: WalkEffects::none(),
        reading: Reading::default(),
        trials: 2000,
        seed: 3,
        max_evaluations: 250,
    };
    // The seed's walk is far from the measurements (4.97 s and 5.76 s).
    let seed_walk = compare(&targets, Reading::default(), WalkEffects::none(), 2000, 3).unwrap();
    assert!(seed_walk[0].relative_difference < -0.7, "{seed_walk:?}");
    // Without closing the free lanes no combination of the other effects gets close:
    // slowing the large particle down to 5.76 s leaves the small one far too fast.
    let straight = fit_effects(
        &targets,
        &spec(vec![
            WalkEffect::SpeedCarryover,
            WalkEffect::RollingAcceleration,
            WalkEffect::LateralSpread,
        ]),
    )
    .unwrap();
    assert!(straight.objective > 20.0, "{:?}", straight.after);
    assert!(
        straight.after[0].relative_difference < -0.25,
        "{:?}",
        straight.after
    );
    // With transverse jitter and a lower acceleration both are reproduced.
    let jitter = fit_effects(
        &targets,
        &spec(vec![
            WalkEffect::RollingAcceleration,
            WalkEffect::TransverseJitter,
        ]),
    )
    .unwrap();
    assert!(jitter.objective < 1.0, "{:?}", jitter.after);
    for c in &jitter.after {
        assert!(c.relative_difference.abs() < 0.05, "{c:?}");
    }
    let k = jitter.effects.rolling_acceleration.unwrap();
    assert!(k < 5.0 / 7.0, "rolling_acceleration {k}");
}

#[test]
fn fit_rejects_empty_input() {
    let spec = FitSpec {
        free: vec![],
        fixed: WalkEffects::none(),
        reading: Reading::default(),
        trials: 100,
        seed: 1,
        max_evaluations: 10,
    };
    assert!(fit_effects(&table10_experiment(0.05), &spec).is_err());
    let spec = FitSpec {
        free: vec![WalkEffect::LateralSpread],
        ..spec
    };
    assert!(fit_effects(&[], &spec).is_err());
}

#[test]
fn bootstrap_intervals_cover_a_known_acceleration() {
    use cases::pegs::compare::bootstrap_intervals;
    let truth = WalkEffects::none().with(WalkEffect::RollingAcceleration, Some(0.5));
    let targets: Vec<Target> = [0.2, 0.35]
        .iter()
        .map(|&d| {
            let base = PegGeometry::table9_simulation(1e-3);
            let g = base.with_particle_diameter(base.particle_diameter_for_d_eff(d));
            let m = WalkModel::new(g, Reading::default(), truth).unwrap();
            let tu = m.unhindered_time();
            Target::Distribution {
                geometry: g,
                scaled_exit_times: m
                    .run(400, 91)
                    .unwrap()
                    .iter()
                    .map(|o| o.exit_time / tu)
                    .collect(),
                x_release: None,
            }
        })
        .collect();
    let spec = FitSpec {
        free: vec![WalkEffect::RollingAcceleration],
        fixed: WalkEffects::none(),
        reading: Reading::default(),
        trials: 1000,
        seed: 4,
        max_evaluations: 80,
    };
    let fit = fit_effects(&targets, &spec).unwrap();
    let iv = bootstrap_intervals(&targets, &spec, &fit, 12, 8).unwrap();
    assert_eq!(iv.len(), 1);
    let i = &iv[0];
    assert_eq!((i.resamples, i.values.len()), (12, 12));
    assert!(i.values.windows(2).all(|w| w[0] <= w[1]), "{i:?}");
    assert!(i.values[0] <= i.lower && i.upper <= i.values[11], "{i:?}");
    assert!(i.lower <= i.upper && i.std > 0.0, "{i:?}");
    assert!(
        i.lower - 2.0 * i.std < 0.5 && 0.5 < i.upper + 2.0 * i.std,
        "{i:?}"
    );
    assert!((i.value - 0.5).abs() < 0.05, "{i:?}");
}

#[test]
fn curvature_error_of_the_acceleration_matches_its_closed_form() {
    use cases::pegs::curvature_errors;
    // Without speed carryover every leg starts from rest, so with common random numbers the
    // walk's times scale exactly as sqrt(k0 / k): m(k) = m0 sqrt(k0 / k). A mean target
    // with sigma gives chi^2 = ((m(k) - m) / sigma)^2, whose curvature at the optimum is
    // 2 m'(k)^2 / sigma^2 with m'(k) = -m / (2k): se = sqrt(2 / H) = 2 k sigma / m.
    let g = PegGeometry::table9_experiment(4.88e-3);
    let k_true = 0.5;
    let truth = WalkEffects::none().with(WalkEffect::RollingAcceleration, Some(k_true));
    let m = compare(
        &[Target::Mean {
            geometry: g,
            mean_exit_time: 1.0,
            sigma: 1.0,
        }],
        Reading::default(),
        truth,
        2000,
        9,
    )
    .unwrap()[0]
        .walk_mean_exit_time;
    let sigma = 0.05 * m;
    let targets = vec![Target::Mean {
        geometry: g,
        mean_exit_time: m,
        sigma,
    }];
    let spec = FitSpec {
        free: vec![WalkEffect::RollingAcceleration],
        fixed: WalkEffects::none(),
        reading: Reading::default(),
        trials: 2000,
        seed: 9,
        max_evaluations: 120,
    };
    let fit = fit_effects(&targets, &spec).unwrap();
    let k = fit.parameters[0].1;
    assert!((k - k_true).abs() < 1e-3, "k = {k}");
    assert!(fit.objective < 1e-4, "{}", fit.objective);
    let c = curvature_errors(&targets, &spec, &fit, 0.02).unwrap();
    let se = c.standard_errors[0].expect("interior optimum has a curvature error");
    let want = 2.0 * k * sigma / m;
    assert!(
        (se / want - 1.0).abs() < 0.02,
        "se {se}, closed form {want}"
    );
    assert!(c.note.is_none(), "{:?}", c.note);
    // A parameter fitted onto its bound gets no curvature error.
    let on_bound = cases::pegs::EffectFit {
        parameters: vec![(WalkEffect::RollingAcceleration, 1.0)],
        ..fit
    };
    let c = curvature_errors(&targets, &spec, &on_bound, 0.02).unwrap();
    assert!(c.standard_errors[0].is_none() && c.note.is_some(), "{c:?}");
}

#[test]
fn fit_is_identical_for_any_thread_count() {
    let targets = table10_experiment(0.05);
    let spec = FitSpec {
        free: vec![
            WalkEffect::RollingAcceleration,
            WalkEffect::TransverseJitter,
        ],
        fixed: WalkEffects::none(),
        reading: Reading::default(),
        trials: 500,
        seed: 12,
        max_evaluations: 60,
    };
    let fit_with = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| fit_effects(&targets, &spec).unwrap())
    };
    let (one, three) = (fit_with(1), fit_with(3));
    assert_eq!(one, three);
    assert!(one.evaluations <= 60 + 2, "{}", one.evaluations);
}
