//! The binary monolayer on a tiny periodic device: small spheres overtake large ones
//! (seed Fig. 58), so E_s of eq. 5.3 is positive, and the loading is checked.

use cases::pegs::monolayer::{MonolayerConfig, run_monolayer};

#[test]
fn small_spheres_flow_faster_than_large_ones() {
    let mut cfg = MonolayerConfig::seed(4);
    cfg.periods_along = 3;
    cfg.columns = 2;
    cfg.duration = 0.4;
    cfg.sample_interval = 0.02;
    let r = run_monolayer(&cfg).unwrap();
    // Coverage: 4 x pi (1^2 + 2^2) mm^2 over the box minus 12 peg cross-sections.
    let lat = cfg.device.lattice().unwrap();
    let area =
        6.0 * lat.row_spacing * 2.0 * cfg.device.spacing - 12.0 * std::f64::consts::PI * 0.25e-6;
    let expected = 4.0 * std::f64::consts::PI * 5e-6 / area;
    assert!((r.area_coverage / expected - 1.0).abs() < 1e-12);
    assert_eq!(r.samples.len(), 21);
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
}
