//! Done-when check of the peg random walk: for the experiment geometry of the seed's Table 9
//! (2S = 19.05 mm, peg diameter 3.18 mm, L = 726 mm, theta = 26 degrees) the walk's mean exit
//! time must lie within 15% of the seed's theory value for 4.88 mm particles (0.96 s) and
//! within 25% for 6.9 mm particles (3.84 s) (seed Table 10, "Theory" column).

use cases::pegs::{PegGeometry, WalkModel};

fn mean_exit_time(particle_diameter: f64) -> (f64, f64) {
    let model = WalkModel::seed_walk(PegGeometry::table9_experiment(particle_diameter)).unwrap();
    let s = model.simulate(20_000, 2011, 0.1).unwrap();
    (s.mean_exit_time, s.mean_exit_time_stderr)
}

#[test]
fn small_particle_mean_exit_time_matches_table10_theory() {
    let (t, se) = mean_exit_time(4.88e-3);
    let rel = (t - 0.96) / 0.96;
    assert!(se < 0.01 * t, "Monte Carlo error too large: {se}");
    assert!(
        rel.abs() < 0.15,
        "4.88 mm: walk {t:.4} s vs seed 0.96 s ({:+.1}%)",
        100.0 * rel
    );
}

#[test]
fn large_particle_mean_exit_time_matches_table10_theory() {
    let (t, se) = mean_exit_time(6.9e-3);
    let rel = (t - 3.84) / 3.84;
    assert!(se < 0.01 * t, "Monte Carlo error too large: {se}");
    assert!(
        rel.abs() < 0.25,
        "6.9 mm: walk {t:.4} s vs seed 3.84 s ({:+.1}%)",
        100.0 * rel
    );
}

#[test]
fn smaller_particles_exit_faster_as_in_table10() {
    let (small, _) = mean_exit_time(4.88e-3);
    let (large, _) = mean_exit_time(6.9e-3);
    assert!(large > 2.0 * small, "small {small} s, large {large} s");
}
