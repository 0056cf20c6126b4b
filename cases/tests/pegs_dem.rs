//! The DEM peg case on small devices: a sphere in a free lane rolls like eq. 5.1 says,
//! results do not depend on the thread count, and smaller particles exit faster.

use cases::pegs::{DemPegCase, DemPegConfig};

fn short_case(particle_diameter: f64, length: f64) -> DemPegCase {
    let mut cfg = DemPegConfig::seed_simulation(particle_diameter);
    cfg.geometry.length = length;
    cfg.columns = 2;
    DemPegCase::new(cfg).unwrap()
}

#[test]
fn a_sphere_in_a_free_lane_rolls_at_five_sevenths_g_sin_theta() {
    // 1 mm sphere, 1 mm pegs, 2S = 10.4 mm: the lane y in (c, S - c), c = 1 mm, misses
    // every row; its middle y = S/2 never touches a peg.
    let case = short_case(1e-3, 0.06);
    let s = case.lattice.half_spacing;
    let t = case.trial_at(0, 0.5 * s).unwrap();
    assert_eq!(t.collisions, 0);
    let tu = case.unhindered_time();
    let exit = t.exit_time.unwrap();
    assert!(
        (exit / tu - 1.0).abs() < 0.01,
        "exit {exit} s vs rolling {tu} s"
    );
    // Sliding without friction would take sqrt(5/7) of it: the sphere really rolls.
    assert!(exit > 0.95 * tu);
    assert!(t.lateral_displacement.abs() < 1e-6 && t.max_height < 0.5e-3 * 1.01);
}

#[test]
fn trials_are_identical_for_any_thread_count_and_large_particles_are_slower() {
    let small = short_case(2e-3, 0.05);
    let large = short_case(4e-3, 0.05);
    let run = |case: &DemPegCase, threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| case.run(12, 7).unwrap())
    };
    let large_1 = run(&large, 1);
    assert_eq!(large_1, run(&large, 2));
    let small_out = run(&small, 2);
    let mean = |v: &[cases::pegs::DemTrial]| {
        v.iter().map(|t| t.exit_time.expect("exited")).sum::<f64>() / v.len() as f64
    };
    let (ms, ml) = (mean(&small_out), mean(&large_1));
    assert!(ms < ml, "small {ms} s, large {ml} s");
    let cs: u32 = small_out.iter().map(|t| t.collisions).sum();
    let cl: u32 = large_1.iter().map(|t| t.collisions).sum();
    assert!(cs < cl, "collisions small {cs}, large {cl}");
    // Every exit is slower than the unhindered roll.
    for t in large_1.iter().chain(&small_out) {
        assert!(t.exit_time.unwrap() > 0.99 * large.unhindered_time().min(small.unhindered_time()));
    }
}
