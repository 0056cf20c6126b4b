//! The drum in the DEM engine: frame, wall particles, baffles and the fill.
//!
//! - Frame: the drum's axis is the z axis through the origin, gravity `(0, -g, 0)`; the drum
//!   turns counter-clockwise about +z at `omega` from t = 0 ([`dem::Motion::Rotation`]), so
//!   the free surface rises on the +x side and the layer flows towards -x.
//! - Drum wall: wall particles of radius `r_w` with centres on the circle `R + r_w` (the
//!   inner surface of the wall at `R`), `1.8 r_w` apart along the circle (bumps of about
//!   `0.56 r_w` between neighbours: a rough wall that drags the bed into solid-body rotation;
//!   a wall of spheres `r_w` apart let a 5 cm drum's bed slip at a fifth of the wall speed)
//!   and `r_w` apart along the axis.
//! - Axial: `walled`, flat end plates ([`dem::Plane`]) at z = 0 and z = depth; by default
//!   they turn with the drum about their own normal (`end_plates = "turning"`, the source's
//!   glass discs, with the material's friction), or `frictionless` fixed plates (the pair
//!   friction of plate and particle is 0; a fixed plate with friction would brake a thin bed:
//!   in a 6.5 mm deep drum it held the bed at a fifth of the wall speed); or `periodic`
//!   along z.
//! - Baffles ([`baffle_points`]): curves in the cross-section at t = 0, in local coordinates
//!   `x` along the baffle (`-L/2..L/2`) and `y` across it, rotated by `angle` and moved to
//!   `offset`: `flat` (`segments` straight pieces with gaps `gap`), `S` `y = A sin(2 pi x /
//!   L)`, `reverse_S` its mirror `-A sin(2 pi x / L)`, `C` `y = A cos(pi x / L) - A/2`, `X` two
//!   flat pieces of length L at +-45 degrees; `wall` baffles are `count` radial pieces of
//!   length L from the wall inwards, equally spaced from `angle`. Each curve is sampled every
//!   `r_b` of arc length and every sample is a column of wall particles along the axis,
//!   turning with the drum (the same motion).
//! - Fill: `fill pi R^2 depth packing` of solid volume shared by volume fraction. Particles are
//!   placed at rest in bands of three hexagonally stacked rows (in the cross-section; rows
//!   along the axis), each band one species with spacing 1.02 of its own diameter, from the bottom up, clear of the wall and the baffles: `mixed`, the species of
//!   each band drawn at random in proportion to the volume still to place (ChaCha8, seed + the
//!   replica); `segregated`, the source's divider, species 0 in the half x < 0 and species 1
//!   in x > 0, each half filled from the bottom. The lattice (solid fraction about 0.45-0.55)
//!   collapses into the bed in the first tenth of a revolution while the drum turns.

use super::case::{Axial, Baffle, DrumCase, EndPlates, Shape};
use dem::{Motion, Plane, SimBox, Sphere, SystemBuilder};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

/// Why the drum could not be set up.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SetupError {
    /// The fill does not fit the placement lattice.
    #[error(
        "`drum.fill` = {fill}: {left} particles of species {species} found no place on the \
         placement lattice (allowed: a smaller fill, a smaller `drum.packing` or a deeper drum)"
    )]
    NoRoom {
        /// The fill fraction.
        fill: f64,
        /// Species.
        species: usize,
        /// Particles left over.
        left: usize,
    },
    /// The engine refused the system.
    #[error("DEM set-up: {0}")]
    Dem(#[from] dem::DemError),
}

/// Points (x, y) at t = 0 of the baffle's particle columns: one list per piece.
pub fn baffle_points(b: &Baffle, radius: f64) -> Vec<Vec<[f64; 2]>> {
    let l = b.length;
    let h = b.sphere_radius;
    let mut pieces: Vec<Vec<[f64; 2]>> = Vec::new();
    let local: Vec<Box<dyn Fn(f64) -> [f64; 2]>> = match b.shape {
        Shape::None => return Vec::new(),
        Shape::Wall => {
            for k in 0..b.count {
                let th = b.angle + 2.0 * PI * k as f64 / b.count as f64;
                let (s, c) = th.sin_cos();
                let n = (l / h).ceil() as usize;
                pieces.push(
                    (0..=n)
                        .map(|i| {
                            let r = radius - l + l * i as f64 / n as f64;
                            [r * c, r * s]
                        })
                        .collect(),
                );
            }
            return pieces;
        }
        Shape::Flat => {
            let n = b.segments;
            let seg = (l - (n - 1) as f64 * b.gap) / n as f64;
            (0..n)
                .map(|k| {
                    let x0 = -0.5 * l + k as f64 * (seg + b.gap);
                    Box::new(move |u: f64| [x0 + u * seg, 0.0]) as Box<dyn Fn(f64) -> [f64; 2]>
                })
                .collect()
        }
        Shape::S | Shape::ReverseS => {
            let a = if b.shape == Shape::S {
                b.amplitude
            } else {
                -b.amplitude
            };
            vec![Box::new(move |u: f64| {
                let x = (u - 0.5) * l;
                [x, a * (2.0 * PI * x / l).sin()]
            })]
        }
        Shape::C => {
            let a = b.amplitude;
            vec![Box::new(move |u: f64| {
                let x = (u - 0.5) * l;
                [x, a * (PI * x / l).cos() - 0.5 * a]
            })]
        }
        Shape::X => [PI / 4.0, -PI / 4.0]
            .into_iter()
            .map(|t| {
                let (s, c) = f64::sin_cos(t);
                Box::new(move |u: f64| [(u - 0.5) * l * c, (u - 0.5) * l * s])
                    as Box<dyn Fn(f64) -> [f64; 2]>
            })
            .collect(),
    };
    let (sa, ca) = b.angle.sin_cos();
    for curve in local {
        // Arc length on a dense sampling, then a point every h of it.
        let dense = 4000;
        let pts: Vec<[f64; 2]> = (0..=dense)
            .map(|i| curve(i as f64 / dense as f64))
            .collect();
        let mut arc = vec![0.0];
        for w in pts.windows(2) {
            let d = ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt();
            arc.push(arc.last().unwrap() + d);
        }
        let total = *arc.last().unwrap();
        let n = (total / h).ceil().max(1.0) as usize;
        let mut out = Vec::with_capacity(n + 1);
        let mut j = 0;
        for k in 0..=n {
            let s = total * k as f64 / n as f64;
            while j + 1 < arc.len() - 1 && arc[j + 1] < s {
                j += 1;
            }
            let t = if arc[j + 1] > arc[j] {
                (s - arc[j]) / (arc[j + 1] - arc[j])
            } else {
                0.0
            };
            let p = [
                pts[j][0] + t * (pts[j + 1][0] - pts[j][0]),
                pts[j][1] + t * (pts[j + 1][1] - pts[j][1]),
            ];
            out.push([
                b.offset[0] + ca * p[0] - sa * p[1],
                b.offset[1] + sa * p[0] + ca * p[1],
            ]);
        }
        pieces.push(out);
    }
    pieces
}

/// Checks that the baffle fits the drum of radius `radius`: `Err(what is allowed)`.
pub fn check_baffle(b: &Baffle, radius: f64, _wall_radius: f64) -> Result<(), String> {
    match b.shape {
        Shape::None => Ok(()),
        Shape::Wall => {
            if b.length >= radius - 2.0 * b.sphere_radius {
                return Err(format!(
                    "wall baffles shorter than the radius less one baffle-particle diameter \
                     (L/D < {:.4}): L = {:.4e} m does not fit R = {radius:.4e} m",
                    (radius - 2.0 * b.sphere_radius) / (2.0 * radius),
                    b.length
                ));
            }
            Ok(())
        }
        Shape::Flat if b.segments > 1 && (b.segments - 1) as f64 * b.gap >= b.length => {
            Err(format!(
                "segments that fit: {} gaps of {:.4e} m leave nothing of L = {:.4e} m (baffle.gap)",
                b.segments - 1,
                b.gap,
                b.length
            ))
        }
        _ => {
            let far = baffle_points(b, radius)
                .iter()
                .flatten()
                .map(|p| (p[0] * p[0] + p[1] * p[1]).sqrt())
                .fold(0.0, f64::max)
                + b.sphere_radius;
            if far > radius {
                return Err(format!(
                    "a baffle inside the drum: it reaches {far:.4e} m from the axis, through \
                     the drum wall at R = {radius:.4e} m (shorten baffle.length or move \
                     baffle.offset)"
                ));
            }
            Ok(())
        }
    }
}

/// Axial positions of the wall-particle columns.
fn column_z(case: &DrumCase, spacing: f64) -> Vec<f64> {
    match case.axial {
        Axial::Walled => {
            let n = (case.depth / spacing).ceil() as usize;
            (0..=n).map(|k| case.depth * k as f64 / n as f64).collect()
        }
        Axial::Periodic => {
            let n = (case.depth / spacing).ceil() as usize;
            (0..n).map(|k| case.depth * k as f64 / n as f64).collect()
        }
    }
}

/// Free particles as placed: (position, radius, species).
pub fn place_fill(case: &DrumCase, seed: u64) -> Result<Vec<([f64; 3], f64, u32)>, SetupError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let counts = case.counts();
    let baffle: Vec<[f64; 2]> = baffle_points(&case.baffle, case.radius)
        .into_iter()
        .flatten()
        .collect();
    let rb = case.baffle.sphere_radius;
    let gap = 0.01 * case.d_min();
    let r_in = case.radius - gap;
    let clear = |x: f64, y: f64, r: f64| {
        (x * x + y * y).sqrt() + r <= r_in
            && baffle
                .iter()
                .all(|p| ((x - p[0]).powi(2) + (y - p[1]).powi(2)).sqrt() >= r + rb + gap)
    };
    let z_rows = |d: f64| -> Vec<f64> {
        let s = 1.02 * d;
        match case.axial {
            Axial::Walled => {
                let n = ((case.depth - d - 2.0 * gap) / s).floor() as usize + 1;
                let span = (n - 1) as f64 * s;
                let z0 = 0.5 * (case.depth - span);
                (0..n).map(|k| z0 + k as f64 * s).collect()
            }
            Axial::Periodic => {
                let n = (case.depth / s).floor().max(1.0) as usize;
                (0..n)
                    .map(|k| (k as f64 + 0.5) * case.depth / n as f64)
                    .collect()
            }
        }
    };
    let mut out = Vec::new();
    // Fill the x range [x_lo, x_hi] from the bottom with rows whose species `pick` chooses.
    let fill_region = |x_lo: f64,
                       x_hi: f64,
                       left: &mut Vec<usize>,
                       rng: &mut ChaCha8Rng,
                       out: &mut Vec<([f64; 3], f64, u32)>| {
        let mut y = -case.radius;
        while left.iter().any(|&n| n > 0) && y < case.radius {
            // The species of this row: at random in proportion to the volume left.
            let vol: Vec<f64> = left
                .iter()
                .zip(&case.species)
                .map(|(&n, s)| n as f64 * s.diameter.powi(3))
                .collect();
            let total: f64 = vol.iter().sum();
            let mut u = rng.random::<f64>() * total;
            let mut k = 0;
            while k + 1 < vol.len() && (u >= vol[k] || vol[k] == 0.0) {
                u -= vol[k];
                k += 1;
            }
            let d = case.species[k].diameter;
            let r = 0.5 * d;
            let shift = rng.random::<f64>() * 0.5 * d;
            // A band of three hexagonally stacked rows of this species.
            let mut yc = y + r + gap;
            for row in 0..3 {
                let x_row = x_lo + r + gap + shift + if row % 2 == 1 { 0.51 * d } else { 0.0 };
                for &z in &z_rows(d) {
                    let mut x = x_row;
                    while x + r <= x_hi && left[k] > 0 {
                        if clear(x, yc, r) {
                            out.push(([x, yc, z], r, k as u32));
                            left[k] -= 1;
                        }
                        x += 1.02 * d;
                    }
                }
                if row < 2 {
                    yc += 1.02 * d * 0.75_f64.sqrt();
                }
            }
            y = yc + r + gap;
        }
    };
    if case.mixed || case.species.len() == 1 {
        let mut left = counts.clone();
        fill_region(-case.radius, case.radius, &mut left, &mut rng, &mut out);
        if let Some(k) = left.iter().position(|&n| n > 0) {
            return Err(SetupError::NoRoom {
                fill: case.fill,
                species: k,
                left: left[k],
            });
        }
    } else {
        for (k, (lo, hi)) in [(-case.radius, 0.0), (0.0, case.radius)]
            .into_iter()
            .enumerate()
        {
            let mut left = vec![0; counts.len()];
            left[k] = counts[k];
            fill_region(lo, hi, &mut left, &mut rng, &mut out);
            if left[k] > 0 {
                return Err(SetupError::NoRoom {
                    fill: case.fill,
                    species: k,
                    left: left[k],
                });
            }
        }
    }
    Ok(out)
}

/// Wall particles around the drum's circle.
fn ring_count(case: &DrumCase) -> usize {
    (2.0 * PI * (case.radius + case.wall_radius) / (1.8 * case.wall_radius)).ceil() as usize
}

/// Number of wall particles (drum and baffles).
pub fn wall_count(case: &DrumCase) -> usize {
    let rw = case.wall_radius;
    let ring = ring_count(case);
    let b: usize = baffle_points(&case.baffle, case.radius)
        .iter()
        .map(Vec::len)
        .sum();
    ring * column_z(case, rw).len() + b * column_z(case, case.baffle.sphere_radius).len()
}

/// Builds the DEM system of replica `replica`.
pub fn build_drum(case: &DrumCase, replica: usize) -> Result<dem::System, SetupError> {
    let rw = case.wall_radius;
    let m = case.radius + 2.0 * rw.max(case.baffle.sphere_radius) + case.d_max();
    let (zlo, zhi, periodic) = match case.axial {
        Axial::Walled => (-2.0 * rw, case.depth + 2.0 * rw, false),
        Axial::Periodic => (0.0, case.depth, true),
    };
    let sbox = SimBox::new([-m, -m, zlo], [m, m, zhi], [false, false, periodic]);
    let mut b = SystemBuilder::new(sbox);
    let mat = b.material(case.material)?;
    let plate = b.material(case.material)?;
    let turn = Motion::Rotation {
        origin: nalgebra::Vector3::zeros(),
        axis: nalgebra::Vector3::z(),
        angular_speed: case.omega,
    };
    let plate_motion = match case.end_plates {
        EndPlates::Turning => turn,
        EndPlates::Frictionless => {
            let mut smooth = dem::material::PairMaterial::mix(&case.material, &case.material);
            smooth.friction = 0.0;
            b.materials_mut().set_pair(mat, plate, smooth);
            Motion::Fixed
        }
    };
    b.gravity([0.0, -case.gravity, 0.0])
        .time_step(case.expected_dt())
        .force_time_step(case.time_step.is_some());
    if case.axial == Axial::Walled {
        let plate_at = |z: f64, nz: f64| Plane {
            motion: plate_motion,
            ..Plane::fixed([0.0, 0.0, z], [0.0, 0.0, nz], plate)
        };
        b.add_plane(plate_at(0.0, 1.0))
            .add_plane(plate_at(case.depth, -1.0));
    }
    let motion = b.add_motion(turn);
    let ring = ring_count(case);
    for &z in &column_z(case, rw) {
        for k in 0..ring {
            let th = 2.0 * PI * k as f64 / ring as f64;
            let p = [
                (case.radius + rw) * th.cos(),
                (case.radius + rw) * th.sin(),
                z,
            ];
            b.add_wall_sphere(Sphere::new(p, rw, mat), motion);
        }
    }
    let rb = case.baffle.sphere_radius;
    let zs = column_z(case, rb);
    for p in baffle_points(&case.baffle, case.radius).iter().flatten() {
        for &z in &zs {
            b.add_wall_sphere(Sphere::new([p[0], p[1], z], rb, mat), motion);
        }
    }
    for (p, r, s) in place_fill(case, case.seed.wrapping_add(replica as u64))? {
        b.add_sphere(Sphere::new(p, r, mat).with_species(s));
    }
    Ok(b.build()?)
}
