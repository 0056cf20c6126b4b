//! The binary monolayer on a tiny periodic device: small spheres overtake large ones
//! (seed Fig. 58), so E_s of eq. 5.3 is positive; the loading, the dense checkerboard start
//! and the independent repeats are checked.

use cases::pegs::monolayer::{MeanSe, MonolayerConfig, run_monolayer, run_repeats};

#[test]
fn small_spheres_flow_faster_than_large_ones() {
    let mut cfg = MonolayerConfig::seed(4);
    cfg.periods_along = 3;
    cfg.columns = 2;
    cfg.duration = 0.4;
    cfg.average_from = 0.2;
    cfg.sample_interval = 0.02;
    let r = run_monolayer(&cfg).unwrap();
    // Coverage: 4 x pi (1^2 + 2^2) mm^2 over the box minus 12 peg cross-sections.
    let lat = cfg.device.lattice().unwrap();
    let area =
        6.0 * lat.row_spacing * 2.0 * cfg.device.spacing - 12.0 * std::f64::consts::PI * 0.25e-6;
    let expected = 4.0 * std::f64::consts::PI * 5e-6 / area;
    assert!((r.area_coverage / expected - 1.0).abs() < 1e-12);
    assert_eq!(r.samples.len(), 21);
    // The steady velocities are the means over the samples from 0.2 s on (11 samples).
    let window = &r.samples[10..];
    let vs = window.iter().map(|s| s.velocity_small).sum::<f64>() / 11.0;
    assert!((r.steady_velocity_small - vs).abs() < 1e-15);
    assert!(r.steady_velocity_large > 0.0);
    assert!(
        r.steady_velocity_small > r.steady_velocity_large,
        "small {} m/s, large {} m/s",
        r.steady_velocity_small,
        r.steady_velocity_large
    );
    assert!(r.extent_of_separation > 0.0);
    // Small spheres are ahead at the end.
    let last = r.samples.last().unwrap();
    let mean = |x: &[f64]| x.iter().sum::<f64>() / x.len() as f64;
    assert!(mean(&last.x_small) > mean(&last.x_large));
}

#[test]
fn too_many_spheres_for_the_box_are_rejected() {
    let mut cfg = MonolayerConfig::seed(500);
    cfg.periods_along = 2;
    cfg.columns = 1;
    let e = run_monolayer(&cfg).unwrap_err();
    assert_eq!(e.field(), Some("count_each"));
    assert!(e.to_string().contains("at most"), "{e}");
    let mut cfg = MonolayerConfig::seed(4);
    cfg.average_from = cfg.duration;
    assert_eq!(
        run_monolayer(&cfg).unwrap_err().field(),
        Some("average_from")
    );
}

#[test]
fn the_densest_checkerboard_start_has_no_overlaps() {
    // 96 pairs fill the seed's box to 45% coverage. An overlap at the start would throw
    // the spheres apart at metres per second; instead each one moves by less than free
    // acceleration down the incline allows in 0.05 s (g sin(15 deg) t^2 / 2 = 3.2 mm).
    let mut cfg = MonolayerConfig::seed(96);
    cfg.duration = 0.05;
    cfg.sample_interval = 0.05;
    cfg.average_from = 0.0;
    let r = run_monolayer(&cfg).unwrap();
    assert!(r.area_coverage > 0.44, "{}", r.area_coverage);
    let (first, last) = (&r.samples[0], r.samples.last().unwrap());
    for (x0, x1) in first
        .x_small
        .iter()
        .zip(&last.x_small)
        .chain(first.x_large.iter().zip(&last.x_large))
    {
        assert!((x1 - x0).abs() < 3.3e-3, "moved {} m", x1 - x0);
    }
}

#[test]
fn repeats_differ_in_placement_only_and_are_reproducible() {
    let mut cfg = MonolayerConfig::seed(6);
    cfg.periods_along = 3;
    cfg.columns = 2;
    cfg.duration = 0.1;
    cfg.average_from = 0.05;
    cfg.seed = 40;
    let e = run_repeats(&cfg, 2).unwrap();
    assert_eq!(e.repeats.len(), 2);
    assert_eq!(e.repeats[1].seed, 41);
    // Repeat 1 is the run with seed 41.
    let one = run_monolayer(&MonolayerConfig { seed: 41, ..cfg }).unwrap();
    assert_eq!(e.repeats[1].velocity_small, one.steady_velocity_small);
    assert_eq!(e.repeats[1].extent_of_separation, one.extent_of_separation);
    // Other seeds, other starts.
    let other = run_monolayer(&cfg).unwrap();
    assert_ne!(other.samples[0].x_small, one.samples[0].x_small);
    let es: Vec<f64> = e.repeats.iter().map(|r| r.extent_of_separation).collect();
    assert_eq!(e.extent_of_separation, MeanSe::of(&es));
    let m = MeanSe::of(&[1.0, 3.0]);
    assert_eq!((m.mean, m.standard_error), (2.0, 1.0));
}
