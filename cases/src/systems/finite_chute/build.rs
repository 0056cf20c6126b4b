//! The finite chute in the DEM engine.
//!
//! Coordinates: x horizontal downstream, y across the flow (periodic, or between two side
//! planes), z up; the chute hinge (upper end of the chute) at the origin. Made of wall
//! spheres of `chute.wall_diameter` on square lattices of that pitch (Fig. 27 of the source
//! builds chute, bins and walls from 4 mm spheres):
//!
//! - the chute: centres on the line `z = -x tan(theta)` from the hinge to the exit;
//! - the hopper: an upstream wall at `x = hopper.offset` from the chute up to the hopper
//!   top, a downstream wall at `x = offset + width` from `hopper.bottom` up;
//! - the gate: a horizontal lattice at `gate.height` spanning the hopper, removed when it
//!   opens ([`Geometry::gate`] holds its ids);
//! - the tray: `bins + 1` dividers `bin_height` high on the floor plane `z = -tray.level`;
//! - planes: the floor, the two ends of the box, a lid above the hopper (and the side walls).
//!
//! The charge is placed without overlap, largest spheres first, uniformly in a slab on the
//! closed gate whose height gives the solid fraction `hopper.packing` (a deterministic
//! function of the seed, ChaCha8); it settles on the gate until the gate opens.

use super::case::FiniteChuteCase;
use dem::{DemError, Plane, SimBox, Sphere, System, SystemBuilder};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Why the finite chute could not be built.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SetupError {
    /// Random sequential placement could not place the charge.
    #[error(
        "random placement placed only {placed} of {wanted} spheres in the hopper after \
         {attempts} attempts (allowed: lower `hopper.packing` or a taller `hopper.height`)"
    )]
    Placement {
        /// Spheres placed.
        placed: usize,
        /// Spheres wanted.
        wanted: usize,
        /// Attempts made.
        attempts: u64,
    },
    /// The engine refused the set-up.
    #[error("DEM engine: {0}")]
    Dem(#[from] DemError),
}

/// Where things are, from the case (kept in the recorder).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Geometry {
    /// Stable ids of the gate's wall spheres.
    pub gate: Vec<u64>,
    /// Number of flowing spheres (stable ids `0..flowing`).
    pub flowing: usize,
    /// Number of wall spheres.
    pub walls: usize,
    /// Box along x `[lo, hi]` [m].
    pub x_range: [f64; 2],
}

/// Species tag of the wall spheres (after the flowing species).
pub fn wall_species(case: &FiniteChuteCase) -> u32 {
    case.species.len() as u32
}

/// Lattice positions across the width (y), pitch about `d`.
fn across(case: &FiniteChuteCase) -> Vec<f64> {
    let d = case.wall_diameter;
    if case.side_walls {
        let n = ((case.width / d).floor() as usize).max(1);
        (0..n)
            .map(|k| (k as f64 + 0.5) * case.width / n as f64)
            .collect()
    } else {
        let n = ((case.width / d).round() as usize).max(1);
        (0..n).map(|k| k as f64 * case.width / n as f64).collect()
    }
}

/// Points `from + s * dir` for `s` in `[0, len]` at pitch `d` (both ends included).
fn along(from: [f64; 2], dir: [f64; 2], len: f64, d: f64) -> Vec<[f64; 2]> {
    let n = ((len / d).round() as usize).max(1);
    (0..=n)
        .map(|k| {
            let s = len * k as f64 / n as f64;
            [from[0] + s * dir[0], from[1] + s * dir[1]]
        })
        .collect()
}

/// The wall spheres' (x, z) lines: chute, hopper walls, dividers; and the gate's.
fn wall_lines(case: &FiniteChuteCase) -> (Vec<[f64; 2]>, Vec<[f64; 2]>) {
    let d = case.wall_diameter;
    let th = case.angle();
    let mut walls = along([0.0, 0.0], [th.cos(), -th.sin()], case.length, d);
    let top = case.hopper_bottom + case.hopper_height;
    let x0 = case.hopper_offset;
    let z0 = -x0 * th.tan();
    // upstream wall from just above the chute surface
    walls.extend(along([x0, z0 + d], [0.0, 1.0], top - z0 - d, d));
    let x1 = x0 + case.hopper_width;
    walls.extend(along(
        [x1, case.hopper_bottom],
        [0.0, 1.0],
        case.hopper_height,
        d,
    ));
    let wb = case.tray_width / case.bins as f64;
    let floor = -case.tray_level;
    for k in 0..=case.bins {
        let x = case.tray_start + k as f64 * wb;
        walls.extend(along(
            [x, floor + 0.5 * d],
            [0.0, 1.0],
            case.bin_height - 0.5 * d,
            d,
        ));
    }
    let gate = along(
        [x0 + d, case.gate_height],
        [1.0, 0.0],
        case.hopper_width - 2.0 * d,
        d,
    );
    (walls, gate)
}

/// Box corners of the case.
pub fn box_bounds(case: &FiniteChuteCase) -> ([f64; 3], [f64; 3]) {
    let d = case.wall_diameter;
    let (x_exit, _) = case.exit();
    let x_lo = case.hopper_offset.min(case.tray_start).min(0.0) - 2.0 * d - case.d_max();
    let x_hi = (case.tray_start + case.tray_width).max(x_exit + 0.05) + 2.0 * d;
    let z_lo = -case.tray_level - 2.0 * d;
    let z_hi = case.hopper_bottom + case.hopper_height + 0.1;
    ([x_lo, 0.0, z_lo], [x_hi, case.width, z_hi])
}

/// Number of wall spheres of a case (for the size estimate).
pub fn wall_count(case: &FiniteChuteCase) -> usize {
    let (w, g) = wall_lines(case);
    (w.len() + g.len()) * across(case).len()
}

/// Places the charge on the closed gate; returns `(position, species)`.
pub fn place_charge(
    case: &FiniteChuteCase,
    rng: &mut ChaCha8Rng,
) -> Result<Vec<([f64; 3], u32)>, SetupError> {
    let d_max = case.d_max();
    let rw = 0.5 * case.wall_diameter;
    let x_lo = case.hopper_offset + rw;
    let x_hi = case.hopper_offset + case.hopper_width - rw;
    let z_lo = case.gate_height + rw;
    let z_hi = z_lo + case.fill_height();
    let periodic = !case.side_walls;
    let w = case.width;
    let cell = d_max;
    let n = [
        (((x_hi - x_lo) / cell).ceil() as usize).max(1),
        ((w / cell).floor() as usize).max(1),
        (((z_hi - z_lo) / cell).ceil() as usize).max(1),
    ];
    let cy = w / n[1] as f64;
    let mut cells: Vec<Vec<usize>> = vec![Vec::new(); n[0] * n[1] * n[2]];
    let mut pos: Vec<([f64; 3], f64)> = Vec::new();
    let idx = |p: [f64; 3]| -> [i64; 3] {
        [
            (((p[0] - x_lo) / cell) as i64).clamp(0, n[0] as i64 - 1),
            ((p[1] / cy) as i64).clamp(0, n[1] as i64 - 1),
            (((p[2] - z_lo) / cell) as i64).clamp(0, n[2] as i64 - 1),
        ]
    };
    let mut order: Vec<usize> = (0..case.species.len()).collect();
    order.sort_by(|&a, &b| {
        case.species[b]
            .diameter
            .total_cmp(&case.species[a].diameter)
    });
    let wanted = case.flowing_count();
    let mut out = Vec::with_capacity(wanted);
    let max_attempts = 5000 * wanted as u64 + 100_000;
    let mut attempts = 0u64;
    for &s in &order {
        let r = 0.5 * case.species[s].diameter;
        let (ylo, yhi) = if periodic { (0.0, w) } else { (r, w - r) };
        let mut placed = 0;
        while placed < case.species[s].count {
            attempts += 1;
            if attempts > max_attempts {
                return Err(SetupError::Placement {
                    placed: out.len(),
                    wanted,
                    attempts,
                });
            }
            let p = [
                x_lo + r + rng.random::<f64>() * (x_hi - x_lo - 2.0 * r),
                ylo + rng.random::<f64>() * (yhi - ylo),
                z_lo + r + rng.random::<f64>() * (z_hi - z_lo - 2.0 * r),
            ];
            let c = idx(p);
            let mut free = true;
            'scan: for dx in -1..=1i64 {
                for dy in -1..=1i64 {
                    for dz in -1..=1i64 {
                        let (x, z) = (c[0] + dx, c[2] + dz);
                        if x < 0 || z < 0 || x >= n[0] as i64 || z >= n[2] as i64 {
                            continue;
                        }
                        let mut y = c[1] + dy;
                        if periodic {
                            y = y.rem_euclid(n[1] as i64);
                        } else if y < 0 || y >= n[1] as i64 {
                            continue;
                        }
                        let k = (x as usize * n[1] + y as usize) * n[2] + z as usize;
                        for &q in &cells[k] {
                            let (o, ro) = pos[q];
                            let mut ddy = p[1] - o[1];
                            if periodic {
                                ddy -= w * (ddy / w).round();
                            }
                            let d2 = (p[0] - o[0]).powi(2) + ddy * ddy + (p[2] - o[2]).powi(2);
                            if d2 < (r + ro) * (r + ro) {
                                free = false;
                                break 'scan;
                            }
                        }
                    }
                }
            }
            if free {
                let k = (c[0] as usize * n[1] + c[1] as usize) * n[2] + c[2] as usize;
                cells[k].push(pos.len());
                pos.push((p, r));
                out.push((p, s as u32));
                placed += 1;
            }
        }
    }
    Ok(out)
}

/// Builds replica `replica` at `t = 0`: the charge on the closed gate.
pub fn build(case: &FiniteChuteCase, replica: usize) -> Result<(System, Geometry), SetupError> {
    let mut rng = ChaCha8Rng::seed_from_u64(case.seed + replica as u64);
    let charge = place_charge(case, &mut rng)?;
    let (lo, hi) = box_bounds(case);
    let sbox = SimBox::new(lo, hi, [false, !case.side_walls, false]);
    let mut b = SystemBuilder::new(sbox);
    let mut ids = Vec::new();
    for m in &case.materials {
        ids.push(b.material(m.material)?);
    }
    b.contact_law(case.contact)
        .gravity([0.0, 0.0, -9.81])
        .rayleigh_fraction(case.rayleigh_fraction);
    if let Some(dt) = case.time_step {
        b.time_step(dt);
    }
    let wm = ids[case.wall_material];
    let floor = -case.tray_level;
    b.add_plane(Plane::fixed([0.0, 0.0, floor], [0.0, 0.0, 1.0], wm));
    b.add_plane(Plane::fixed(
        [lo[0] + case.wall_diameter, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        wm,
    ));
    b.add_plane(Plane::fixed(
        [hi[0] - case.wall_diameter, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        wm,
    ));
    b.add_plane(Plane::fixed([0.0, 0.0, hi[2] - 0.05], [0.0, 0.0, -1.0], wm));
    if case.side_walls {
        b.add_plane(Plane::fixed([0.0, 0.0, 0.0], [0.0, 1.0, 0.0], wm));
        b.add_plane(Plane::fixed([0.0, case.width, 0.0], [0.0, -1.0, 0.0], wm));
    }
    // flowing spheres first: stable ids 0..N
    for &(p, s) in &charge {
        let sp = &case.species[s as usize];
        b.add_sphere(Sphere::new(p, 0.5 * sp.diameter, ids[sp.material]).with_species(s));
    }
    let ys = across(case);
    let (walls, gate_line) = wall_lines(case);
    let rw = 0.5 * case.wall_diameter;
    let tag = wall_species(case);
    let mut n_walls = 0;
    for xz in &walls {
        for &y in &ys {
            b.add_wall_sphere(Sphere::new([xz[0], y, xz[1]], rw, wm).with_species(tag), 0);
            n_walls += 1;
        }
    }
    let mut gate = Vec::new();
    for xz in &gate_line {
        for &y in &ys {
            gate.push(
                b.add_wall_sphere(Sphere::new([xz[0], y, xz[1]], rw, wm).with_species(tag), 0),
            );
            n_walls += 1;
        }
    }
    let sys = b.build()?;
    Ok((
        sys,
        Geometry {
            gate,
            flowing: charge.len(),
            walls: n_walls,
            x_range: [lo[0], hi[0]],
        },
    ))
}
