//! 2D fields (exact columns and Gaussian), vorticity, and the layer-pass count of section 3.4.4.

#![allow(clippy::needless_range_loop)] // index loops over bins read more plainly here

use dem::fields::layer_pass::{VorticityTable, count_layer_passes};
use dem::fields::{Axis, Field2d, Field2dSpec, Kernel, Snapshot, field2d};
use std::f64::consts::PI;

fn cubic(n: usize, a: f64) -> Snapshot {
    let mut position = Vec::new();
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                position.push([
                    (i as f64 + 0.5) * a,
                    (j as f64 + 0.5) * a,
                    (k as f64 + 0.5) * a,
                ]);
            }
        }
    }
    let m = position.len();
    let l = n as f64 * a;
    Snapshot {
        time: 0.0,
        id: (1..=m as u64).collect(),
        velocity: vec![[0.0; 3]; m],
        angular_velocity: vec![[0.0; 3]; m],
        radius: vec![a / 2.0; m],
        species: vec![0; m],
        is_wall: vec![false; m],
        position,
        box_lo: [0.0; 3],
        box_hi: [l; 3],
        periodic: [true; 3],
    }
}

#[test]
fn lattice_gives_exact_solid_fraction_on_a_2d_grid_and_solid_rotation_its_vorticity() {
    let a = 0.002;
    let n = 8;
    let l = n as f64 * a;
    let mut s = cubic(n, a);
    let omega = 3.0;
    let c = l / 2.0;
    let sz = 0.02;
    for i in 0..s.len() {
        let p = s.position[i];
        // Rigid rotation in the grid plane plus a +-sz spread along the integrated axis
        // (zero mean in every column).
        let dz = if ((p[2] / a) as i64) % 2 == 0 {
            sz
        } else {
            -sz
        };
        s.velocity[i] = [-omega * (p[1] - c), omega * (p[0] - c), dz];
    }
    // Cells of 2a x a, offset from the lattice: every cell covers whole lattice periods, so
    // phi = pi/6 exactly (the columns are exact to quadrature precision).
    let spec = Field2dSpec {
        axes: [Axis::X, Axis::Y],
        range: [[0.3 * a, 6.3 * a], [1.1 * a, 7.1 * a]],
        cells: [3, 6],
        kernel: Kernel::Exact,
        small_species: vec![],
        walls_in_solid_fraction: false,
    };
    let f = field2d(&s, &spec).unwrap();
    for (k, phi) in f.solid_fraction.iter().enumerate() {
        assert!((phi - PI / 6.0).abs() < 1e-10, "cell {k}: {phi}");
    }
    // Whole periodic box, Gaussian: volume conserved; vorticity of the rigid rotation 2 omega.
    let spec = Field2dSpec {
        range: [[0.0, l], [0.0, l]],
        cells: [8, 8],
        kernel: Kernel::Gaussian { width: a },
        ..spec
    };
    let f = field2d(&s, &spec).unwrap();
    let total: f64 =
        f.solid_fraction.iter().sum::<f64>() * f.cell_size[0] * f.cell_size[1] * f.depth;
    let vol = s.len() as f64 * PI / 6.0 * a * a * a;
    assert!((total - vol).abs() < 1e-12 * vol);
    // Interior cells only (the velocity jumps across the periodic seam).
    let spec = Field2dSpec {
        range: [[2.0 * a, 6.0 * a], [2.0 * a, 6.0 * a]],
        cells: [4, 4],
        kernel: Kernel::Exact,
        ..spec
    };
    let f = field2d(&s, &spec).unwrap();
    let (dvy_dx, dvx_dy) = (f.gradient(Axis::Y, 0), f.gradient(Axis::X, 1));
    for (k, w) in f.vorticity().iter().enumerate() {
        assert!((w - 2.0 * omega).abs() < 1e-9, "cell {k}: {w}");
        assert!((dvy_dx[k] - omega).abs() < 1e-9 && (dvx_dy[k] + omega).abs() < 1e-9);
        // The rotation is linear, so the bilinear local mean removes it: T = (0, 0, sz^2).
        let t = f.temperature[k];
        assert!(t[0] < 1e-18 && t[1] < 1e-18, "cell {k}: {t:?}");
        assert!((t[2] - sz * sz).abs() < 1e-12 * sz * sz, "cell {k}: {t:?}");
    }
    assert!(f.concentration().iter().all(|c| c.abs() < 1e-15));
    // Averaging two copies with vz shifted by +-dv adds dv^2 to T_zz (law of total variance).
    let dv = 0.01;
    let mut s1 = s.clone();
    let mut s2 = s.clone();
    for i in 0..s.len() {
        s1.velocity[i][2] += dv;
        s2.velocity[i][2] -= dv;
    }
    let m = Field2d::mean(&[field2d(&s1, &spec).unwrap(), field2d(&s2, &spec).unwrap()]).unwrap();
    for k in 0..m.mass.len() {
        assert!(
            (m.temperature[k][2] - (sz * sz + dv * dv)).abs() < 1e-12,
            "{:?}",
            m.temperature[k]
        );
        assert!((m.species_fraction[0][k] - PI / 6.0).abs() < 1e-10);
    }
}

/// A table with one phase: flowing layer `y > y0` sheared at `gd`, rest at rest.
fn band_table(period: f64, y0: f64, gd: f64, half: f64, cells: usize) -> VorticityTable {
    let h = 2.0 * half / cells as f64;
    let centres: Vec<f64> = (0..cells).map(|i| -half + (i as f64 + 0.5) * h).collect();
    let mut velocity = Vec::new();
    for _x in &centres {
        for &y in &centres {
            velocity.push(if y > y0 {
                [gd * (y - y0), 0.0, 0.0]
            } else {
                [0.0; 3]
            });
        }
    }
    let nc = cells * cells;
    let f = Field2d {
        time: 0.0,
        axes: [Axis::X, Axis::Y],
        centres: [centres.clone(), centres],
        cell_size: [h, h],
        periodic: [false, false],
        depth: 1.0,
        solid_fraction: vec![0.5; nc],
        wall_fraction: vec![0.0; nc],
        flow_fraction: vec![0.5; nc],
        small_fraction: vec![0.0; nc],
        species_fraction: vec![vec![0.5; nc]],
        mass: vec![1.0; nc],
        velocity,
        temperature: vec![[0.0; 3]; nc],
    };
    VorticityTable::from_fields(period, vec![f]).unwrap()
}

#[test]
fn particles_on_circular_orbits_pass_the_band_once_per_rotation() {
    let period = 2.0;
    let table = band_table(period, 0.5, 10.0, 1.2, 48);
    // |omega| = 10 in the band, 0 below: cut-off 0.3 as in the source.
    assert!(table.vorticity_at(0.0, 0.0, 0.9).abs() > 9.0);
    assert!(table.vorticity_at(0.0, 0.0, -0.5).abs() < 1e-12);
    // Three particles on circles of radius 1.0 and 0.8 (reach the band) and 0.3 (never),
    // 4 rotations sampled 100 times per rotation.
    let radii = [1.0, 0.8, 0.3];
    let snaps: Vec<Snapshot> = (0..=400)
        .map(|k| {
            let t = k as f64 * period / 100.0;
            let th = 2.0 * PI * t / period + 0.1;
            Snapshot {
                time: t,
                id: vec![1, 2, 3],
                position: radii
                    .iter()
                    .map(|r| [r * th.cos(), r * th.sin(), 0.0])
                    .collect(),
                velocity: vec![[0.0; 3]; 3],
                angular_velocity: vec![[0.0; 3]; 3],
                radius: vec![0.01; 3],
                species: vec![0; 3],
                is_wall: vec![false; 3],
                box_lo: [-1.2, -1.2, -0.5],
                box_hi: [1.2, 1.2, 0.5],
                periodic: [false; 3],
            }
        })
        .collect();
    let lp = count_layer_passes(&snaps, &table, 0.3).unwrap();
    assert_eq!(lp.ids, vec![1, 2, 3]);
    assert!((lp.rotations - 4.0).abs() < 1e-12);
    // Start angle 0.1 rad: below the band for r = 1, 0.8, so four entries each.
    assert_eq!(lp.passes, vec![4, 4, 0]);
    let per = lp.per_rotation();
    assert_eq!(per, vec![1.0, 1.0, 0.0]);
    let (centres, prob) = lp.distribution(0.5).unwrap();
    assert_eq!(centres.len(), 3);
    assert!((prob[0] - 1.0 / 3.0).abs() < 1e-15 && (prob[2] - 2.0 / 3.0).abs() < 1e-15);
    assert!(count_layer_passes(&snaps[..1], &table, 0.3).is_err());
}

#[test]
fn table_built_from_snapshots_uses_the_nearest_phase() {
    let a = 0.002;
    let mut s0 = cubic(4, a);
    let mut s1 = s0.clone();
    for v in s0.velocity.iter_mut() {
        *v = [1.0, 0.0, 0.0];
    }
    for v in s1.velocity.iter_mut() {
        *v = [2.0, 0.0, 0.0];
    }
    s0.time = 10.0; // phase 0 of period 1
    s1.time = 10.52; // nearest of 2 phases: phase 1
    let l = 4.0 * a;
    let spec = Field2dSpec {
        axes: [Axis::X, Axis::Z],
        range: [[0.0, l], [0.0, l]],
        cells: [2, 2],
        kernel: Kernel::Exact,
        small_species: vec![],
        walls_in_solid_fraction: false,
    };
    let t = VorticityTable::build(&[s0.clone(), s1], &spec, 1.0, 2).unwrap();
    assert!((t.fields[0].velocity[0][0] - 1.0).abs() < 1e-12);
    assert!((t.fields[1].velocity[0][0] - 2.0).abs() < 1e-12);
    assert!(VorticityTable::build(&[s0], &spec, 1.0, 2).is_err());
}
