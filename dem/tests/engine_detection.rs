//! Contact detection against brute force: polydisperse (size ratio 14), periodic axes,
//! wall particles; the multi-level grid finds every overlapping pair and nothing else.

use dem::{ContactLaw, Material, SimBox, Sphere, SystemBuilder};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[allow(clippy::needless_range_loop)]
fn brute_force_contacts(s: &dem::fields::Snapshot) -> usize {
    let l: Vec<f64> = (0..3).map(|k| s.box_hi[k] - s.box_lo[k]).collect();
    let mut n = 0;
    for a in 0..s.len() {
        for b in a + 1..s.len() {
            if s.is_wall[a] && s.is_wall[b] {
                continue;
            }
            let mut d2 = 0.0;
            for k in 0..3 {
                let mut d = s.position[a][k] - s.position[b][k];
                if s.periodic[k] {
                    d -= l[k] * (d / l[k]).round();
                }
                d2 += d * d;
            }
            let rs = s.radius[a] + s.radius[b];
            if d2 < rs * rs {
                n += 1;
            }
        }
    }
    n
}

#[test]
fn multi_level_grid_finds_all_contacts() {
    for (seed, periodic) in [
        (1u64, [true, true, true]),
        (2, [true, false, true]),
        (3, [false, false, false]),
    ] {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let l = 0.06;
        let mut b = SystemBuilder::new(SimBox::new([0.0; 3], [l; 3], periodic));
        let m = b.material(Material::new(5e6, 0.3, 2500.0)).unwrap();
        b.contact_law(ContactLaw::hertz_restitution())
            .overlap_limit(1e9)
            .time_step(1e-6);
        let mut pick = |r: f64| {
            [
                rng.random_range(r..l - r),
                rng.random_range(r..l - r),
                rng.random_range(r..l - r),
            ]
        };
        for k in 0..12 {
            let x = pick(7e-3);
            b.add_sphere(Sphere::new(x, 7e-3, m).with_velocity([0.1 * k as f64, 0.0, -0.2]));
        }
        for _ in 0..300 {
            b.add_sphere(Sphere::new(pick(2e-3), 2e-3, m).with_velocity([0.3, 0.1, 0.0]));
        }
        for _ in 0..1500 {
            b.add_sphere(Sphere::new(pick(0.5e-3), 0.5e-3, m).with_velocity([-0.2, 0.3, 0.1]));
        }
        for _ in 0..400 {
            b.add_wall_sphere(Sphere::new(pick(0.5e-3), 0.5e-3, m), 0);
        }
        let mut sys = b.build().unwrap();
        let brute = brute_force_contacts(&sys.snapshot());
        assert!(
            brute > 100,
            "the configuration must have many contacts ({brute})"
        );
        assert_eq!(
            sys.contact_count(),
            brute,
            "initial contacts, periodic {periodic:?}"
        );
        // move (several rebuilds and reorders, particles cross periodic faces) and check again
        for _ in 0..5 {
            if sys.run(400, &mut []).is_err() {
                break; // free particles may leave along non-periodic axes; what was checked stands
            }
            assert_eq!(
                sys.contact_count(),
                brute_force_contacts(&sys.snapshot()),
                "periodic {periodic:?}"
            );
        }
        assert!(sys.neighbour_builds() > 1);
    }
}

/// A sheared bed over a fixed layer of wall spheres: the surface moves, the base does not,
/// so the list lasts until the spread of the displacements, not twice the largest one,
/// reaches the skin (`dem::system::displacement`). Every contact must still be found.
#[test]
fn a_sheared_bed_keeps_every_contact() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let (lx, ly, lz) = (0.04, 0.02, 0.03);
    let mut b = SystemBuilder::new(SimBox::new([0.0; 3], [lx, ly, lz], [true, true, false]));
    let m = b.material(Material::new(5e6, 0.3, 2500.0)).unwrap();
    b.contact_law(ContactLaw::hertz_restitution())
        .overlap_limit(1e9)
        .time_step(2e-6);
    for _ in 0..300 {
        let x = [rng.random_range(0.0..lx), rng.random_range(0.0..ly), 0.5e-3];
        b.add_wall_sphere(Sphere::new(x, 0.5e-3, m), 0);
    }
    // a loose random packing (at most 2 % overlap) so the run starts without explosions
    let mut placed: Vec<([f64; 3], f64)> = Vec::new();
    for k in 0..4000 {
        let r = if k % 8 == 0 { 2e-3 } else { 1e-3 };
        let x = [
            rng.random_range(0.0..lx),
            rng.random_range(0.0..ly),
            rng.random_range(3e-3..lz - 2e-3),
        ];
        let clear = placed.iter().all(|(y, ry)| {
            let mut d2 = 0.0;
            for (ax, l) in [lx, ly, lz].into_iter().enumerate() {
                let mut d = x[ax] - y[ax];
                if ax < 2 {
                    d -= l * (d / l).round();
                }
                d2 += d * d;
            }
            d2 > (0.98 * (r + ry)).powi(2)
        });
        if clear {
            placed.push((x, r));
        }
    }
    for &(x, r) in &placed {
        // simple shear along x, 0 at the base to 2 m/s at the top, and a small spread
        let v = [
            2.0 * x[2] / lz + rng.random_range(-0.05..0.05),
            rng.random_range(-0.05..0.05),
            0.0,
        ];
        b.add_sphere(Sphere::new(x, r, m).with_velocity(v));
    }
    let mut sys = b.build().unwrap();
    assert!(placed.len() > 500, "{} spheres placed", placed.len());
    let mut seen = 0;
    for _ in 0..6 {
        if let Err(e) = sys.run(300, &mut []) {
            panic!("{e}");
        }
        let brute = brute_force_contacts(&sys.snapshot());
        assert_eq!(sys.contact_count(), brute);
        seen += brute;
    }
    assert!(seen > 100, "{seen} contacts seen");
    assert!(
        sys.neighbour_builds() > 3,
        "{} builds",
        sys.neighbour_builds()
    );
}
