//! Building the periodic chute in the DEM engine.
//!
//! Geometry (x streamwise, y spanwise, z normal to the base; x and y periodic):
//!
//! - a flat floor plane at `z = 0` under a rough base of fixed spheres of diameter `d_b`,
//!   centres at `z = d_b / 2`, placed by random sequential addition (periodic in x and y) up
//!   to the area coverage `N_b pi d_b^2 / (4 L W)`; the top of the base, `z_0 = d_b`, is the
//!   origin `y = 0` of the depth profiles;
//! - a lid plane at the top of the box (far above the bed, it only keeps saltating spheres in);
//! - the flowing spheres placed without overlap by random sequential addition, largest
//!   first, uniformly in a slab above the base whose height gives the solid fraction
//!   `initial.packing`; species are thus spatially uncorrelated (well mixed), and the
//!   placement is a deterministic function of the seed (ChaCha8 stream);
//! - settling for `initial.settle_time` under gravity normal to the base, then the system is
//!   rebuilt from the settled positions with gravity tilted to the chute angle,
//!   `g = g (sin theta, 0, -cos theta)`; `t = 0` of the flow is that moment.

use super::case::ChuteCase;
use dem::{DemError, Material, Plane, SimBox, Sphere, System, SystemBuilder};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Species index given to the base spheres (after the flowing species).
pub fn base_species(case: &ChuteCase) -> u32 {
    case.species.len() as u32
}

/// Why the chute could not be built.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SetupError {
    /// Random sequential placement could not place all spheres.
    #[error(
        "random placement placed only {placed} of {wanted} {what} spheres after {attempts} attempts \
         (allowed: lower `{field}`)"
    )]
    Placement {
        /// Base or flowing.
        what: &'static str,
        /// Spheres placed.
        placed: usize,
        /// Spheres wanted.
        wanted: usize,
        /// Attempts made.
        attempts: u64,
        /// The case-file field to change.
        field: &'static str,
    },
    /// The engine refused the set-up or failed while settling.
    #[error("DEM engine: {0}")]
    Dem(#[from] DemError),
    /// The data file of `initial.from_data` cannot be read or does not fit the case.
    #[error("initial.from_data: {0}")]
    FromData(String),
}

/// The geometry derived from a case: where the base and the placement slab are.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Geometry {
    /// Top of the rough base, origin of the profiles [m].
    pub z0: f64,
    /// Bottom of the placement slab [m].
    pub z_place_lo: f64,
    /// Top of the placement slab [m].
    pub z_place_hi: f64,
    /// Height of the box [m].
    pub box_height: f64,
    /// Number of base spheres.
    pub base_count: usize,
}

/// Gravity vector of the tilted chute [m/s^2].
pub fn tilted_gravity(case: &ChuteCase) -> [f64; 3] {
    let th = case.angle_deg.to_radians();
    [case.gravity * th.sin(), 0.0, -case.gravity * th.cos()]
}

fn materials(case: &ChuteCase) -> Vec<Material> {
    case.materials.iter().map(|m| m.material).collect()
}

/// Periodic minimum-image distance squared in x and y.
fn dist2(a: [f64; 3], b: [f64; 3], lx: f64, ly: f64) -> f64 {
    let mut dx = a[0] - b[0];
    let mut dy = a[1] - b[1];
    dx -= lx * (dx / lx).round();
    dy -= ly * (dy / ly).round();
    let dz = a[2] - b[2];
    dx * dx + dy * dy + dz * dz
}

/// A uniform cell grid for overlap checks during placement (periodic in x and y; the
/// ratchet's placement uses it too).
pub(crate) struct PlacementGrid {
    cell: f64,
    n: [usize; 3],
    z_lo: f64,
    lx: f64,
    ly: f64,
    cells: Vec<Vec<usize>>,
    pos: Vec<[f64; 3]>,
    rad: Vec<f64>,
}

impl PlacementGrid {
    pub(crate) fn new(lx: f64, ly: f64, z_lo: f64, z_hi: f64, cell: f64) -> Self {
        let n = [
            ((lx / cell).floor() as usize).max(1),
            ((ly / cell).floor() as usize).max(1),
            (((z_hi - z_lo) / cell).ceil() as usize).max(1),
        ];
        PlacementGrid {
            cell,
            n,
            z_lo,
            lx,
            ly,
            cells: vec![Vec::new(); n[0] * n[1] * n[2]],
            pos: Vec::new(),
            rad: Vec::new(),
        }
    }

    fn index(&self, p: [f64; 3]) -> [i64; 3] {
        let cx = self.lx / self.n[0] as f64;
        let cy = self.ly / self.n[1] as f64;
        [
            ((p[0] / cx).floor() as i64).clamp(0, self.n[0] as i64 - 1),
            ((p[1] / cy).floor() as i64).clamp(0, self.n[1] as i64 - 1),
            (((p[2] - self.z_lo) / self.cell).floor() as i64).clamp(0, self.n[2] as i64 - 1),
        ]
    }

    /// Neighbouring cell indices along a periodic axis of `n` cells around `c` (each once).
    fn around(c: i64, n: usize) -> Vec<usize> {
        if n < 3 {
            (0..n).collect()
        } else {
            (-1..=1)
                .map(|d| (c + d).rem_euclid(n as i64) as usize)
                .collect()
        }
    }

    pub(crate) fn free(&self, p: [f64; 3], r: f64) -> bool {
        let c = self.index(p);
        for x in Self::around(c[0], self.n[0]) {
            for y in Self::around(c[1], self.n[1]) {
                for z in (c[2] - 1).max(0)..=(c[2] + 1).min(self.n[2] as i64 - 1) {
                    let k = (x * self.n[1] + y) * self.n[2] + z as usize;
                    for &q in &self.cells[k] {
                        let s = r + self.rad[q];
                        if dist2(p, self.pos[q], self.lx, self.ly) < s * s {
                            return false;
                        }
                    }
                }
            }
        }
        true
    }

    pub(crate) fn insert(&mut self, p: [f64; 3], r: f64) {
        let c = self.index(p);
        let k = (c[0] as usize * self.n[1] + c[1] as usize) * self.n[2] + c[2] as usize;
        self.cells[k].push(self.pos.len());
        self.pos.push(p);
        self.rad.push(r);
    }
}

/// Places the base spheres (centres at `z = d_b/2`) by random sequential addition.
fn place_base(case: &ChuteCase, rng: &mut ChaCha8Rng) -> Result<Vec<[f64; 3]>, SetupError> {
    let rb = 0.5 * case.base_diameter;
    let area = case.length * case.width;
    let wanted = (case.base_coverage * area / (std::f64::consts::PI * rb * rb)).round() as usize;
    let mut grid = PlacementGrid::new(
        case.length,
        case.width,
        0.0,
        case.base_diameter,
        case.base_diameter,
    );
    let max_attempts = 2000 * wanted as u64 + 10_000;
    let mut attempts = 0u64;
    while grid.pos.len() < wanted {
        attempts += 1;
        if attempts > max_attempts {
            return Err(SetupError::Placement {
                what: "base",
                placed: grid.pos.len(),
                wanted,
                attempts,
                field: "base.coverage",
            });
        }
        let p = [
            rng.random::<f64>() * case.length,
            rng.random::<f64>() * case.width,
            rb,
        ];
        if grid.free(p, rb) {
            grid.insert(p, rb);
        }
    }
    Ok(grid.pos)
}

/// A placement: flowing `(position, species)`, the geometry and the base centres.
pub type Placement = (Vec<([f64; 3], u32)>, Geometry, Vec<[f64; 3]>);

/// Initial state of one flowing sphere: position, velocity, angular velocity, species.
pub(super) type Start = ([f64; 3], [f64; 3], [f64; 3], u32);

/// Places the flowing spheres without overlap, largest species first; returns
/// `(position, species)`, the geometry and the base centres.
pub fn place_flowing(case: &ChuteCase, rng: &mut ChaCha8Rng) -> Result<Placement, SetupError> {
    let base = place_base(case, rng)?;
    let z0 = if base.is_empty() {
        0.0
    } else {
        case.base_diameter
    };
    let d_max = case.species.iter().map(|s| s.diameter).fold(0.0, f64::max);
    let slab = case.solid_volume() / (case.packing * case.length * case.width);
    let z_lo = z0 + 0.5 * d_max;
    let z_hi = z_lo + slab + d_max;
    let box_height = case
        .box_height
        .unwrap_or(3.0 * (z_hi + d_max))
        .max(z_hi + d_max);
    let mut grid = PlacementGrid::new(case.length, case.width, z_lo, z_hi, d_max);
    let mut order: Vec<usize> = (0..case.species.len()).collect();
    order.sort_by(|&a, &b| {
        case.species[b]
            .diameter
            .total_cmp(&case.species[a].diameter)
    });
    let mut out = Vec::with_capacity(case.flowing_count());
    let wanted = case.flowing_count();
    let mut attempts = 0u64;
    let max_attempts = 5000 * wanted as u64 + 100_000;
    for &s in &order {
        let r = 0.5 * case.species[s].diameter;
        let mut placed = 0;
        while placed < case.species[s].count {
            attempts += 1;
            if attempts > max_attempts {
                return Err(SetupError::Placement {
                    what: "flowing",
                    placed: out.len(),
                    wanted,
                    attempts,
                    field: "initial.packing",
                });
            }
            let p = [
                rng.random::<f64>() * case.length,
                rng.random::<f64>() * case.width,
                z_lo + r + rng.random::<f64>() * (z_hi - z_lo - 2.0 * r),
            ];
            if grid.free(p, r) {
                grid.insert(p, r);
                out.push((p, s as u32));
                placed += 1;
            }
        }
    }
    let geo = Geometry {
        z0,
        z_place_lo: z_lo,
        z_place_hi: z_hi,
        box_height,
        base_count: base.len(),
    };
    Ok((out, geo, base))
}

/// A builder for the chute with the given flowing spheres (position, velocity, spin, species),
/// base spheres (centre, diameter) and gravity.
pub(super) fn builder(
    case: &ChuteCase,
    geo: &Geometry,
    base: &[([f64; 3], f64)],
    flowing: &[Start],
    gravity: [f64; 3],
) -> Result<SystemBuilder, SetupError> {
    let sbox = SimBox::new(
        [0.0, 0.0, 0.0],
        [case.length, case.width, geo.box_height],
        [true, true, false],
    );
    let mut b = SystemBuilder::new(sbox);
    let mut ids = Vec::new();
    for m in materials(case) {
        ids.push(b.material(m)?);
    }
    b.contact_law(case.contact)
        .gravity(gravity)
        .rayleigh_fraction(case.rayleigh_fraction);
    if let Some(dt) = case.time_step {
        b.time_step(dt);
    }
    let base_mat = ids[case.base_material];
    b.add_plane(Plane::fixed([0.0; 3], [0.0, 0.0, 1.0], base_mat));
    b.add_plane(Plane::fixed(
        [0.0, 0.0, geo.box_height],
        [0.0, 0.0, -1.0],
        base_mat,
    ));
    // flowing spheres first: stable ids 0..N are the flowing spheres in placement order
    for &(p, v, w, s) in flowing {
        let sp = &case.species[s as usize];
        b.add_sphere(
            Sphere::new(p, 0.5 * sp.diameter, ids[sp.material])
                .with_velocity(v)
                .with_angular_velocity(w)
                .with_species(s),
        );
    }
    let bs = base_species(case);
    for &(p, d) in base {
        b.add_wall_sphere(Sphere::new(p, 0.5 * d, base_mat).with_species(bs), 0);
    }
    Ok(b)
}

/// Builds the chute ready to flow: placement, settling (with `progress` called with the
/// settled fraction), then the tilted system at `t = 0`.
pub fn build_chute(
    case: &ChuteCase,
    mut progress: impl FnMut(f64),
) -> Result<(System, Geometry), SetupError> {
    let mut rng = ChaCha8Rng::seed_from_u64(case.seed);
    let (placed, geo, base) = place_flowing(case, &mut rng)?;
    let base: Vec<([f64; 3], f64)> = base.iter().map(|&p| (p, case.base_diameter)).collect();
    let mut flowing: Vec<Start> = placed
        .iter()
        .map(|&(p, s)| (p, [0.0; 3], [0.0; 3], s))
        .collect();
    if case.settle_time > 0.0 {
        let g = [0.0, 0.0, -case.gravity];
        let mut sys = builder(case, &geo, &base, &flowing, g)?.build()?;
        let steps = (case.settle_time / sys.dt()).ceil() as u64;
        let chunk = (steps / 50).max(1);
        let mut done = 0;
        while done < steps {
            let n = chunk.min(steps - done);
            sys.run(n, &mut [])?;
            done += n;
            progress(done as f64 / steps as f64);
        }
        let snap = sys.snapshot();
        for (k, f) in flowing.iter_mut().enumerate() {
            // stable ids 0..N are the flowing spheres
            *f = (
                snap.position[k],
                snap.velocity[k],
                snap.angular_velocity[k],
                f.3,
            );
        }
    }
    let sys = builder(case, &geo, &base, &flowing, tilted_gravity(case))?.build()?;
    Ok((sys, geo))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chute::{DEMO_TOML, parse_case};
    use std::path::Path;

    #[test]
    fn full_size_case_places_every_sphere() {
        use crate::chute::case::PERIODIC_CHUTE_TOML;
        let case = parse_case(PERIODIC_CHUTE_TOML, Path::new("periodic_chute.toml")).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(case.seed);
        let (placed, geo, base) = place_flowing(&case, &mut rng).unwrap();
        assert_eq!(placed.len(), 4641 + 1455 + 119);
        assert!(!base.is_empty() && geo.box_height > geo.z_place_hi);
        let g = tilted_gravity(&case);
        assert!((g[0].atan2(-g[2]).to_degrees() - 20.0).abs() < 1e-12);
    }

    #[test]
    fn placement_has_no_overlap_and_is_reproducible() {
        let mut case = parse_case(DEMO_TOML, Path::new("demo.toml")).unwrap();
        case.species[0].count = 300;
        case.species[1].count = 40;
        let run = |seed| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            place_flowing(&case, &mut rng).unwrap()
        };
        let (a, geo, base) = run(1);
        let (b, _, _) = run(1);
        assert_eq!(a, b);
        assert_eq!(a.len(), 340);
        let cov = base.len() as f64 * std::f64::consts::PI * 0.25 * case.base_diameter.powi(2)
            / (case.length * case.width);
        assert!((cov - case.base_coverage).abs() < 0.02, "coverage {cov}");
        for i in 0..a.len() {
            let ri = 0.5 * case.species[a[i].1 as usize].diameter;
            assert!(a[i].0[2] - ri >= geo.z0 - 1e-12);
            for j in 0..i {
                let rj = 0.5 * case.species[a[j].1 as usize].diameter;
                let d2 = dist2(a[i].0, a[j].0, case.length, case.width);
                assert!(
                    d2 >= (ri + rj) * (ri + rj) * (1.0 - 1e-12),
                    "overlap {i} {j}"
                );
            }
        }
    }
}
