//! Domain decomposition with in-process ranks (`ThreadComm`, no MPI needed): a run split
//! over 2, 3 or 4 ranks (any thread count inside each) is bitwise identical to the serial
//! run, spheres migrate across rank boundaries and the periodic boundary with their
//! histories, and global checkpoints restart on another rank count. The same over MPI:
//! `examples/mpi_chute.rs` (feature `mpi`, run by `.ci/run`).

use dem::parallel::{Comm, Decomposed, SelfComm, ThreadComm, follow, lead_advance, stop_followers};
use dem::setup::chute::{ChuteSetup, chute_builder, chute_data};
use dem::{ContactLaw, DemError, Material, Motion, Plane, SimBox, Sphere, System, SystemBuilder};

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

/// The benchmark chute cell (4,374 spheres, x and y periodic, rough base of wall particles,
/// two planes, Hertz with tangential history), spatial reordering off.
fn chute() -> System {
    let data = chute_data(1, 1).unwrap();
    let mut b = chute_builder(&data, &ChuteSetup::default()).unwrap();
    b.reorder_interval(0).parallel_grain(1);
    b.build().unwrap()
}

/// A polydisperse drum section: plastic contacts (plastic memory), rotating wall particles,
/// a plane, z periodic.
fn drum() -> System {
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
        .time_step(2e-6)
        .reorder_interval(0)
        .parallel_grain(1);
    let rot = b.add_motion(Motion::Rotation {
        origin: [0.0; 3].into(),
        axis: [0.0, 0.0, 1.0].into(),
        angular_speed: 3.0,
    });
    let rd = 0.0385;
    let nw = (2.0 * std::f64::consts::PI * rd / 1.8e-3) as usize;
    for k in 0..nw {
        let a = 2.0 * std::f64::consts::PI * k as f64 / nw as f64;
        for z in [0.005, 0.015, 0.025] {
            b.add_wall_sphere(Sphere::new([rd * a.cos(), rd * a.sin(), z], 1e-3, m), rot);
        }
    }
    b.add_plane(Plane::fixed([0.0, -0.05, 0.0], [0.0, 1.0, 0.0], m));
    b.add_sphere(Sphere::new([0.0, -0.02, 0.01], 7e-3, m).with_velocity([0.1, 0.0, 0.0]));
    let mut k = 0;
    for i in 0..12 {
        for j in 0..10 {
            for z in 0..6 {
                let x = [
                    -0.02 + i as f64 * 2.2e-3,
                    -0.03 + j as f64 * 2.2e-3,
                    0.003 + z as f64 * 4.5e-3,
                ];
                let d2: f64 = (0..3).map(|a| (x[a] - [0.0, -0.02, 0.01][a]).powi(2)).sum();
                if d2 < (8.2e-3f64).powi(2) {
                    continue;
                }
                k += 1;
                b.add_sphere(
                    Sphere::new(x, 1e-3, m)
                        .with_velocity([0.0, -0.5 * (k % 3) as f64, 0.0])
                        .with_species(1),
                );
            }
        }
    }
    b.build().unwrap()
}

/// What one rank saw: spheres that changed owner, images that changed, the final ghost count.
#[derive(Debug, Default, Clone, Copy)]
struct Seen {
    migrated: usize,
    wrapped: usize,
    ghosts: usize,
    rebuilds: u64,
}

/// Runs `global` for `steps` on `n` in-process ranks (`threads` each, grid `dims`); returns
/// the gathered global system and what each rank saw.
fn run_split(
    global: &System,
    n: usize,
    dims: Option<[usize; 3]>,
    threads: usize,
    steps: u64,
) -> (System, Vec<Seen>) {
    let comms = ThreadComm::world(n);
    let mut out: Vec<(Option<System>, Seen)> = std::thread::scope(|s| {
        let hs: Vec<_> = comms
            .into_iter()
            .map(|c| {
                let g = global.clone();
                s.spawn(move || {
                    in_pool(threads, move || {
                        let mut d = Decomposed::new(g, c, dims).unwrap();
                        let owned0: Vec<u64> = owned_ids(&d);
                        let img0 = images(&d);
                        d.run(steps).unwrap();
                        let owned1 = owned_ids(&d);
                        let img1 = images(&d);
                        let seen = Seen {
                            migrated: owned1.iter().filter(|id| !owned0.contains(id)).count(),
                            wrapped: img1.iter().filter(|e| !img0.contains(e)).count(),
                            ghosts: d.ghost_count(),
                            rebuilds: d.timings().rebuilds,
                        };
                        (d.gather(), seen)
                    })
                })
            })
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let g = out[0].0.take().expect("rank 0 gathers");
    (g, out.into_iter().map(|o| o.1).collect())
}

fn owned_ids<C: Comm>(d: &Decomposed<C>) -> Vec<u64> {
    (0..d.local().particles().len())
        .filter(|&k| d.is_owned(k))
        .map(|k| d.global_id(k))
        .collect()
}

fn images<C: Comm>(d: &Decomposed<C>) -> Vec<(u64, [i32; 3])> {
    let p = d.local().particles();
    (0..p.len())
        .filter(|&k| d.is_owned(k))
        .map(|k| (d.global_id(k), p.image[k]))
        .collect()
}

#[test]
fn chute_split_over_ranks_is_bitwise_the_serial_run() {
    let global = chute();
    let steps = 300;
    let mut serial = global.clone();
    serial.run(steps, &mut []).unwrap();
    let want = serial.checkpoint_bytes();
    for (n, dims, threads) in [
        (1, None, 1),
        (2, None, 1),
        (2, None, 2),
        (3, None, 1),
        (4, Some([2, 2, 1]), 1),
        // split along z: the upper rank holds no sphere (the flow is 41 mm deep in a 0.2 m box)
        (2, Some([1, 1, 2]), 1),
    ] {
        let (g, seen) = run_split(&global, n, dims, threads, steps);
        assert_eq!(g.step_count(), steps);
        assert!(
            g.checkpoint_bytes() == want,
            "{n} ranks ({dims:?}, {threads} threads each): state after {steps} steps differs \
             from the serial run"
        );
        if n > 1 && dims != Some([1, 1, 2]) {
            let s = |f: fn(&Seen) -> usize| seen.iter().map(f).sum::<usize>();
            assert!(
                s(|x| x.migrated) > 20,
                "{n} ranks: too few migrations {seen:?}"
            );
            assert!(
                s(|x| x.wrapped) > 5,
                "{n} ranks: nothing crossed x = 0 {seen:?}"
            );
            assert!(s(|x| x.ghosts) > 100, "{seen:?}");
            assert!(seen[0].rebuilds >= 3, "{seen:?}");
        }
    }
}

#[test]
fn plastic_drum_split_over_ranks_is_bitwise_the_serial_run() {
    let global = drum();
    let steps = 1500;
    let mut serial = global.clone();
    serial.run(steps, &mut []).unwrap();
    assert!(serial.contact_count() > 10, "the drum must have contacts");
    for (n, threads) in [(2, 2), (3, 1)] {
        let (g, seen) = run_split(&global, n, None, threads, steps);
        assert_eq!(
            g.particles(),
            serial.particles(),
            "{n} ranks: particle state differs"
        );
        assert!(seen.iter().all(|s| s.rebuilds > 0), "{seen:?}");
        // the wall work of the rotating drum is summed per rank, then over ranks: equal to
        // rounding, not bitwise (the one quantity that is not; docs/performance.md, "MPI")
        let (a, b) = (g.energy().wall_work, serial.energy().wall_work);
        assert!(
            b.abs() > 0.0 && (a - b).abs() <= 1e-12 * b.abs(),
            "{n} ranks: wall work {a} vs {b}"
        );
    }
}

#[test]
fn global_checkpoints_restart_on_another_rank_count() {
    let dir = tempfile::tempdir().unwrap();
    let global = chute();
    let mut serial = global.clone();
    serial.run(240, &mut []).unwrap();
    let want = serial.checkpoint_bytes();
    // 2 ranks write at step 120 (mid-segment: the list of the last build travels too)
    let path = dir.path().join("two.ckp");
    let comms = ThreadComm::world(2);
    std::thread::scope(|s| {
        for c in comms {
            let (g, p) = (global.clone(), path.clone());
            s.spawn(move || {
                let mut d = Decomposed::new(g, c, None).unwrap();
                d.run(120).unwrap();
                d.write_checkpoint(&p).unwrap();
            });
        }
    });
    // 2 -> 1 (the serial engine and one rank)
    let mut one = System::read_checkpoint(&path).unwrap();
    one.run(120, &mut []).unwrap();
    assert!(one.checkpoint_bytes() == want, "2 -> serial differs");
    let mut d = Decomposed::read_checkpoint(&path, SelfComm, None).unwrap();
    d.run(120).unwrap();
    assert!(
        d.gather().unwrap().checkpoint_bytes() == want,
        "2 -> 1 differs"
    );
    // 1 -> 2 and 1 -> 3: a serial checkpoint at step 120 split over more ranks
    let mut half = global.clone();
    half.run(120, &mut []).unwrap();
    let path1 = dir.path().join("one.ckp");
    half.write_checkpoint(&path1).unwrap();
    for n in [2, 3] {
        let comms = ThreadComm::world(n);
        let got: Vec<Option<Vec<u8>>> = std::thread::scope(|s| {
            let hs: Vec<_> = comms
                .into_iter()
                .map(|c| {
                    let p = path1.clone();
                    s.spawn(move || {
                        let mut d = Decomposed::read_checkpoint(&p, c, None).unwrap();
                        d.run(120).unwrap();
                        d.gather().map(|g| g.checkpoint_bytes())
                    })
                })
                .collect();
            hs.into_iter().map(|h| h.join().unwrap()).collect()
        });
        assert!(got[0].as_ref().unwrap() == &want, "1 -> {n} differs");
    }
}

/// A system built with spatial reordering (the builder's default) sums forces in cell order;
/// split over ranks it runs in id order: bitwise the same on every rank count, within
/// rounding of the serial run (the size of the difference is printed for
/// docs/performance.md).
#[test]
fn reordered_systems_agree_across_rank_counts() {
    let data = chute_data(1, 1).unwrap();
    let mut b = chute_builder(&data, &ChuteSetup::default()).unwrap();
    b.reorder_interval(2);
    let global = b.build().unwrap();
    let steps = 300;
    let mut serial = global.clone();
    serial.run(steps, &mut []).unwrap();
    let (one, _) = run_split(&global, 1, None, 1, steps);
    let (two, _) = run_split(&global, 2, None, 1, steps);
    let (three, _) = run_split(&global, 3, None, 2, steps);
    assert!(
        two.checkpoint_bytes() == one.checkpoint_bytes(),
        "1 vs 2 ranks"
    );
    assert!(
        three.checkpoint_bytes() == one.checkpoint_bytes(),
        "1 vs 3 ranks"
    );
    let mut dx = 0.0f64;
    let mut dv = 0.0f64;
    let (p, q) = (serial.particles(), one.particles());
    for id in 0..p.len() as u64 {
        let (a, b) = (serial.index_of(id), one.index_of(id));
        dx = dx.max((p.position[a] - q.position[b]).norm());
        dv = dv.max((p.velocity[a] - q.velocity[b]).norm());
    }
    eprintln!(
        "reordered serial vs decomposed after {steps} steps: max |dx| = {dx:e} m, max |dv| = {dv:e} m/s"
    );
    // the difference starts at rounding (1e-16 relative) and grows with the chaotic flow;
    // after 300 steps it was 2e-15 m and 3.5e-11 m/s
    assert!(dx > 0.0, "the summation orders differ, so must the bits");
    assert!(dx < 1e-11 && dv < 1e-7, "dx {dx:e} m, dv {dv:e} m/s");
}

/// The case framework's mode: rank 0 holds the global system and samples it, the advances
/// between samples run on all ranks.
#[test]
fn rank_zero_leads_the_others_follow() {
    let global = chute();
    let mut serial = global.clone();
    serial.run(300, &mut []).unwrap();
    let comms = ThreadComm::world(3);
    let lead = std::thread::scope(|s| {
        let mut it = comms.into_iter();
        let c0 = it.next().unwrap();
        for c in it {
            s.spawn(move || follow(&c, None));
        }
        let mut sys = global.clone();
        let mut seen = Vec::new();
        for _ in 0..3 {
            lead_advance(&mut sys, 100, &c0, None).unwrap();
            seen.push(sys.step_count());
        }
        stop_followers(&c0);
        (sys, seen)
    });
    assert_eq!(lead.1, [100, 200, 300]);
    assert!(lead.0.checkpoint_bytes() == serial.checkpoint_bytes());
}

#[test]
fn bad_decompositions_get_clear_errors() {
    let global = chute();
    // the cell is 40 x 20 mm, the cut-off 2 r_max + skin = 3 mm
    let err = |n: usize, dims: Option<[usize; 3]>| -> String {
        let comms = ThreadComm::world(n);
        let c = comms.into_iter().next().unwrap();
        match Decomposed::new(global.clone(), c, dims) {
            Err(e @ DemError::Decomposition { .. }) => e.to_string(),
            Err(e) => panic!("unexpected error {e}"),
            Ok(_) => panic!("{n} ranks {dims:?} accepted"),
        }
    };
    let e = err(2, Some([2, 2, 1]));
    assert!(e.contains("has 4 sub-domains, the run has 2 ranks"), "{e}");
    let e = err(16, Some([16, 1, 1]));
    assert!(e.contains("thinner than the contact cut-off"), "{e}");
    assert!(e.contains("at most 13 ranks"), "{e}");
    // 13 x 6 = 78 fit; 97 is prime and larger than 13
    let e = err(97, None);
    assert!(e.contains("97 ranks cannot split the box"), "{e}");
    // a checkpoint split over more ranks than fit
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("c.ckp");
    global.write_checkpoint(&path).unwrap();
    let c = ThreadComm::world(1).into_iter().next().unwrap();
    let e = Decomposed::read_checkpoint(&path, c, Some([14, 1, 1]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("has 14 sub-domains, the run has 1 ranks"), "{e}");
}
