//! Building the ratchet in the DEM engine.
//!
//! Frame: `x` along the device, `y` across it, `z` up; gravity `(0, 0, -g)`.
//!
//! - The base is a sawtooth of wall spheres (diameter `d_w = base.sphere_diameter d`) whose
//!   centres lie on the profile `z_b(x)`: over each tooth of length `w`, with `u = x mod w`,
//!   `z_b = h u / (a w)` for `u < a w` (the long, gentle side, rising towards `+x`) and
//!   `z_b = h (w - u) / ((1 - a) w)` after it (the short, steep side). Spheres sit `d_w / 2`
//!   apart along each side (overlapping, so nothing falls through) and `d_w / 2` apart across.
//!   A flat base (`h = 0`) is the same layer on a straight line. The positive direction, as
//!   in the source's Fig. 66, is the one in which a particle meets the gentle sides.
//! - Every wall sphere, and the side and end walls where the case has them, follows the
//!   prescribed motion `z_0 + A sin(2 pi f t)` ([`dem::Motion::Sinusoidal`]); the lid at the
//!   top of the box is fixed.
//! - The free spheres are placed without overlap by random sequential addition (largest
//!   first, the chute's placement grid) in a slab over `initial.region` just above the
//!   highest point the teeth reach, at solid fraction `initial.packing`; they fall onto the
//!   vibrating base from `t = 0` (the start-up is left out of the fits by
//!   `analysis.transient`). Stable ids `0..N` are the free spheres in placement order.
//! - Time step: [`RatchetCase::dt`], a whole fraction of the period no longer than the
//!   Rayleigh fraction of the free spheres' Rayleigh time.

use super::case::{Bounds, RatchetCase};
use crate::systems::chute::build::PlacementGrid;
use dem::{DemError, Motion, Plane, SimBox, Sphere, System, SystemBuilder};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Why the ratchet could not be built.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SetupError {
    /// Random sequential placement could not place all spheres.
    #[error(
        "random placement placed only {placed} of {wanted} spheres after {attempts} attempts \
         (allowed: lower `initial.packing` or widen `initial.region`)"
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

/// Height of the base profile's centre line at `x` [m] (periodic in `w`).
pub fn profile(case: &RatchetCase, x: f64) -> f64 {
    let (w, h, a) = (case.tooth_length, case.tooth_height, case.asymmetry);
    let u = x.rem_euclid(w);
    if u < a * w {
        h * u / (a * w)
    } else {
        h * (w - u) / ((1.0 - a) * w)
    }
}

/// Centres of the base's wall spheres (before the motion).
pub fn base_spheres(case: &RatchetCase) -> Vec<[f64; 3]> {
    let step = 0.5 * case.sphere_diameter;
    let (w, h, a) = (case.tooth_length, case.tooth_height, case.asymmetry);
    // the vertices of one tooth's profile, and the spheres along each side
    let sides: Vec<([f64; 2], [f64; 2])> = if h == 0.0 {
        vec![([0.0, 0.0], [w, 0.0])]
    } else {
        vec![([0.0, 0.0], [a * w, h]), ([a * w, h], [w, 0.0])]
    };
    let mut line = Vec::new();
    for k in 0..case.teeth {
        let x0 = k as f64 * w;
        for (p, q) in &sides {
            let len = ((q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2)).sqrt();
            let n = (len / step).ceil().max(1.0) as usize;
            for i in 0..n {
                let t = i as f64 / n as f64;
                line.push([x0 + p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])]);
            }
        }
    }
    if case.ends == Bounds::Walls {
        line.push([case.length, 0.0]);
    }
    let ny = (case.width / step).ceil().max(1.0) as usize;
    let dy = case.width / ny as f64;
    let mut out = Vec::with_capacity(line.len() * ny);
    for j in 0..ny {
        for xz in &line {
            out.push([xz[0], (j as f64 + 0.5) * dy, xz[1]]);
        }
    }
    out
}

/// The prescribed motion of the base and walls.
pub fn motion(case: &RatchetCase) -> Motion {
    Motion::Sinusoidal {
        direction: Vector3::z(),
        amplitude: case.amplitude,
        frequency: case.frequency,
        phase: 0.0,
    }
}

/// Places the free spheres; returns `(position, species)` in placement order.
pub fn place(case: &RatchetCase, seed: u64) -> Result<Vec<([f64; 3], u32)>, SetupError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let [x_lo, x_hi] = case.region;
    let z_lo = case.tooth_height + case.amplitude + 0.5 * case.sphere_diameter + 0.05 * case.d;
    // above the meshes too (none: unchanged)
    let z_lo = z_lo.max(super::mesh::mesh_top(case) + 0.05 * case.d);
    let slab = case.solid_volume() / (case.packing * (x_hi - x_lo) * case.width);
    let z_hi = z_lo + slab + case.d;
    let mut grid = PlacementGrid::new(case.length, case.width, z_lo, z_hi, case.d);
    let mut order: Vec<usize> = (0..case.species.len()).collect();
    order.sort_by(|&a, &b| {
        case.species[b]
            .diameter
            .total_cmp(&case.species[a].diameter)
    });
    let wanted = case.particle_count();
    let max_attempts = 5000 * wanted as u64 + 100_000;
    let mut attempts = 0u64;
    let mut out = Vec::with_capacity(wanted);
    for &s in &order {
        let r = 0.5 * case.species[s].diameter;
        let (xa, xb) = match case.ends {
            Bounds::Periodic if x_hi - x_lo >= case.length => (0.0, case.length),
            _ => (x_lo + r, x_hi - r),
        };
        let (ya, yb) = match case.sides {
            Bounds::Periodic => (0.0, case.width),
            Bounds::Walls => (r, case.width - r),
        };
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
                (xa + rng.random::<f64>() * (xb - xa)).rem_euclid(case.length),
                ya + rng.random::<f64>() * (yb - ya),
                z_lo + r + rng.random::<f64>() * (z_hi - z_lo - 2.0 * r),
            ];
            if grid.free(p, r) {
                grid.insert(p, r);
                out.push((p, s as u32));
                placed += 1;
            }
        }
    }
    Ok(out)
}

/// Builds realisation `realisation` (seed `seed + realisation`) at `t = 0`; returns the
/// system and the number of wall spheres.
pub fn build(case: &RatchetCase, realisation: usize) -> Result<(System, usize), SetupError> {
    let placed = place(case, case.seed + realisation as u64)?;
    let lo_z = -case.amplitude - case.sphere_diameter;
    let sbox = SimBox::new(
        [0.0, 0.0, lo_z],
        [case.length, case.width, case.height],
        [
            case.ends == Bounds::Periodic,
            case.sides == Bounds::Periodic,
            false,
        ],
    );
    let mut b = SystemBuilder::new(sbox);
    let mut ids = Vec::new();
    for m in &case.materials {
        ids.push(b.material(m.material)?);
    }
    b.contact_law(case.contact)
        .gravity([0.0, 0.0, -case.gravity])
        .time_step(case.dt())
        // the wall spheres are infinitely heavy: their own Rayleigh time does not limit
        // the step, which `RatchetCase::dt` keeps within the free spheres' limit
        .force_time_step(true);
    let wall = ids[case.base_material];
    let m = motion(case);
    let moving = |point: [f64; 3], normal: [f64; 3]| Plane {
        point: Vector3::from(point),
        normal: Vector3::from(normal),
        material: wall,
        motion: m,
    };
    b.add_plane(Plane::fixed(
        [0.0, 0.0, case.height],
        [0.0, 0.0, -1.0],
        wall,
    ));
    if case.ends == Bounds::Walls {
        b.add_plane(moving([0.0; 3], [1.0, 0.0, 0.0]));
        b.add_plane(moving([case.length, 0.0, 0.0], [-1.0, 0.0, 0.0]));
    }
    if case.sides == Bounds::Walls {
        b.add_plane(moving([0.0; 3], [0.0, 1.0, 0.0]));
        b.add_plane(moving([0.0, case.width, 0.0], [0.0, -1.0, 0.0]));
    }
    for &(p, s) in &placed {
        let sp = &case.species[s as usize];
        b.add_sphere(Sphere::new(p, 0.5 * sp.diameter, ids[sp.material]).with_species(s));
    }
    super::mesh::add_meshes(case, &mut b, &ids)?;
    let mid = b.add_motion(m);
    let base = if case.base_spheres {
        base_spheres(case)
    } else {
        Vec::new()
    };
    let ws = case.species.len() as u32;
    for p in &base {
        b.add_wall_sphere(
            Sphere::new(*p, 0.5 * case.sphere_diameter, wall).with_species(ws),
            mid,
        );
    }
    Ok((b.build()?, base.len()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::systems::ratchet::case::{RATCHET_TOML, parse};
    use std::path::Path;

    #[test]
    fn profile_is_the_sawtooth() {
        let c = parse(RATCHET_TOML, Path::new("r.toml")).unwrap();
        let (w, h, a) = (c.tooth_length, c.tooth_height, c.asymmetry);
        assert_eq!(profile(&c, 0.0), 0.0);
        assert!((profile(&c, a * w * (1.0 - 1e-12)) - h).abs() < 1e-9 * h);
        assert!((profile(&c, 0.5 * a * w) - 0.5 * h).abs() < 1e-12);
        assert!((profile(&c, w * (1.0 - 0.5 * (1.0 - a))) - 0.5 * h).abs() < 1e-9);
        assert!((profile(&c, 3.0 * w + 0.25 * a * w) - 0.25 * h).abs() < 1e-9);
        // every base sphere on the profile, spacing within half a sphere diameter
        let s = base_spheres(&c);
        for p in &s {
            assert!((p[2] - profile(&c, p[0])).abs() < 1e-9 * c.d, "{p:?}");
        }
        let row: Vec<&[f64; 3]> = s.iter().filter(|p| p[1] == s[0][1]).collect();
        for k in 1..row.len() {
            let d =
                ((row[k][0] - row[k - 1][0]).powi(2) + (row[k][2] - row[k - 1][2]).powi(2)).sqrt();
            assert!(d <= 0.5 * c.sphere_diameter * (1.0 + 1e-9), "gap {d}");
        }
    }

    #[test]
    fn end_and_side_walls_keep_the_mixture_in_its_region() {
        let text = RATCHET_TOML
            .replace("teeth = 20", "teeth = 10")
            .replace("layers = 10.0", "layers = 2.0")
            .replace("ends = \"periodic\"", "ends = \"walls\"")
            .replace("sides = \"periodic\"", "sides = \"walls\"")
            .replace("[run]", "[initial]\nregion = [20.0, 28.0]\n\n[run]");
        let c = parse(&text, Path::new("r.toml")).unwrap();
        assert_eq!((c.ends, c.sides), (Bounds::Walls, Bounds::Walls));
        let (sys, walls) = build(&c, 0).unwrap();
        assert_eq!(walls, base_spheres(&c).len());
        // two end walls and two side walls vibrate with the base; the lid is fixed
        assert_eq!(sys.planes().len(), 5);
        assert_eq!(
            sys.planes()
                .iter()
                .filter(|p| p.motion == motion(&c))
                .count(),
            4
        );
        let p = sys.particles();
        let mut free = 0;
        for k in 0..p.len() {
            if !p.is_wall(k) {
                free += 1;
                let (x, y, r) = (p.position[k].x, p.position[k].y, p.radius[k]);
                assert!(
                    x - r >= 20.0 * c.d - 1e-12 && x + r <= 28.0 * c.d + 1e-12,
                    "x {x}"
                );
                assert!(y - r >= -1e-12 && y + r <= c.width + 1e-12, "y {y}");
            }
        }
        assert_eq!(free, c.particle_count());
        // the base closes at the far end wall
        assert!(base_spheres(&c).iter().any(|q| q[0] == c.length));
    }
}
