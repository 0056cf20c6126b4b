//! Thread-count determinism: runs in rayon pools of 1, 2, 3 and 4 threads give bitwise
//! identical states (compared through the checkpoint bytes: every position, velocity, force
//! and contact history).

use dem::setup::chute::{ChuteSetup, chute_builder, chute_data};
use dem::{ContactLaw, Material, Motion, Plane, SimBox, Sphere, SystemBuilder};

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

#[test]
fn chute_is_bitwise_identical_for_any_thread_count() {
    let data = chute_data(1, 1).unwrap();
    let run = |threads: usize| {
        in_pool(threads, || {
            let mut b = chute_builder(&data, &ChuteSetup::default()).unwrap();
            b.reorder_interval(2);
            let mut sys = b.build().unwrap();
            sys.run(400, &mut []).unwrap();
            assert!(
                sys.neighbour_builds() > 5,
                "the run must rebuild (and reorder) the list"
            );
            assert_eq!(
                sys.step_threads(),
                threads,
                "the step must run on every thread of the pool (one particle range each)"
            );
            sys.checkpoint_bytes()
        })
    };
    let one = run(1);
    for t in [2, 3, 4] {
        assert!(
            run(t) == one,
            "state after 400 steps differs between 1 and {t} threads"
        );
    }
}

/// The weight of the contacts in the split into thread ranges moves the split, never a bit
/// of the result.
#[test]
fn the_contact_weight_of_the_split_changes_no_result() {
    let data = chute_data(1, 1).unwrap();
    let run = |threads: usize, weight: f64| {
        in_pool(threads, || {
            let mut sys = chute_builder(&data, &ChuteSetup::default())
                .unwrap()
                .build()
                .unwrap();
            sys.set_contact_weight(weight);
            sys.run(150, &mut []).unwrap();
            assert_eq!(sys.step_threads(), threads);
            sys.checkpoint_bytes()
        })
    };
    let one = run(1, 0.0);
    for w in [0.0, 4.0, 50.0] {
        assert!(run(2, w) == one, "2 threads, contact weight {w}");
    }
}

/// Polydisperse (size ratio 14), plastic contacts, rotating wall particles, planes.
#[test]
fn polydisperse_drum_with_walls_is_bitwise_identical() {
    let run = |threads: usize| {
        in_pool(threads, || {
            let l = 0.06;
            let mut b = SystemBuilder::new(SimBox::new(
                [-l, -l, 0.0],
                [l, l, 0.03],
                [false, false, true],
            ));
            let m = b
                .material(
                    Material::new(5e6, 0.3, 2500.0)
                        .with_yield_stress(5e4)
                        .with_friction(0.4),
                )
                .unwrap();
            b.contact_law(ContactLaw::plastic())
                .gravity([0.0, -9.81, 0.0])
                .time_step(2e-6);
            let rot = b.add_motion(Motion::Rotation {
                origin: [0.0; 3].into(),
                axis: [0.0, 0.0, 1.0].into(),
                angular_speed: 3.0,
            });
            // drum wall: 1 mm wall particles on a circle of radius 40 mm, two layers in z
            let rd = 0.04;
            let nw = (2.0 * std::f64::consts::PI * rd / 1.8e-3) as usize;
            for k in 0..nw {
                let a = 2.0 * std::f64::consts::PI * k as f64 / nw as f64;
                for z in [0.005, 0.015, 0.025] {
                    b.add_wall_sphere(Sphere::new([rd * a.cos(), rd * a.sin(), z], 1e-3, m), rot);
                }
            }
            b.add_plane(Plane::fixed([0.0, -0.05, 0.0], [0.0, 1.0, 0.0], m));
            // 14 mm spheres and 1 mm spheres inside
            b.add_sphere(Sphere::new([0.0, -0.02, 0.01], 7e-3, m).with_velocity([0.1, 0.0, 0.0]));
            b.add_sphere(Sphere::new([0.015, -0.01, 0.01], 7e-3, m));
            let mut k = 0;
            for i in 0..12 {
                for j in 0..10 {
                    for z in 0..6 {
                        let x = [
                            -0.02 + i as f64 * 2.2e-3,
                            -0.03 + j as f64 * 2.2e-3,
                            0.003 + z as f64 * 4.5e-3,
                        ];
                        let clear = |c: [f64; 3]| {
                            let d2: f64 = (0..3).map(|a| (x[a] - c[a]).powi(2)).sum();
                            d2 > (8.2e-3f64).powi(2)
                        };
                        if !(clear([0.0, -0.02, 0.01]) && clear([0.015, -0.01, 0.01])) {
                            continue;
                        }
                        k += 1;
                        b.add_sphere(
                            Sphere::new(x, 1e-3, m)
                                .with_velocity([0.0, -0.3 * (k % 3) as f64, 0.0])
                                .with_species(1),
                        );
                    }
                }
            }
            // a small system: split it into ranges anyway
            b.parallel_grain(1);
            let mut sys = b.build().unwrap();
            assert_eq!(
                sys.step_threads(),
                threads.min(sys.particles().len().div_ceil(256))
            );
            assert!(threads == 1 || sys.step_threads() > 1);
            // single steps and runs with observer stops mixed: segments of every length
            for _ in 0..7 {
                sys.step().unwrap();
            }
            sys.run(3000 - 7, &mut []).unwrap();
            eprintln!(
                "drum: {} contacts, {} list builds",
                sys.contact_count(),
                sys.neighbour_builds()
            );
            assert!(sys.contact_count() > 10);
            sys.checkpoint_bytes()
        })
    };
    let one = run(1);
    for t in [2, 4] {
        assert!(
            run(t) == one,
            "drum state differs between 1 and {t} threads"
        );
    }
}
