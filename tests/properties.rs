//! Properties of the numerical cores that a fuzzer cannot judge, on random inputs (few cases,
//! small systems): the solver conserves mass and keeps c >= 0 with every library effect, a fit
//! does not depend on the order of the rows, coarse-graining does not depend on where the box
//! sits, and a checkpoint restores a random state bit for bit.

use cases::dataset::{DatasetOptions, dataset_from_snapshots};
use continuum::{FlowProfile, Mixture, Model, Problem, SolverOptions, solve_bins};
use dem::fields::Snapshot;
use dem::{ContactLaw, Material, SimBox, Sphere, System, SystemBuilder};
use fitting::synth::{SynthSpec, synthesize};
use fitting::{FitOptions, fit_model};
use proptest::prelude::*;

const H: f64 = 0.03;
const NB: usize = 10;

/// Few cases, from a fixed seed: the suite runs the same inputs every time.
fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        failure_persistence: None,
        rng_seed: proptest::test_runner::RngSeed::Fixed(15),
        ..ProptestConfig::default()
    }
}

/// A parameter value at fraction `u` of its range (log-uniform on a log scale), with the
/// segregation strengths kept where a 10-bin profile resolves the steady layer.
fn param_at(spec: &continuum::ParamSpec, u: f64) -> f64 {
    let (lo, hi) = match spec.name.as_str() {
        "beta" => (0.5, 8.0),
        "alpha" => (-0.4, 3.0),
        _ => (spec.lower, spec.upper),
    };
    let v = if spec.log_scale && lo > 0.0 {
        (lo.ln() + u * (hi.ln() - lo.ln())).exp()
    } else {
        lo + u * (hi - lo)
    };
    v.clamp(lo, hi)
}

proptest! {
    #![proptest_config(config(8))]

    /// Every library effect on top of the base model: the depth-integrated composition stays
    /// what it was (to round-off) and no bin goes negative, from random initial profiles and
    /// parameters (non-uniform shear rate and a temperature profile, so that every effect acts).
    #[test]
    fn solver_conserves_mass_and_positivity_for_every_library_effect(
        c0 in proptest::collection::vec(0.02f64..0.98, NB),
        u in proptest::collection::vec(0.0f64..1.0, 4),
    ) {
      for name in continuum::library_effect_names() {
        let model = Model::from_names(&[name]).unwrap();
        let specs = model.param_specs();
        let params: Vec<f64> = specs.iter().enumerate().map(|(i, s)| param_at(s, u[i % 4])).collect();
        let flow = FlowProfile {
            height: H,
            y: (0..NB).map(|j| (j as f64 + 0.5) * H / NB as f64).collect(),
            gamma_dot: (0..NB).map(|j| 30.0 - 2.0 * j as f64).collect(),
            temperature: Some((0..NB).map(|j| 1e-4 * (1.0 + 0.1 * j as f64)).collect()),
            diffusivity: None,
            pressure: None,
        };
        let mixture = Mixture { d_small: 0.002, d_large: 0.004 };
        let problem = Problem::new(mixture, flow, c0.clone());
        let m0: f64 = c0.iter().sum();
        // Mass with the default output (Richardson extrapolation of 5 and 10 cells per bin)
        // and with one grid; positivity on one grid, where the exponentially fitted fluxes give
        // an M-matrix. The extrapolation (4 c_10 - c_5) / 3 is not positivity preserving: it
        // dipped to -7.3e-6 with local_shear_diffusion on a steep layer (docs/validation.md).
        for extrapolate in [true, false] {
            let opts = SolverOptions { extrapolate, ..SolverOptions::default() };
            let sol = solve_bins(&model, &params, &problem, &[0.0, 20.0, 200.0], &opts).unwrap();
            for c in &sol.c {
                let m: f64 = c.iter().sum();
                prop_assert!((m - m0).abs() <= 1e-9 * m0, "{name} {params:?}: mass {m} vs {m0}");
                prop_assert!(c.iter().all(|v| v.is_finite()));
                if !extrapolate {
                    let min = c.iter().cloned().fold(f64::INFINITY, f64::min);
                    prop_assert!(min >= -1e-15, "{name} {params:?}: min c {min}");
                }
            }
        }
      }
    }
}

proptest! {
    #![proptest_config(config(3))]

    /// The rows of a dataset in any order give the same fit.
    #[test]
    fn fit_does_not_depend_on_the_order_of_the_rows(seed in 0u64..1000, perm_seed in any::<u64>()) {
        let spec = SynthSpec {
            name: "perm".into(),
            d_small: 0.002,
            d_large: 0.004,
            c_mean: 0.5,
            height: H,
            gamma_dot: vec![20.0; 6],
            temperature: None,
            times: vec![30.0, 90.0],
            noise_sigma: 0.01,
            seed,
        };
        let model = Model::linear();
        let ds = synthesize(&model, &[2.5], &spec).unwrap();
        let mut shuffled = ds.clone();
        // Fisher-Yates with a splitmix64 stream.
        let mut z = perm_seed;
        let mut next = || {
            z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut x = z;
            x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            x ^ (x >> 31)
        };
        for i in (1..shuffled.rows.len()).rev() {
            let j = (next() % (i as u64 + 1)) as usize;
            shuffled.rows.swap(i, j);
        }
        let opts = FitOptions::default();
        let a = fit_model(&ds, &model, &opts).unwrap();
        let b = fit_model(&shuffled, &model, &opts).unwrap();
        prop_assert!((a.chi2 - b.chi2).abs() <= 1e-9 * a.chi2.max(1e-12), "{} vs {}", a.chi2, b.chi2);
        for (p, q) in a.params.iter().zip(&b.params) {
            prop_assert!((p.value - q.value).abs() <= 1e-9 * p.value.abs().max(1e-12),
                "{}: {} vs {}", p.name, p.value, q.value);
        }
    }
}

/// A wall layer, then random small and large spheres above it, with a shear flow.
fn bed(seed: u64) -> Snapshot {
    let (lx, ly, lz) = (0.02, 0.02, 0.04);
    let mut s = Snapshot {
        time: 0.0,
        box_lo: [0.0; 3],
        box_hi: [lx, ly, lz],
        periodic: [true, true, false],
        ..Default::default()
    };
    let mut z = seed;
    let mut rnd = || {
        z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut x = z;
        x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((x ^ (x >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut id = 0;
    let mut push = |s: &mut Snapshot, p: [f64; 3], r: f64, sp: u32, wall: bool, v: [f64; 3]| {
        id += 1;
        s.id.push(id);
        s.position.push(p);
        s.radius.push(r);
        s.species.push(sp);
        s.is_wall.push(wall);
        s.velocity.push(v);
        s.angular_velocity.push([0.0; 3]);
    };
    for i in 0..10 {
        for j in 0..10 {
            let p = [(i as f64 + 0.5) * 0.002, (j as f64 + 0.5) * 0.002, 0.001];
            push(&mut s, p, 0.001, 2, true, [0.0; 3]);
        }
    }
    for _ in 0..300 {
        let small = rnd() < 0.6;
        let r = if small { 0.001 } else { 0.002 };
        let zz = 0.002 + r + rnd() * 0.02;
        let p = [rnd() * lx, rnd() * ly, zz];
        let v = [
            20.0 * (zz - 0.002) + 0.01 * (rnd() - 0.5),
            0.01 * (rnd() - 0.5),
            0.0,
        ];
        push(&mut s, p, r, if small { 0 } else { 1 }, false, v);
    }
    s
}

fn translated(s: &Snapshot, d: [f64; 3]) -> Snapshot {
    let mut t = s.clone();
    for p in &mut t.position {
        for (x, dx) in p.iter_mut().zip(d) {
            *x += dx;
        }
    }
    for (k, dk) in d.iter().enumerate() {
        t.box_lo[k] += dk;
        t.box_hi[k] += dk;
    }
    t
}

proptest! {
    #![proptest_config(config(4))]

    /// Moving the box and every particle by the same vector changes no profile value.
    #[test]
    fn coarse_graining_does_not_depend_on_where_the_box_sits(
        seed in 0u64..1000,
        dx in -1.0f64..1.0, dy in -1.0f64..1.0, dz in -1.0f64..1.0,
    ) {
        let snaps = vec![bed(seed), {
            let mut b = bed(seed + 1);
            b.time = 0.5;
            b
        }];
        let moved: Vec<Snapshot> = snaps.iter().map(|s| translated(s, [dx, dy, dz])).collect();
        let opts = DatasetOptions { bins: 6, ..Default::default() };
        let a = dataset_from_snapshots(&snaps, &opts).unwrap().dataset;
        let b = dataset_from_snapshots(&moved, &opts).unwrap().dataset;
        prop_assert_eq!(a.rows.len(), b.rows.len());
        prop_assert!((a.height - b.height).abs() <= 1e-9, "{} vs {}", a.height, b.height);
        prop_assert!((a.c_mean - b.c_mean).abs() <= 1e-12);
        for (r, q) in a.rows.iter().zip(&b.rows) {
            for (x, y, what) in [
                (r.y, q.y, "y"),
                (r.c, q.c, "c"),
                (r.c_err, q.c_err, "c_err"),
                (r.gamma_dot, q.gamma_dot, "gamma_dot"),
                (r.phi.unwrap_or(0.0), q.phi.unwrap_or(0.0), "phi"),
                (r.temperature.unwrap_or(0.0), q.temperature.unwrap_or(0.0), "T"),
            ] {
                prop_assert!((x - y).abs() <= 1e-7 * x.abs().max(1e-3), "{}: {} vs {}", what, x, y);
            }
        }
    }
}

fn random_system(seed: u64, n: usize) -> System {
    let mut z = seed;
    let mut rnd = || {
        z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut x = z;
        x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((x ^ (x >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    let l = 0.02;
    let mut b = SystemBuilder::new(SimBox::new([0.0; 3], [l; 3], [true, true, rnd() < 0.5]));
    let m = b
        .material(
            Material::new(1e6 * (1.0 + rnd()), 0.3, 2500.0)
                .with_restitution(0.3 + 0.6 * rnd())
                .with_friction(rnd()),
        )
        .unwrap();
    b.contact_law(ContactLaw::hertz_restitution())
        .gravity([0.0, 0.0, -9.81 * rnd()])
        .time_step(2e-5);
    let side = (n as f64).cbrt().ceil() as usize;
    let h = l / side as f64;
    for k in 0..n {
        let (i, j, q) = (k % side, (k / side) % side, k / (side * side));
        let r = 0.3 * h * (1.0 + 0.5 * rnd());
        let p = [
            (i as f64 + 0.5) * h,
            (j as f64 + 0.5) * h,
            (q as f64 + 0.5) * h,
        ];
        let v = [rnd() - 0.5, rnd() - 0.5, rnd() - 0.5];
        b.add_sphere(
            Sphere::new(p, r, m)
                .with_velocity(v)
                .with_angular_velocity([10.0 * rnd(), 0.0, -10.0 * rnd()])
                .with_species((k % 2) as u32),
        );
    }
    b.build().unwrap()
}

proptest! {
    #![proptest_config(config(4))]

    /// A random state, run a little (contacts with histories), checkpointed and restored: the
    /// restored system writes the same bytes and runs on identically.
    #[test]
    fn checkpoint_round_trip_of_random_states(seed in any::<u64>(), n in 8usize..40, steps in 0u64..200) {
        let mut a = random_system(seed, n);
        a.run(steps, &mut []).unwrap();
        let bytes = a.checkpoint_bytes();
        let mut b = System::from_checkpoint_bytes(&bytes, std::path::Path::new("random.ckpt")).unwrap();
        prop_assert!(b.checkpoint_bytes() == bytes);
        a.run(50, &mut []).unwrap();
        b.run(50, &mut []).unwrap();
        prop_assert!(a.checkpoint_bytes() == b.checkpoint_bytes());
    }
}
