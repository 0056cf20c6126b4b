//! Conservation laws: momentum to round-off in a closed periodic box (with damping and
//! friction), total energy to 1e-6 over 1e5 steps without damping and friction.

use dem::{ContactLaw, EnergyRecorder, Material, SimBox, Sphere, SystemBuilder};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Random non-overlapping spheres (radii in [r, 1.5 r]) on a jittered lattice in a fully
/// periodic cube, random velocities and spins.
fn gas(
    builder: &mut SystemBuilder,
    mat: dem::MaterialId,
    n_side: usize,
    spacing: f64,
    r: f64,
    v: f64,
    seed: u64,
) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for i in 0..n_side {
        for j in 0..n_side {
            for k in 0..n_side {
                let x = [
                    (i as f64 + 0.5) * spacing + rng.random_range(-0.05..0.05) * spacing,
                    (j as f64 + 0.5) * spacing + rng.random_range(-0.05..0.05) * spacing,
                    (k as f64 + 0.5) * spacing + rng.random_range(-0.05..0.05) * spacing,
                ];
                let rad = r * rng.random_range(1.0..1.5);
                let vel = [
                    rng.random_range(-v..v),
                    rng.random_range(-v..v),
                    rng.random_range(-v..v),
                ];
                let w = [
                    rng.random_range(-1.0..1.0) * v / r,
                    rng.random_range(-1.0..1.0) * v / r,
                    0.0,
                ];
                builder.add_sphere(
                    Sphere::new(x, rad, mat)
                        .with_velocity(vel)
                        .with_angular_velocity(w),
                );
            }
        }
    }
}

#[test]
fn momentum_is_conserved_to_round_off_in_a_periodic_box() {
    let (n_side, spacing, r) = (6, 2.6e-3, 1e-3);
    let l = n_side as f64 * spacing;
    let mut b = SystemBuilder::new(SimBox::new([0.0; 3], [l; 3], [true; 3]));
    let m = b
        .material(
            Material::new(5e6, 0.3, 2500.0)
                .with_restitution(0.5)
                .with_friction(0.5),
        )
        .unwrap();
    b.contact_law(ContactLaw::hertz_restitution())
        .time_step(1e-5);
    gas(&mut b, m, n_side, spacing, r, 1.0, 7);
    let mut sys = b.build().unwrap();
    let momentum = |s: &dem::System| {
        let p = s.particles();
        let mut tot = nalgebra::Vector3::zeros();
        let mut scale = 0.0;
        for k in 0..p.len() {
            tot += p.velocity[k] * p.mass[k];
            scale += p.mass[k] * p.velocity[k].norm();
        }
        (tot, scale)
    };
    let (p0, scale) = momentum(&sys);
    sys.run(5_000, &mut []).unwrap();
    let (p1, _) = momentum(&sys);
    let e = sys.energy();
    assert!(
        e.dissipated > 0.1 * (e.kinetic + e.dissipated),
        "collisions happened and dissipated energy"
    );
    let drift = (p1 - p0).norm() / scale;
    eprintln!(
        "momentum drift {drift:e} (relative to sum m|v|) over 5000 steps, {} builds",
        sys.neighbour_builds()
    );
    assert!(drift < 1e-13, "momentum drift {drift:e}");
}

#[test]
fn energy_is_conserved_without_damping_and_friction() {
    let (n_side, spacing, r) = (3, 3.0e-3, 1e-3);
    let l = n_side as f64 * spacing;
    let mut b = SystemBuilder::new(SimBox::new([0.0; 3], [l; 3], [true; 3]));
    let m = b
        .material(
            Material::new(5e6, 0.3, 2500.0)
                .with_damping(0.0)
                .with_friction(0.0),
        )
        .unwrap();
    b.contact_law(ContactLaw::elastic()).time_step(2e-7);
    gas(&mut b, m, n_side, spacing, r, 0.5, 11);
    let mut sys = b.build().unwrap();
    let e0 = sys.energy().mechanical();
    let mut rec = EnergyRecorder {
        interval: 1000,
        records: Vec::new(),
    };
    sys.run(100_000, &mut [&mut rec]).unwrap();
    let worst = rec
        .records
        .iter()
        .map(|(_, e)| (e.mechanical() - e0).abs() / e0)
        .fold(0.0, f64::max);
    let contacts_seen = rec.records.iter().filter(|(_, e)| e.elastic > 0.0).count();
    eprintln!(
        "energy: worst relative deviation {worst:e} over 1e5 steps ({} records, {contacts_seen} with contacts), {} list builds",
        rec.records.len(),
        sys.neighbour_builds()
    );
    assert!(contacts_seen > 0, "the test must include collisions");
    assert!(worst < 1e-6, "energy deviation {worst:e}");
}

/// Energy bookkeeping of one damped head-on collision: the dissipated energy equals the
/// kinetic energy lost, `(1 - e^2) 1/2 m* v^2`, once the spheres have separated.
#[test]
fn dissipated_energy_of_a_collision() {
    let r = 1e-3;
    let mut b = SystemBuilder::new(SimBox::new([-0.01; 3], [0.01; 3], [false; 3]));
    let m = b
        .material(Material::new(5e6, 0.3, 2500.0).with_restitution(0.5))
        .unwrap();
    b.contact_law(ContactLaw::hertz_restitution())
        .time_step(1e-7);
    let v = 1.0;
    b.add_sphere(Sphere::new([-r - 1e-6, 0.0, 0.0], r, m).with_velocity([0.5 * v, 0.0, 0.0]));
    b.add_sphere(Sphere::new([r + 1e-6, 0.0, 0.0], r, m).with_velocity([-0.5 * v, 0.0, 0.0]));
    let mut sys = b.build().unwrap();
    let e0 = sys.energy();
    assert!(e0.dissipated.abs() < 1e-18 && e0.elastic == 0.0);
    sys.run(5_000, &mut []).unwrap(); // contact lasts 2.9e-4 s = 2,900 steps
    let p = sys.particles();
    let vrel = p.velocity[sys.index_of(1)].x - p.velocity[sys.index_of(0)].x;
    let e = vrel / v; // relative velocity before was -v
    let e1 = sys.energy();
    assert_eq!(e1.elastic, 0.0, "separated");
    let lost = (1.0 - e * e) * e0.kinetic;
    assert!(
        (e1.dissipated - lost).abs() < 1e-9 * e0.kinetic,
        "dissipated {} vs {lost}",
        e1.dissipated
    );
    assert!((e - 0.5).abs() < 1e-3, "e = {e}");
}
