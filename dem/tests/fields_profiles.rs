//! Analytic checks of the depth profiles: lattice solid fractions, imposed shear, imposed
//! velocity spread, wall handling, species fractions, periodic wrapping, time averaging.

#![allow(clippy::needless_range_loop)] // index loops over bins read more plainly here

use dem::fields::{Axis, Kernel, ProfileSpec, Snapshot, average, block_standard_error, profile};
use std::f64::consts::PI;

/// Particles at the given centres, all radius `r`, species 0, at rest.
fn snapshot(
    centres: Vec<[f64; 3]>,
    r: f64,
    lo: [f64; 3],
    hi: [f64; 3],
    periodic: [bool; 3],
) -> Snapshot {
    let n = centres.len();
    Snapshot {
        time: 0.0,
        id: (1..=n as u64).collect(),
        velocity: vec![[0.0; 3]; n],
        angular_velocity: vec![[0.0; 3]; n],
        radius: vec![r; n],
        species: vec![0; n],
        is_wall: vec![false; n],
        position: centres,
        box_lo: lo,
        box_hi: hi,
        periodic,
    }
}

/// Simple cubic lattice of `n^3` sites with spacing `a`, first site at `a/2 + shift`.
fn cubic(n: usize, a: f64, shift: f64) -> Vec<[f64; 3]> {
    let mut v = Vec::new();
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                v.push([
                    (i as f64 + 0.5) * a,
                    (j as f64 + 0.5) * a,
                    (k as f64 + 0.5) * a + shift,
                ]);
            }
        }
    }
    v
}

/// Face-centred cubic lattice of `n^3` conventional cells of side `a`.
fn fcc(n: usize, a: f64) -> Vec<[f64; 3]> {
    let basis = [
        [0.0, 0.0, 0.0],
        [0.5, 0.5, 0.0],
        [0.5, 0.0, 0.5],
        [0.0, 0.5, 0.5],
    ];
    let mut v = Vec::new();
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                for b in basis {
                    v.push([
                        (i as f64 + b[0] + 0.25) * a,
                        (j as f64 + b[1] + 0.25) * a,
                        (k as f64 + b[2] + 0.25) * a,
                    ]);
                }
            }
        }
    }
    v
}

#[test]
fn simple_cubic_lattice_gives_pi_over_six_for_any_bin_offset() {
    let a = 0.002;
    let n = 6;
    let l = n as f64 * a;
    let s = snapshot(cubic(n, a, 0.0), a / 2.0, [0.0; 3], [l; 3], [true; 3]);
    // Bins of width a and 2a, shifted by arbitrary offsets (not the whole box: no wrapping).
    for (bins, lo) in [(4usize, 0.3 * a), (2, 0.77 * a), (5, 0.5 * a)] {
        let w = if bins == 2 { 2.0 * a } else { a };
        let spec = ProfileSpec::new(Axis::Z, lo, lo + bins as f64 * w, bins);
        let p = profile(&s, &spec).unwrap();
        for (b, phi) in p.solid_fraction.iter().enumerate() {
            assert!(
                (phi - PI / 6.0).abs() < 1e-12,
                "bins {bins} lo {lo} bin {b}: {phi}"
            );
        }
    }
}

#[test]
fn fcc_lattice_gives_its_packing_fraction_exact_and_gaussian() {
    let a = 0.004;
    let n = 4;
    let l = n as f64 * a;
    let r = a / (2.0 * 2f64.sqrt());
    let s = snapshot(fcc(n, a), r, [0.0; 3], [l; 3], [true; 3]);
    let exact = PI / (3.0 * 2f64.sqrt());
    // The whole periodic box, bins of a/2 (the layer period of fcc along z): exact.
    let p = profile(&s, &ProfileSpec::new(Axis::Z, 0.0, l, 2 * n)).unwrap();
    assert!(p.periodic);
    for phi in &p.solid_fraction {
        assert!((phi - exact).abs() < 1e-12, "{phi} vs {exact}");
    }
    // Gaussian kernel of width a (twice the layer spacing) on fine bins: the cut at 3w leaves
    // a lattice ripple of a few 1e-5 (a kernel as narrow as the layer spacing leaves ~2e-4).
    let mut spec = ProfileSpec::new(Axis::Z, 0.0, l, 64);
    spec.kernel = Kernel::Gaussian { width: a };
    let p = profile(&s, &spec).unwrap();
    for phi in &p.solid_fraction {
        assert!((phi - exact).abs() < 5e-5 * exact, "{phi} vs {exact}");
    }
    // Volume is conserved by the (discretely normalised) Gaussian kernel.
    let total: f64 = p.solid_fraction.iter().sum::<f64>() * p.area * p.bin_width;
    let vol = s.len() as f64 * 4.0 / 3.0 * PI * r.powi(3);
    assert!((total - vol).abs() < 1e-12 * vol, "{total} vs {vol}");
}

#[test]
fn sphere_across_periodic_boundary_is_split_and_conserved() {
    let r = 0.001;
    let s = snapshot(
        vec![[0.005, 0.005, 0.0103]],
        r,
        [0.0; 3],
        [0.01; 3],
        [true; 3],
    );
    // z = 0.0103 lies outside the box: wrapped to 0.0003, the sphere spans bin 9 and bins 0, 1.
    let p = profile(&s, &ProfileSpec::new(Axis::Z, 0.0, 0.01, 10)).unwrap();
    let vol = 4.0 / 3.0 * PI * r.powi(3);
    let bin_vol = p.area * p.bin_width;
    let total: f64 = p.solid_fraction.iter().sum::<f64>() * bin_vol;
    assert!((total - vol).abs() < 1e-15 * 1e6 * vol);
    assert!(p.solid_fraction[9] > 0.0 && p.solid_fraction[0] > 0.0 && p.solid_fraction[1] > 0.0);
    // Bin 9 holds the cap below z = 0 (height 0.7 mm): pi h^2 (3r - h) / 3.
    let h = 0.0007;
    let cap = PI * h * h * (3.0 * r - h) / 3.0;
    assert!((p.solid_fraction[9] * bin_vol - cap).abs() < 1e-12 * vol / vol * cap.max(1e-30) * 1e3);
}

#[test]
fn imposed_linear_velocity_gives_its_shear_rate() {
    let a = 0.002;
    let n = 16;
    let l = n as f64 * a;
    let gd = 37.5;
    let mut s = snapshot(
        cubic(n, a, 0.0),
        a / 2.0,
        [0.0; 3],
        [l; 3],
        [true, true, false],
    );
    for i in 0..s.len() {
        s.velocity[i] = [gd * s.position[i][2] + 0.3, 0.1, 0.0];
    }
    // Exact binning, bins of one lattice spacing inside the lattice: every bin's mass centroid
    // sits at the same offset in its bin, so V_b = gamma_dot y_b + const and every difference
    // (central inside, one-sided second order at the ends) is exact.
    let p = profile(&s, &ProfileSpec::new(Axis::Z, 0.7 * a, l - 1.3 * a, n - 2)).unwrap();
    for (b, x) in p.shear_rate().iter().enumerate() {
        assert!((x - gd).abs() < 1e-9 * gd, "exact bin {b}: {x}");
    }
    // Gaussian kernel (w = 2a) on bins at least 3w inside the material, one lattice spacing
    // wide so that every bin centre has the same lattice phase (with a phase that alternates
    // between bins, the kernel's lattice ripple, a centroid offset of ~2.5e-4 w here, shows
    // up in the one-sided end differences as a 0.4 % error).
    let mut spec = ProfileSpec::new(Axis::Z, 6.0 * a, l - 6.0 * a, 4);
    spec.kernel = Kernel::Gaussian { width: 2.0 * a };
    let p = profile(&s, &spec).unwrap();
    for (b, x) in p.shear_rate().iter().enumerate() {
        assert!((x - gd).abs() < 1e-9 * gd, "gaussian bin {b}: {x}");
    }
}

#[test]
fn known_velocity_spread_gives_its_granular_temperature_despite_shear() {
    let a = 0.002;
    let n = 8;
    let l = n as f64 * a;
    let (gd, sx, sy) = (200.0, 0.03, 0.02);
    let mut s = snapshot(
        cubic(n, a, 0.0),
        a / 2.0,
        [0.0; 3],
        [l; 3],
        [true, true, false],
    );
    for i in 0..s.len() {
        let p = s.position[i];
        let (ix, iy) = ((p[0] / a) as i64, (p[1] / a) as i64);
        // Checkerboards: zero mean in every layer, variance sx^2 and sy^2.
        let dx = if (ix + iy) % 2 == 0 { sx } else { -sx };
        let dy = if ix % 2 == 0 { sy } else { -sy };
        s.velocity[i] = [gd * p[2] + dx, dy, 0.0];
    }
    let spec = ProfileSpec::new(Axis::Z, a, l - a, 6);
    let p = profile(&s, &spec).unwrap();
    let tt = p.temperature_total();
    for b in 0..6 {
        let t = p.temperature[b];
        assert!(
            (t[0] - sx * sx).abs() < 1e-9 * sx * sx,
            "bin {b}: Txx {}",
            t[0]
        );
        assert!(
            (t[1] - sy * sy).abs() < 1e-9 * sy * sy,
            "bin {b}: Tyy {}",
            t[1]
        );
        assert!(t[2].abs() < 1e-15, "bin {b}: Tzz {}", t[2]);
        assert!((tt[b] - (sx * sx + sy * sy) / 3.0).abs() < 1e-9 * sx * sx);
    }
    // A naive bin variance would add gamma_dot^2 var(z) over a bin: here that is
    // (200 a)^2 / 12 = 1.3e-2 m^2/s^2, 15 times sx^2: the check above excludes it.
    assert!((gd * a).powi(2) / 12.0 > 5.0 * sx * sx);

    // Time average over two snapshots whose layer means differ by +-dv: eq. 4.2 over time
    // and bin gives T_xx = sx^2 + dv^2.
    let dv = 0.01;
    let mut s1 = s.clone();
    let mut s2 = s.clone();
    for i in 0..s.len() {
        s1.velocity[i][0] += dv;
        s2.velocity[i][0] -= dv;
    }
    s2.time = 0.01;
    let ps = vec![profile(&s1, &spec).unwrap(), profile(&s2, &spec).unwrap()];
    let avg = average(&ps, 2).unwrap();
    for b in 0..6 {
        let t = avg.temperature[b][0].mean;
        assert!(
            (t - (sx * sx + dv * dv)).abs() < 1e-9 * sx * sx,
            "bin {b}: {t}"
        );
        assert!((avg.shear_rate[b].mean - gd).abs() < 1e-8 * gd);
        assert!((avg.velocity[b][0].mean - (ps[0].velocity[b][0] - dv)).abs() < 1e-12);
        // The two block means of vx differ by 2 dv: SE = dv.
        assert!(
            (avg.velocity[b][0].err - dv).abs() < 1e-12,
            "{}",
            avg.velocity[b][0].err
        );
    }
}

#[test]
fn walls_count_in_solid_fraction_only_when_asked_and_never_in_velocity_or_c() {
    let a = 0.002;
    let n = 4;
    let l = n as f64 * a;
    let mut s = snapshot(
        cubic(n, a, 0.0),
        a / 2.0,
        [0.0; 3],
        [l; 3],
        [true, true, false],
    );
    for i in 0..s.len() {
        let z = s.position[i][2];
        if z < a {
            // Bottom layer: a wall moving fast (must not leak into the flow fields).
            s.is_wall[i] = true;
            s.velocity[i] = [100.0, 0.0, 0.0];
            s.species[i] = 2;
        } else {
            s.velocity[i] = [1.0, 0.0, 0.0];
            s.species[i] = if z < 2.5 * a { 0 } else { 1 };
        }
    }
    let mut spec = ProfileSpec::new(Axis::Z, 0.0, l, 4);
    spec.small_species = vec![0];
    let p = profile(&s, &spec).unwrap();
    assert!(
        p.solid_fraction[0].abs() < 1e-15,
        "walls excluded by default"
    );
    assert!((p.wall_fraction[0] - PI / 6.0).abs() < 1e-12);
    assert!(p.velocity[0][0].is_nan() && p.concentration()[0].is_nan());
    for b in 1..4 {
        assert!(
            (p.velocity[b][0] - 1.0).abs() < 1e-12,
            "bin {b}: {}",
            p.velocity[b][0]
        );
        assert!(p.temperature[b][0].abs() < 1e-20);
    }
    let c = p.concentration();
    assert!(
        (c[1] - 1.0).abs() < 1e-12 && c[2].abs() < 1e-12 && c[3].abs() < 1e-12,
        "{c:?}"
    );
    assert!((p.species_fraction[0][1] - PI / 6.0).abs() < 1e-12);
    spec.walls_in_solid_fraction = true;
    let p = profile(&s, &spec).unwrap();
    assert!((p.solid_fraction[0] - PI / 6.0).abs() < 1e-12);
}

#[test]
fn block_errors_follow_the_formula() {
    // Hand computed: values 1, 2, 4, 5 -> mean 3, sum of squares 10, SE = sqrt(10 / 12).
    let se = block_standard_error(&[1.0, 2.0, 4.0, 5.0]);
    assert!((se - (10.0f64 / 12.0).sqrt()).abs() < 1e-15);
    assert!(block_standard_error(&[1.0, f64::NAN]).is_nan());
    // Six snapshots in 3 blocks of 2 with c alternating between two lattices of species.
    let a = 0.002;
    let l = 4.0 * a;
    let mut ps = Vec::new();
    for k in 0..6 {
        let mut s = snapshot(cubic(4, a, 0.0), a / 2.0, [0.0; 3], [l; 3], [true; 3]);
        s.time = k as f64;
        // Fraction of small particles: k-th snapshot has 16 k small out of 64 (k < 4) -> c.
        let n_small = [8usize, 16, 24, 32, 40, 48][k];
        for i in 0..s.len() {
            s.species[i] = if i < n_small { 0 } else { 1 };
        }
        let mut spec = ProfileSpec::new(Axis::Z, 0.0, l, 1);
        spec.small_species = vec![0];
        ps.push(profile(&s, &spec).unwrap());
    }
    let avg = average(&ps, 3).unwrap();
    let c: Vec<f64> = [8.0, 16.0, 24.0, 32.0, 40.0, 48.0]
        .iter()
        .map(|x| x / 64.0)
        .collect();
    let blocks = [
        (c[0] + c[1]) / 2.0,
        (c[2] + c[3]) / 2.0,
        (c[4] + c[5]) / 2.0,
    ];
    let m = (blocks[0] + blocks[1] + blocks[2]) / 3.0;
    let se = (blocks.iter().map(|b| (b - m).powi(2)).sum::<f64>() / 6.0).sqrt();
    assert!((avg.concentration[0].mean - m).abs() < 1e-12);
    assert!((avg.concentration[0].err - se).abs() < 1e-12);
    assert_eq!(avg.blocks, 3);
    assert!((avg.time - 2.5).abs() < 1e-15);
}

#[test]
fn bad_spec_and_snapshot_are_rejected_with_the_field_named() {
    let s = snapshot(vec![[0.0; 3]], 0.001, [0.0; 3], [0.01; 3], [true; 3]);
    let e = profile(&s, &ProfileSpec::new(Axis::Z, 0.0, 0.01, 0)).unwrap_err();
    assert!(e.to_string().contains("bins"), "{e}");
    let mut spec = ProfileSpec::new(Axis::Z, 0.0, 0.01, 4);
    spec.kernel = Kernel::Gaussian { width: -1.0 };
    assert!(
        profile(&s, &spec)
            .unwrap_err()
            .to_string()
            .contains("kernel width")
    );
    let mut bad = s.clone();
    bad.radius = vec![0.0];
    let e = profile(&bad, &ProfileSpec::new(Axis::Z, 0.0, 0.01, 4)).unwrap_err();
    assert!(e.to_string().contains("radius"), "{e}");
    let mut bad = s.clone();
    bad.species.clear();
    let e = profile(&bad, &ProfileSpec::new(Axis::Z, 0.0, 0.01, 4)).unwrap_err();
    assert!(e.to_string().contains("species"), "{e}");
}

#[test]
fn strips_pool_back_to_the_whole_cell_profile() {
    use dem::fields::{average_blocks, profile_strips};
    let a = 0.002;
    let n = 8;
    let l = n as f64 * a;
    let mut s = snapshot(
        cubic(n, a, 0.0),
        a / 2.0,
        [0.0; 3],
        [l; 3],
        [true, true, false],
    );
    for i in 0..s.len() {
        let p = s.position[i];
        s.species[i] = u32::from(p[0] > 0.5 * l && p[2] > 0.5 * l);
        s.velocity[i] = [10.0 * p[2] + p[0], 0.0, 0.0];
    }
    let mut spec = ProfileSpec::new(Axis::Z, 0.0, l, 4);
    spec.small_species = vec![0];
    let whole = profile(&s, &spec).unwrap();
    let strips = profile_strips(&s, &spec, Axis::X, 4).unwrap();
    assert_eq!(strips.len(), 4);
    let blocks: Vec<Vec<_>> = strips.into_iter().map(|p| vec![p]).collect();
    let avg = average_blocks(&blocks).unwrap();
    let c = whole.concentration();
    for b in 0..4 {
        assert!((avg.solid_fraction[b].mean - whole.solid_fraction[b]).abs() < 1e-12);
        assert!((avg.concentration[b].mean - c[b]).abs() < 1e-12);
        assert!((avg.velocity[b][0].mean - whole.velocity[b][0]).abs() < 1e-12);
    }
    // Lower half: all small in every strip (zero error); upper half: strips x < l/2 all small,
    // x > l/2 all large: block values 1, 1, 0, 0 -> SE = sqrt(1 / 12).
    assert_eq!(avg.concentration[0].err, 0.0);
    assert!((avg.concentration[3].err - (1.0f64 / 12.0).sqrt()).abs() < 1e-12);
    assert!(profile_strips(&s, &spec, Axis::Z, 4).is_err());
}

mod conservation {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        /// Every sphere's shares add up to its volume: periodic bins (any position, wrapped),
        /// exact and Gaussian, and the solid fraction integrates to the total volume.
        #[test]
        fn shares_sum_to_the_particle_volumes(
            parts in proptest::collection::vec((-0.02f64..0.03, 0.0002f64..0.002), 1..40),
            bins in 1usize..30,
            width in 0.0005f64..0.004,
            gaussian in any::<bool>(),
        ) {
            let l = 0.01;
            let n = parts.len();
            let mut s = snapshot(
                parts.iter().map(|&(z, _)| [0.005, 0.005, z]).collect(),
                0.001, [0.0; 3], [l; 3], [true; 3],
            );
            s.radius = parts.iter().map(|&(_, r)| r).collect();
            let mut spec = ProfileSpec::new(Axis::Z, 0.0, l, bins);
            if gaussian {
                spec.kernel = Kernel::Gaussian { width };
            }
            let p = profile(&s, &spec).unwrap();
            let total: f64 = p.solid_fraction.iter().sum::<f64>() * p.area * p.bin_width;
            let vol: f64 = (0..n).map(|i| s.volume(i)).sum();
            prop_assert!((total - vol).abs() <= 1e-12 * vol, "{} vs {}", total, vol);
            prop_assert!(p.solid_fraction.iter().all(|&f| f >= 0.0));
        }
    }
}
