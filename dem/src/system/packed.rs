//! Packed per-sphere records of a segment of steps: what the pair pass reads of a partner
//! sphere in two records (position and radius in half a cache line; velocity, spin, inverse
//! contact mass and material in one line) instead of six separate arrays, and force with
//! torque in one record.
//!
//! They are the store of the moving state while a segment runs: [`System::segment`] packs
//! them from [`crate::particles::Particles`] at its start and writes position, velocity, spin,
//! force and torque back at its end, so everything outside a segment (list build, energies,
//! checkpoints, observers) sees the particle arrays as before. The arithmetic of the passes
//! is unchanged (the same values, read from another place).

use crate::material::MaterialId;
use crate::particles::Particles;
use nalgebra::Vector3;

type V3 = Vector3<f64>;

/// Position and radius of one sphere (32 bytes, aligned to half a cache line).
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(32))]
pub(crate) struct PosRad {
    /// Centre [m].
    pub x: V3,
    /// Radius [m].
    pub r: f64,
}

/// Velocity, angular velocity, inverse contact mass and material of one sphere (one
/// 64-byte cache line).
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(64))]
pub(crate) struct Kin {
    /// Velocity [m/s].
    pub v: V3,
    /// Angular velocity [rad/s].
    pub w: V3,
    /// Inverse contact mass [1/kg].
    pub icm: f64,
    /// Material.
    pub mat: MaterialId,
}

/// Force and torque on one sphere (48 bytes).
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C)]
pub(crate) struct ForceTorque {
    /// Force [N].
    pub f: V3,
    /// Torque [N m].
    pub t: V3,
}

/// The packed records of every particle, in the engine's particle order (derived state:
/// rebuilt from the particle arrays at the start of every segment, never checkpointed).
#[derive(Debug, Clone, Default)]
pub(crate) struct Packed {
    pub xr: Vec<PosRad>,
    pub kin: Vec<Kin>,
    pub ft: Vec<ForceTorque>,
}

impl Packed {
    /// Fills the records from the particle arrays (the buffers are reused).
    pub fn pack(&mut self, p: &Particles) {
        self.xr.clear();
        self.xr.extend(
            p.position
                .iter()
                .zip(&p.radius)
                .map(|(&x, &r)| PosRad { x, r }),
        );
        self.kin.clear();
        self.kin.extend(
            p.velocity
                .iter()
                .zip(&p.angular_velocity)
                .zip(p.inv_contact_mass.iter().zip(&p.material))
                .map(|((&v, &w), (&icm, &mat))| Kin { v, w, icm, mat }),
        );
        self.ft.clear();
        self.ft.extend(
            p.force
                .iter()
                .zip(&p.torque)
                .map(|(&f, &t)| ForceTorque { f, t }),
        );
    }

    /// Writes the moving state (position, velocity, spin, force, torque) back.
    pub fn unpack(&self, p: &mut Particles) {
        for (x, r) in p.position.iter_mut().zip(&self.xr) {
            *x = r.x;
        }
        for ((v, w), k) in p
            .velocity
            .iter_mut()
            .zip(p.angular_velocity.iter_mut())
            .zip(&self.kin)
        {
            *v = k.v;
            *w = k.w;
        }
        for ((f, t), r) in p.force.iter_mut().zip(p.torque.iter_mut()).zip(&self.ft) {
            *f = r.f;
            *t = r.t;
        }
    }

    /// Allocated bytes.
    pub fn heap_bytes(&self) -> usize {
        super::heap_bytes(&self.xr) + super::heap_bytes(&self.kin) + super::heap_bytes(&self.ft)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_fit_their_cache_lines() {
        assert_eq!(std::mem::size_of::<PosRad>(), 32);
        assert_eq!(std::mem::align_of::<PosRad>(), 32);
        assert_eq!(std::mem::size_of::<Kin>(), 64);
        assert_eq!(std::mem::align_of::<Kin>(), 64);
        assert_eq!(std::mem::size_of::<ForceTorque>(), 48);
    }
}
