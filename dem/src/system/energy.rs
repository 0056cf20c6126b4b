//! Energy bookkeeping ([`System::energy`]) and snapshots for output ([`System::snapshot`]).

use super::System;
use crate::contact::{self, NormalForce, RollingResistance};
use crate::observe::Energy;

impl<N: NormalForce, R: RollingResistance> System<N, R> {
    /// Total mechanical energy: kinetic + rotational + elastic + gravitational [J].
    pub(crate) fn mechanical_energy(&self) -> f64 {
        let e = self.energy_parts();
        e.kinetic + e.rotational + e.elastic + e.potential
    }

    /// Energy bookkeeping (see [`Energy`]).
    pub fn energy(&self) -> Energy {
        let mut e = self.energy_parts();
        e.wall_work = self.wall_work;
        e.dissipated = self.initial_energy + self.wall_work
            - (e.kinetic + e.rotational + e.elastic + e.potential);
        e
    }

    fn energy_parts(&self) -> Energy {
        let p = &self.p;
        let mut e = Energy::default();
        for k in 0..p.len() {
            if p.is_wall(k) {
                continue;
            }
            e.kinetic += 0.5 * p.mass[k] * p.velocity[k].norm_squared();
            e.rotational += 0.5 * p.inertia[k] * p.angular_velocity[k].norm_squared();
            e.potential -= p.mass[k] * self.gravity.dot(&self.unwrapped_position(k));
        }
        for q in 0..self.list.len() {
            let (i, j) = (self.list.i[q] as usize, self.list.j[q] as usize);
            let d = p.position[i] - p.position[j] - self.shifts[self.list.shift[q] as usize];
            let alpha = p.radius[i] + p.radius[j] - d.norm();
            if alpha > 0.0 {
                let pm = self.materials.pair(p.material[i], p.material[j]);
                let r_eff = p.radius[i] * p.radius[j] / (p.radius[i] + p.radius[j]);
                e.elastic += contact::contact_elastic_energy(
                    &self.law,
                    pm,
                    r_eff,
                    alpha,
                    &self.list.spring[q],
                    self.list.plastic.get(q),
                );
            }
        }
        let np = self.planes.len();
        for (ip, pl) in self.planes.iter().enumerate() {
            let pt = pl.point_at(self.time);
            for k in 0..p.len() {
                if p.is_wall(k) {
                    continue;
                }
                let alpha = p.radius[k] - (p.position[k] - pt).dot(&pl.normal);
                if alpha > 0.0 {
                    let pm = self.materials.pair(p.material[k], pl.material);
                    e.elastic += contact::contact_elastic_energy(
                        &self.law,
                        pm,
                        p.radius[k],
                        alpha,
                        &self.plane_spring[k * np + ip],
                        self.plane_plastic.get(k * np + ip),
                    );
                }
            }
        }
        for (k, cs) in self.mesh_contacts.iter().enumerate() {
            for c in cs {
                if c.overlap > 0.0 {
                    let pm = self
                        .materials
                        .pair(p.material[k], self.meshes[c.mesh as usize].material);
                    e.elastic += contact::contact_elastic_energy(
                        &self.law,
                        pm,
                        p.radius[k],
                        c.overlap,
                        &c.spring,
                        self.law.normal.keeps_memory().then_some(&c.plastic),
                    );
                }
            }
        }
        e
    }

    /// A copy of the state for output and coarse-graining, in stable-id order (removed
    /// particles left out).
    pub fn snapshot(&self) -> crate::fields::Snapshot {
        let n = self.p.len();
        let mut s = crate::fields::Snapshot {
            time: self.time,
            id: Vec::with_capacity(n),
            position: Vec::with_capacity(n),
            velocity: Vec::with_capacity(n),
            angular_velocity: Vec::with_capacity(n),
            radius: Vec::with_capacity(n),
            species: Vec::with_capacity(n),
            is_wall: Vec::with_capacity(n),
            box_lo: self.sbox.lo.into(),
            box_hi: self.sbox.hi.into(),
            periodic: self.sbox.periodic,
        };
        for (id, &k) in self.index_of_id.iter().enumerate() {
            if k == super::remove::REMOVED {
                continue;
            }
            let k = k as usize;
            let (y, _) = self.sbox.wrap(self.p.position[k]);
            s.id.push(id as u64);
            s.position.push(y.into());
            s.velocity.push(self.p.velocity[k].into());
            s.angular_velocity.push(self.p.angular_velocity[k].into());
            s.radius.push(self.p.radius[k]);
            s.species.push(self.p.species[k]);
            s.is_wall.push(self.p.is_wall(k));
        }
        s
    }
}
