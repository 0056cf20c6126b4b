//! A plain, engine-independent copy of the particle state at one instant.

/// The particle state at one instant, as the field and I/O code sees it.
///
/// It is independent of the engine's internal layout so that imported data (LAMMPS/LIGGGHTS
/// dumps) and our own runs go through the same coarse-graining and output code. All vectors
/// have one entry per particle. Units are SI (m, m/s, rad/s, s).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Snapshot {
    /// Simulated time of the snapshot [s].
    pub time: f64,
    /// Particle identifiers (stable over a run or a dump series).
    pub id: Vec<u64>,
    /// Centre positions [m].
    pub position: Vec<[f64; 3]>,
    /// Translational velocities [m/s].
    pub velocity: Vec<[f64; 3]>,
    /// Angular velocities [rad/s]; zero where unknown.
    pub angular_velocity: Vec<[f64; 3]>,
    /// Radii [m].
    pub radius: Vec<f64>,
    /// Species (particle type) index, starting at 0.
    pub species: Vec<u32>,
    /// Whether the particle belongs to a wall (prescribed motion, not a free particle).
    pub is_wall: Vec<bool>,
    /// Lower corner of the simulation box [m].
    pub box_lo: [f64; 3],
    /// Upper corner of the simulation box [m].
    pub box_hi: [f64; 3],
    /// Periodicity of each axis.
    pub periodic: [bool; 3],
}

impl Snapshot {
    /// Number of particles (free and wall).
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// Whether the snapshot holds no particle.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }
}

use super::error::{FieldsError, Result};
use super::geometry::Axis;

impl Snapshot {
    /// Checks that every per-particle vector has one entry per particle, that radii are
    /// finite and positive, positions and velocities finite, and that the box has
    /// `box_hi > box_lo` on every axis.
    pub fn validate(&self) -> Result<()> {
        let n = self.position.len();
        let check = |field: &'static str, found: usize| -> Result<()> {
            if found == n {
                Ok(())
            } else {
                Err(FieldsError::LengthMismatch {
                    field,
                    expected: n,
                    found,
                })
            }
        };
        check("id", self.id.len())?;
        check("velocity", self.velocity.len())?;
        check("angular_velocity", self.angular_velocity.len())?;
        check("radius", self.radius.len())?;
        check("species", self.species.len())?;
        check("is_wall", self.is_wall.len())?;
        for k in 0..3 {
            let (lo, hi) = (self.box_lo[k], self.box_hi[k]);
            if !(lo.is_finite() && hi.is_finite() && hi > lo) {
                return Err(FieldsError::OutOfRange {
                    field: ["box x", "box y", "box z"][k],
                    value: format!("[{lo}, {hi}]"),
                    allowed: "finite bounds with hi > lo",
                });
            }
        }
        for i in 0..n {
            let bad = |field: &'static str, value: String, allowed: &'static str| {
                FieldsError::BadParticle {
                    index: i,
                    id: self.id[i],
                    field,
                    value,
                    allowed,
                }
            };
            let r = self.radius[i];
            if !(r.is_finite() && r > 0.0) {
                return Err(bad("radius", r.to_string(), "finite, > 0"));
            }
            if self.position[i].iter().any(|x| !x.is_finite()) {
                return Err(bad("position", format!("{:?}", self.position[i]), "finite"));
            }
            if self.velocity[i].iter().any(|x| !x.is_finite()) {
                return Err(bad("velocity", format!("{:?}", self.velocity[i]), "finite"));
            }
        }
        Ok(())
    }

    /// Box length along `axis` [m].
    pub fn box_length(&self, axis: Axis) -> f64 {
        self.box_hi[axis.index()] - self.box_lo[axis.index()]
    }

    /// Coordinate of particle `i` along `axis`, wrapped into `[box_lo, box_hi)` if that axis is
    /// periodic (LAMMPS-style dumps may hold atoms slightly outside the box between
    /// re-neighbourings).
    pub fn coordinate(&self, i: usize, axis: Axis) -> f64 {
        let k = axis.index();
        let x = self.position[i][k];
        if self.periodic[k] {
            let lo = self.box_lo[k];
            let len = self.box_hi[k] - lo;
            let w = lo + (x - lo).rem_euclid(len);
            // rem_euclid may round up to exactly len.
            if w >= self.box_hi[k] { lo } else { w }
        } else {
            x
        }
    }

    /// Volume of particle `i` [m^3], `4/3 pi r^3`.
    pub fn volume(&self, i: usize) -> f64 {
        let r = self.radius[i];
        4.0 / 3.0 * std::f64::consts::PI * r * r * r
    }

    /// A copy holding only the particles for which `keep(i)` is true.
    pub fn filtered(&self, mut keep: impl FnMut(usize) -> bool) -> Snapshot {
        let idx: Vec<usize> = (0..self.len()).filter(|&i| keep(i)).collect();
        Snapshot {
            time: self.time,
            id: idx.iter().map(|&i| self.id[i]).collect(),
            position: idx.iter().map(|&i| self.position[i]).collect(),
            velocity: idx.iter().map(|&i| self.velocity[i]).collect(),
            angular_velocity: idx.iter().map(|&i| self.angular_velocity[i]).collect(),
            radius: idx.iter().map(|&i| self.radius[i]).collect(),
            species: idx.iter().map(|&i| self.species[i]).collect(),
            is_wall: idx.iter().map(|&i| self.is_wall[i]).collect(),
            box_lo: self.box_lo,
            box_hi: self.box_hi,
            periodic: self.periodic,
        }
    }
}
