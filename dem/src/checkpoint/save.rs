//! The checkpoint layout, written field by field.

use super::codec::{W, material_fields, pair_fields};
use super::{CHECKPOINT_VERSION, MAGIC, fnv1a};
use crate::contact::{CoulombCap, NormalModel, RollingModel};
use crate::particles::ParticleKind;
use crate::system::{System, WallMass};

impl System {
    /// Serialises the full state into the checkpoint format.
    pub fn checkpoint_bytes(&self) -> Vec<u8> {
        let mut w = W::default();
        let s = &self.sbox;
        w.v3(&s.lo);
        w.v3(&s.hi);
        for k in 0..3 {
            w.u8(s.periodic[k] as u8);
        }
        w.v3(&self.gravity);
        let pa = &self.params;
        w.f64(pa.dt);
        w.f64(pa.skin);
        w.f64(pa.overlap_limit);
        w.u64(pa.reorder_interval);
        w.u8(match pa.wall_mass {
            WallMass::Infinite => 0,
            WallMass::Nominal => 1,
        });
        match self.law.normal {
            NormalModel::Elastic => w.u8(0),
            NormalModel::Plastic => w.u8(1),
            NormalModel::HertzRestitution => w.u8(2),
            NormalModel::Linear {
                stiffness,
                tangential_ratio,
            } => {
                w.u8(3);
                w.f64(stiffness);
                w.f64(tangential_ratio);
            }
        }
        w.u8(self.law.tangential_damping as u8);
        w.u8(match self.law.rolling {
            RollingModel::None => 0,
            RollingModel::ConstantTorque => 1,
        });
        w.u8(self.law.limit_force as u8);
        w.u8(match self.law.coulomb_cap {
            CoulombCap::Total => 0,
            CoulombCap::Spring => 1,
        });
        w.len(self.materials.len());
        for m in self.materials.materials() {
            material_fields(m).iter().for_each(|v| w.f64(*v));
        }
        for p in self.materials.pairs() {
            pair_fields(p).iter().for_each(|v| w.f64(*v));
        }
        w.len(self.motions.len());
        self.motions.iter().for_each(|m| w.motion(m));
        w.len(self.planes.len());
        for p in &self.planes {
            w.v3(&p.point);
            w.v3(&p.normal);
            w.u16(p.material);
            w.motion(&p.motion);
        }
        w.f64(self.time);
        w.u64(self.step);
        w.u64(self.n_builds);
        w.f64(self.wall_work);
        w.f64(self.initial_energy);
        let p = &self.p;
        w.len(p.len());
        for k in 0..p.len() {
            w.u64(p.id[k]);
            w.v3(&p.position[k]);
            w.v3(&p.velocity[k]);
            w.v3(&p.angular_velocity[k]);
            w.v3(&p.force[k]);
            w.v3(&p.torque[k]);
            w.f64(p.radius[k]);
            w.f64(p.mass[k]);
            w.f64(p.inertia[k]);
            w.f64(p.inv_contact_mass[k]);
            w.u16(p.material[k]);
            w.u32(p.species[k]);
            match p.kind[k] {
                ParticleKind::Free => w.u32(u32::MAX),
                ParticleKind::Wall { motion } => w.u32(motion),
            }
            w.v3(&p.reference_position[k]);
            p.image[k].iter().for_each(|c| w.i32(*c));
            w.u32(self.index_of_id[k]);
            w.v3(&self.ref_pos[k]);
        }
        let l = &self.list;
        w.len(l.len());
        for q in 0..l.len() {
            w.u32(l.i[q]);
            w.u32(l.j[q]);
            w.u8(l.shift[q]);
            w.v3(&l.spring[q]);
        }
        w.len(l.row_start.len());
        l.row_start.iter().for_each(|v| w.u32(*v));
        w.len(l.plastic.len());
        l.plastic.iter().for_each(|m| w.plastic(m));
        w.len(self.plane_spring.len());
        self.plane_spring.iter().for_each(|v| w.v3(v));
        w.len(self.plane_plastic.len());
        self.plane_plastic.iter().for_each(|m| w.plastic(m));
        if !self.meshes.is_empty() {
            super::mesh::save(self, &mut w);
        }
        // ids of removed particles: the id table is longer than the particle list; its
        // tail follows (absent when nothing was removed, so such files are unchanged)
        if self.index_of_id.len() > p.len() {
            w.len(self.index_of_id.len() - p.len());
            self.index_of_id[p.len()..].iter().for_each(|v| w.u32(*v));
        }
        let payload = w.0;
        let mut out = Vec::with_capacity(payload.len() + 32);
        out.extend_from_slice(MAGIC);
        let version = if self.meshes.is_empty() {
            CHECKPOINT_VERSION
        } else {
            super::CHECKPOINT_VERSION_MESH
        };
        out.extend_from_slice(&version.to_le_bytes());
        out.extend_from_slice(&payload);
        out.extend_from_slice(&fnv1a(&payload).to_le_bytes());
        out
    }
}
