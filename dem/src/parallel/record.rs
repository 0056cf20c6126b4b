//! Spheres and pair histories as `u64` words (floats as their bits, so nothing is rounded in
//! transit).

use crate::contact::PlasticMemory;
use crate::material::MaterialId;
use crate::mesh::contact::MeshContact;
use crate::particles::ParticleKind;
use nalgebra::Vector3;

type V3 = Vector3<f64>;

/// Everything one sphere carries between ranks: its state, its per-sphere histories (planes,
/// meshes) and its position at the last list build.
#[derive(Debug, Clone)]
pub(crate) struct Part {
    pub gid: u64,
    /// Owned by the receiving rank (else a ghost there).
    pub owned: bool,
    pub position: V3,
    pub velocity: V3,
    pub omega: V3,
    pub force: V3,
    pub torque: V3,
    pub radius: f64,
    pub mass: f64,
    pub inertia: f64,
    pub icm: f64,
    pub material: MaterialId,
    pub species: u32,
    pub kind: ParticleKind,
    pub reference_position: V3,
    pub image: [i32; 3],
    pub ref_pos: V3,
    /// One per plane.
    pub plane_spring: Vec<V3>,
    /// One per plane with the plastic model, else empty.
    pub plane_plastic: Vec<PlasticMemory>,
    pub mesh: Vec<MeshContact>,
}

/// A pair's history: the ids (lower first), the spring and the plastic memory.
pub(crate) type PairRec = (u64, u64, V3, PlasticMemory);

/// Appends words.
#[derive(Debug, Default)]
pub(crate) struct Enc(pub Vec<u64>);

impl Enc {
    pub fn u(&mut self, v: u64) {
        self.0.push(v);
    }
    pub fn f(&mut self, v: f64) {
        self.0.push(v.to_bits());
    }
    pub fn v3(&mut self, v: &V3) {
        self.0.extend(v.iter().map(|c| c.to_bits()));
    }
    fn plastic(&mut self, m: &PlasticMemory) {
        for v in [m.alpha_max, m.f_max, m.alpha_p, m.k_p] {
            self.f(v);
        }
    }

    pub fn part(&mut self, p: &Part) {
        self.u(p.gid);
        self.u(p.owned as u64);
        for v in [&p.position, &p.velocity, &p.omega, &p.force, &p.torque] {
            self.v3(v);
        }
        for v in [p.radius, p.mass, p.inertia, p.icm] {
            self.f(v);
        }
        self.u(p.material as u64);
        self.u(p.species as u64);
        self.u(match p.kind {
            ParticleKind::Free => u64::MAX,
            ParticleKind::Wall { motion } => motion as u64,
        });
        self.v3(&p.reference_position);
        p.image.iter().for_each(|&c| self.u(c as u32 as u64));
        self.v3(&p.ref_pos);
        p.plane_spring.iter().for_each(|s| self.v3(s));
        p.plane_plastic.iter().for_each(|m| self.plastic(m));
        self.u(p.mesh.len() as u64);
        for c in &p.mesh {
            self.u(c.mesh as u64);
            self.u(c.tri as u64);
            self.v3(&c.normal);
            self.f(c.overlap);
            self.v3(&c.spring);
            self.plastic(&c.plastic);
        }
    }

    pub fn pair(&mut self, r: &PairRec, plastic: bool) {
        self.u(r.0);
        self.u(r.1);
        self.v3(&r.2);
        if plastic {
            self.plastic(&r.3);
        }
    }
}

/// Reads words in the order [`Enc`] wrote them (a message is always read by the same build
/// that wrote it, so no checks beyond the lengths are needed).
pub(crate) struct Dec<'a> {
    w: &'a [u64],
    at: usize,
}

impl<'a> Dec<'a> {
    pub fn new(w: &'a [u64]) -> Self {
        Self { w, at: 0 }
    }
    pub fn done(&self) -> bool {
        self.at >= self.w.len()
    }
    pub fn u(&mut self) -> u64 {
        let v = self.w[self.at];
        self.at += 1;
        v
    }
    pub fn f(&mut self) -> f64 {
        f64::from_bits(self.u())
    }
    pub fn v3(&mut self) -> V3 {
        V3::new(self.f(), self.f(), self.f())
    }
    fn plastic(&mut self) -> PlasticMemory {
        PlasticMemory {
            alpha_max: self.f(),
            f_max: self.f(),
            alpha_p: self.f(),
            k_p: self.f(),
        }
    }

    /// A sphere of a system with `np` planes (`plastic`: with plastic plane memories).
    pub fn part(&mut self, np: usize, plastic: bool) -> Part {
        let gid = self.u();
        let owned = self.u() != 0;
        let (position, velocity, omega, force, torque) =
            (self.v3(), self.v3(), self.v3(), self.v3(), self.v3());
        let (radius, mass, inertia, icm) = (self.f(), self.f(), self.f(), self.f());
        let material = self.u() as MaterialId;
        let species = self.u() as u32;
        let kind = match self.u() {
            u64::MAX => ParticleKind::Free,
            m => ParticleKind::Wall { motion: m as u32 },
        };
        let reference_position = self.v3();
        let image = [0; 3].map(|_| self.u() as u32 as i32);
        let ref_pos = self.v3();
        let plane_spring = (0..np).map(|_| self.v3()).collect();
        let plane_plastic = if plastic {
            (0..np).map(|_| self.plastic()).collect()
        } else {
            Vec::new()
        };
        let nm = self.u() as usize;
        let mesh = (0..nm)
            .map(|_| MeshContact {
                mesh: self.u() as u32,
                tri: self.u() as u32,
                normal: self.v3(),
                overlap: self.f(),
                spring: self.v3(),
                plastic: self.plastic(),
            })
            .collect();
        Part {
            gid,
            owned,
            position,
            velocity,
            omega,
            force,
            torque,
            radius,
            mass,
            inertia,
            icm,
            material,
            species,
            kind,
            reference_position,
            image,
            ref_pos,
            plane_spring,
            plane_plastic,
            mesh,
        }
    }

    pub fn pair(&mut self, plastic: bool) -> PairRec {
        let (a, b, s) = (self.u(), self.u(), self.v3());
        let m = if plastic {
            self.plastic()
        } else {
            PlasticMemory::default()
        };
        (a, b, s, m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sphere_survives_the_round_trip_bit_for_bit() {
        let m = PlasticMemory {
            alpha_max: 1e-6,
            f_max: 0.3,
            alpha_p: 2e-7,
            k_p: 1e5,
        };
        let p = Part {
            gid: 12345678901,
            owned: true,
            position: V3::new(0.1, -0.2, 1.0 / 3.0),
            velocity: V3::new(-0.0, f64::MIN_POSITIVE, 1e300),
            omega: V3::new(1.0, 2.0, 3.0),
            force: V3::new(4.0, 5.0, 6.0),
            torque: V3::new(7.0, 8.0, 9.0),
            radius: 1e-3,
            mass: 2e-6,
            inertia: 3e-13,
            icm: 5e5,
            material: 3,
            species: 7,
            kind: ParticleKind::Wall { motion: 2 },
            reference_position: V3::new(0.5, 0.6, 0.7),
            image: [-3, 0, 2_000_000],
            ref_pos: V3::new(0.11, -0.21, 0.3),
            plane_spring: vec![V3::new(1e-3, 0.0, -2e-3), V3::zeros()],
            plane_plastic: vec![m, PlasticMemory::default()],
            mesh: vec![MeshContact {
                mesh: 1,
                tri: 99,
                normal: V3::new(0.0, 0.0, 1.0),
                overlap: 1e-6,
                spring: V3::new(0.1, 0.2, 0.3),
                plastic: m,
            }],
        };
        let mut e = Enc::default();
        e.part(&p);
        e.pair(&(4, 9, V3::new(1.0, -2.0, 0.5), m), true);
        let mut d = Dec::new(&e.0);
        let q = d.part(2, true);
        let r = d.pair(true);
        assert!(d.done());
        assert_eq!(format!("{p:?}"), format!("{q:?}"));
        assert_eq!(q.velocity[0].to_bits(), (-0.0f64).to_bits());
        assert_eq!((r.0, r.1, r.2), (4, 9, V3::new(1.0, -2.0, 0.5)));
        assert_eq!(r.3.k_p, 1e5);
    }
}
