//! Properties of the peg random walk that follow exactly from its definition (seed eqs.
//! 5.1-5.2): closed-form collision probabilities of the triangular lattice, the two-valued
//! exit time when every row is struck, exact scaling under the effects, and reproducibility
//! for any thread count.

use cases::pegs::{PegGeometry, Reading, WalkEffect, WalkEffects, WalkModel, s_curve};

const SEED: u64 = 99;

fn walk(geometry: PegGeometry, effects: WalkEffects) -> WalkModel {
    WalkModel::new(geometry, Reading::default(), effects).unwrap()
}

/// `c = R_p + R_peg`, `S`, and the probabilities `p0` (struck in the first row from a
/// uniform release) and `p1` (struck in the next row after a uniform re-placement by eq. 5.2).
fn lattice_probabilities(g: &PegGeometry) -> (f64, f64, f64, f64) {
    let c = 0.5 * (g.particle_diameter + g.peg_diameter);
    let s = 0.5 * g.spacing;
    let p0 = 2.0 * c / g.spacing;
    let p1 = (2.0 * c / (2.0 * s - 2.0 * c)).min(1.0);
    (c, s, p0, p1)
}

#[test]
fn results_are_identical_for_any_thread_count() {
    let model = walk(
        PegGeometry::table9_experiment(5.2e-3),
        WalkEffects::none()
            .with(WalkEffect::SpeedCarryover, Some(0.4))
            .with(WalkEffect::LateralSpread, Some(1.7)),
    );
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| model.run(3000, SEED).unwrap())
    };
    let one = run(1);
    assert_eq!(one, run(3));
    assert_eq!(one, run(4));
    assert_ne!(one, model.run(3000, SEED + 1).unwrap());
}

#[test]
fn free_fraction_and_unhindered_exits_follow_the_lattice_geometry() {
    // 4.88 mm particles: S > 2c, so straight free lanes exist between the rows' pegs.
    let g = PegGeometry::table9_experiment(4.88e-3);
    let (_, _, p0, p1) = lattice_probabilities(&g);
    let model = walk(g, WalkEffects::none());
    let n = 40_000;
    let out = model.run(n, SEED).unwrap();
    // Free: misses the first row, then misses the second row too.
    let expected = (1.0 - p0) * (1.0 - p1);
    let free: Vec<_> = out.iter().filter(|o| o.collisions == 0).collect();
    let frac = free.len() as f64 / n as f64;
    let sigma = (expected * (1.0 - expected) / n as f64).sqrt();
    assert!(
        (frac - expected).abs() < 5.0 * sigma,
        "free {frac} vs {expected}"
    );
    // A particle that strikes no peg takes exactly the unhindered time of eq. 5.1.
    let tu = model.unhindered_time();
    for o in free {
        assert!((o.exit_time / tu - 1.0).abs() < 1e-12);
        assert_eq!(o.lateral_displacement, 0.0);
    }
    // Every other trial is slower than unhindered.
    assert!(out.iter().all(|o| o.exit_time >= tu * (1.0 - 1e-12)));
}

#[test]
fn collisions_are_geometric_in_a_long_device() {
    // After a collision the particle is struck again in the next row with probability p1,
    // otherwise it sits in a free lane for good: collisions given at least one are geometric.
    for gamma in [None, Some(3.0), Some(0.5)] {
        let mut g = PegGeometry::table9_experiment(4.3e-3);
        g.length = 6.0;
        let (c, s, p0, p1u) = lattice_probabilities(&g);
        let p1 = match gamma {
            None => p1u,
            Some(gm) => {
                let w = 2.0 * s - 2.0 * c;
                let f = s - 2.0 * c;
                (s / w).powf(1.0 / gm) - (f / w).powf(1.0 / gm)
            }
        };
        let model = walk(
            g,
            WalkEffects::none().with(WalkEffect::LateralSpread, gamma),
        );
        let sm = model.simulate(40_000, SEED, 0.1).unwrap();
        let first = p0 + (1.0 - p0) * p1u;
        let expected = first / (1.0 - p1);
        let se = sm.std_collisions / (sm.trials as f64).sqrt();
        assert!(
            (sm.mean_collisions - expected).abs() < 5.0 * se,
            "gamma {gamma:?}: mean collisions {} vs {expected} (se {se})",
            sm.mean_collisions
        );
        assert!((sm.free_fraction - (1.0 - first)).abs() < 0.01);
    }
}

#[test]
fn a_particle_too_large_for_free_lanes_strikes_every_row() {
    // 6.9 mm particles: 2c >= S, so after the first collision every later row is struck and
    // the exit time takes one of two values, set by whether row 0 or row 1 is struck first.
    let g = PegGeometry::table9_experiment(6.9e-3);
    let (_, _, p0, p1) = lattice_probabilities(&g);
    assert_eq!(p1, 1.0);
    let model = walk(g, WalkEffects::none());
    let lat = model.lattice;
    let (n_rows, hp, a) = (lat.rows, lat.row_spacing, model.acceleration);
    let t_h = (2.0 * hp / a).sqrt();
    let t_end = (2.0 * (g.length - lat.row_x(n_rows - 1)) / a).sqrt();
    let t_row0 = n_rows as f64 * t_h + t_end;
    let t_row1 = (4.0 * hp / a).sqrt() + (n_rows - 2) as f64 * t_h + t_end;
    let n = 20_000;
    let out = model.run(n, SEED).unwrap();
    let mut from_row0 = 0usize;
    for o in &out {
        if o.collisions as usize == n_rows {
            from_row0 += 1;
            assert!((o.exit_time - t_row0).abs() < 1e-9 * t_row0);
        } else {
            assert_eq!(o.collisions as usize, n_rows - 1);
            assert!((o.exit_time - t_row1).abs() < 1e-9 * t_row1);
        }
    }
    let frac = from_row0 as f64 / n as f64;
    let sigma = (p0 * (1.0 - p0) / n as f64).sqrt();
    assert!(
        (frac - p0).abs() < 5.0 * sigma,
        "struck in row 0: {frac} vs {p0}"
    );
}

#[test]
fn rolling_acceleration_rescales_every_trial_exactly() {
    let g = PegGeometry::table9_experiment(5.5e-3);
    let base = walk(g, WalkEffects::none()).run(2000, SEED).unwrap();
    let k = 0.4;
    let slow = walk(
        g,
        WalkEffects::none().with(WalkEffect::RollingAcceleration, Some(k)),
    )
    .run(2000, SEED)
    .unwrap();
    let ratio = (5.0 / 7.0 / k).sqrt();
    for (b, s) in base.iter().zip(&slow) {
        assert_eq!(b.collisions, s.collisions);
        assert!((s.exit_time / b.exit_time - ratio).abs() < 1e-12);
    }
}

#[test]
fn speed_carryover_shortens_every_trial_rebound_lengthens_it_and_full_carryover_is_unhindered() {
    let g = PegGeometry::table9_experiment(6.0e-3);
    let times = |e: f64| {
        let m = walk(
            g,
            WalkEffects::none().with(WalkEffect::SpeedCarryover, Some(e)),
        );
        (m.unhindered_time(), m.run(3000, SEED).unwrap())
    };
    let (_, t0) = times(0.0);
    let (_, t3) = times(0.3);
    let (_, t7) = times(0.7);
    let (tu, t1) = times(1.0);
    let (_, tb) = times(-0.5);
    for i in 0..t0.len() {
        // Common random numbers: the path is the same, only the speed differs.
        assert_eq!(t0[i].collisions, t7[i].collisions);
        assert!(t3[i].exit_time <= t0[i].exit_time * (1.0 + 1e-12));
        assert!(t7[i].exit_time <= t3[i].exit_time * (1.0 + 1e-12));
        // A rebound up the incline costs time.
        assert!(tb[i].exit_time >= t0[i].exit_time * (1.0 - 1e-12));
        if t0[i].collisions > 0 {
            assert!(tb[i].exit_time > t0[i].exit_time);
        }
        // A particle that never loses speed exits at the unhindered time, pegs or not.
        assert!((t1[i].exit_time / tu - 1.0).abs() < 1e-9);
    }
}

#[test]
fn s_curve_rises_with_d_eff_and_jumps_where_free_lanes_close() {
    let base = PegGeometry::table9_experiment(4e-3);
    let d: Vec<f64> = (1..=18).map(|i| 0.05 * i as f64).collect();
    let pts = s_curve(
        base,
        Reading::default(),
        WalkEffects::none(),
        &d,
        4000,
        SEED,
    )
    .unwrap();
    for w in pts.windows(2) {
        assert!(w[1].mean_exit_time >= w[0].mean_exit_time - 1e-12, "{w:?}");
        assert!(
            w[1].mean_collisions >= w[0].mean_collisions - 1e-12,
            "{w:?}"
        );
    }
    // Free lanes close at R_p + R_peg = S / 2, i.e. d_eff* = (S/2 - R_peg) / (S - R_peg).
    let (s, rg) = (0.5 * base.spacing, 0.5 * base.peg_diameter);
    let d_star = (0.5 * s - rg) / (s - rg);
    let rows = base.lattice().unwrap().rows as f64;
    for p in &pts {
        if p.d_eff > d_star + 0.01 {
            assert!(p.mean_collisions > rows - 1.0, "{p:?}");
            assert_eq!(p.free_fraction, 0.0);
        } else if p.d_eff < d_star - 0.05 {
            assert!(p.mean_collisions < 0.2 * rows, "{p:?}");
        }
    }
    assert!(
        s_curve(
            base,
            Reading::default(),
            WalkEffects::none(),
            &[1.0],
            10,
            SEED
        )
        .is_err()
    );
}

#[test]
fn invalid_input_is_rejected_with_the_field_named() {
    let model = walk(PegGeometry::table9_experiment(4e-3), WalkEffects::none());
    let e = model.run(0, SEED).unwrap_err();
    assert_eq!(e.field(), Some("trials"));
    let e = WalkModel::new(
        PegGeometry::table9_experiment(4e-3),
        Reading::default(),
        WalkEffects::none().with(WalkEffect::SpeedCarryover, Some(1.5)),
    )
    .unwrap_err();
    assert_eq!(e.field(), Some("speed_carryover"));
    let e = WalkModel::seed_walk(PegGeometry::table9_experiment(15.9e-3)).unwrap_err();
    assert_eq!(e.field(), Some("particle_diameter"));
}

#[test]
fn transverse_jitter_is_a_gaussian_walk_and_closes_the_free_lanes() {
    // Point pegs and the centre-line test: no peg is ever struck, so the transverse
    // displacement is the sum of the jitter steps, variance (sigma 2S)^2 (L + H_p) / H_p.
    let mut g = PegGeometry::table9_experiment(4e-3);
    g.peg_diameter = 0.0;
    let sigma = 0.3;
    let reading = Reading {
        collision_test: cases::pegs::CollisionTest::CentreLine,
        ..Reading::default()
    };
    let m = WalkModel::new(
        g,
        reading,
        WalkEffects::none().with(WalkEffect::TransverseJitter, Some(sigma)),
    )
    .unwrap();
    let s = m.simulate(20_000, SEED, 0.1).unwrap();
    assert_eq!(s.mean_collisions, 0.0);
    let hp = m.lattice.row_spacing;
    let expected = (sigma * g.spacing).powi(2) * (g.length + hp) / hp;
    let rel = s.mean_square_lateral_displacement / expected - 1.0;
    assert!(
        rel.abs() < 0.05,
        "msd {} vs {expected}",
        s.mean_square_lateral_displacement
    );
    // In the Table 9 device the 4.88 mm particle's free lanes close: almost every trial
    // strikes pegs, and more of them than on straight lanes.
    let g = PegGeometry::table9_experiment(4.88e-3);
    let straight = walk(g, WalkEffects::none())
        .simulate(5000, SEED, 0.1)
        .unwrap();
    let jittered = walk(
        g,
        WalkEffects::none().with(WalkEffect::TransverseJitter, Some(0.5)),
    )
    .simulate(5000, SEED, 0.1)
    .unwrap();
    assert!(straight.free_fraction > 0.14);
    assert!(jittered.free_fraction < 0.01, "{}", jittered.free_fraction);
    assert!(jittered.mean_collisions > 3.0 * straight.mean_collisions);
}
