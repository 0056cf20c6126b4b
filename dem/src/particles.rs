//! Particle state as struct-of-arrays.
//!
//! Index `k` of every array is the same particle. The engine reorders particles spatially
//! from time to time (for cache locality); the stable identifier of a particle is `id[k]`,
//! assigned in the order particles were added (0, 1, 2, ...).

use crate::material::MaterialId;
use crate::walls::MotionId;
use nalgebra::Vector3;

/// Whether a particle moves freely or belongs to a wall.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParticleKind {
    /// Integrated with velocity Verlet.
    Free,
    /// Follows the prescribed motion `motion`; never interacts with other wall particles.
    Wall {
        /// The motion it follows.
        motion: MotionId,
    },
}

/// Description of one sphere to add to a system.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    /// Centre [m].
    pub position: [f64; 3],
    /// Velocity [m/s].
    pub velocity: [f64; 3],
    /// Angular velocity [rad/s].
    pub angular_velocity: [f64; 3],
    /// Radius [m], > 0.
    pub radius: f64,
    /// Material.
    pub material: MaterialId,
    /// Species tag (for output and analysis; no effect on the physics).
    pub species: u32,
}

impl Sphere {
    /// A sphere at rest.
    pub fn new(position: [f64; 3], radius: f64, material: MaterialId) -> Self {
        Self {
            position,
            velocity: [0.0; 3],
            angular_velocity: [0.0; 3],
            radius,
            material,
            species: 0,
        }
    }

    /// Sets the velocity.
    pub fn with_velocity(mut self, v: [f64; 3]) -> Self {
        self.velocity = v;
        self
    }

    /// Sets the angular velocity.
    pub fn with_angular_velocity(mut self, w: [f64; 3]) -> Self {
        self.angular_velocity = w;
        self
    }

    /// Sets the species tag.
    pub fn with_species(mut self, s: u32) -> Self {
        self.species = s;
        self
    }
}

/// Struct-of-arrays particle state (SI units).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Particles {
    /// Stable identifiers.
    pub id: Vec<u64>,
    /// Centre positions [m] (wrapped into the box along periodic axes at list rebuilds).
    pub position: Vec<Vector3<f64>>,
    /// Velocities [m/s].
    pub velocity: Vec<Vector3<f64>>,
    /// Angular velocities [rad/s].
    pub angular_velocity: Vec<Vector3<f64>>,
    /// Total force of the last evaluation [N] (contacts and gravity).
    pub force: Vec<Vector3<f64>>,
    /// Total torque of the last evaluation [N m].
    pub torque: Vec<Vector3<f64>>,
    /// Radii [m].
    pub radius: Vec<f64>,
    /// Masses [kg] (wall particles: nominal mass from the density).
    pub mass: Vec<f64>,
    /// Moments of inertia `2/5 m R^2` [kg m^2].
    pub inertia: Vec<f64>,
    /// Inverse mass used in the effective mass of contacts [1/kg] (0 for infinitely heavy
    /// wall particles).
    pub inv_contact_mass: Vec<f64>,
    /// Material ids.
    pub material: Vec<MaterialId>,
    /// Species tags.
    pub species: Vec<u32>,
    /// Free or wall.
    pub kind: Vec<ParticleKind>,
    /// Reference position of wall particles at t = 0, unwrapped [m] (free particles: unused).
    pub reference_position: Vec<Vector3<f64>>,
    /// Periodic image counters: the unwrapped position is `position + image * box_length`.
    pub image: Vec<[i32; 3]>,
}

impl Particles {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.id.len()
    }

    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.id.is_empty()
    }

    /// Whether particle `k` is a wall particle.
    #[inline(always)]
    pub fn is_wall(&self, k: usize) -> bool {
        matches!(self.kind[k], ParticleKind::Wall { .. })
    }

    /// Number of free (integrated) particles.
    pub fn free_count(&self) -> usize {
        self.kind
            .iter()
            .filter(|k| matches!(k, ParticleKind::Free))
            .count()
    }

    /// Applies the permutation `perm` (new index -> old index) to every array.
    pub(crate) fn permute(&mut self, perm: &[u32]) {
        fn p<T: Clone>(v: &mut Vec<T>, perm: &[u32]) {
            let nv: Vec<T> = perm.iter().map(|&o| v[o as usize].clone()).collect();
            *v = nv;
        }
        p(&mut self.id, perm);
        p(&mut self.position, perm);
        p(&mut self.velocity, perm);
        p(&mut self.angular_velocity, perm);
        p(&mut self.force, perm);
        p(&mut self.torque, perm);
        p(&mut self.radius, perm);
        p(&mut self.mass, perm);
        p(&mut self.inertia, perm);
        p(&mut self.inv_contact_mass, perm);
        p(&mut self.material, perm);
        p(&mut self.species, perm);
        p(&mut self.kind, perm);
        p(&mut self.reference_position, perm);
        p(&mut self.image, perm);
    }
}
