//! Taking particles out of a running system ([`System::remove_particles`]): settled spheres
//! that leave the integration, wall spheres of a gate that opens.
//!
//! Stable ids are never reused: a removed id stays in the id table, marked [`REMOVED`], so
//! [`System::index_of`] of every other id and the stable-id order of [`System::snapshot`] are
//! unchanged. The remaining particles keep their internal order (a monotone renumbering), so
//! the sorted pair list stays sorted after dropping the removed particles' pairs; the
//! neighbour list is then rebuilt at once with the remaining histories carried over. Every
//! step of the removal is serial or a deterministic parallel map, so results stay bitwise
//! independent of the thread count, and the state after a removal checkpoints and restores
//! like any other.

use super::System;
use crate::contact::{NormalForce, RollingResistance};
use crate::detection::grid::Grid;
use crate::detection::verlet::{PairList, Partition};
use crate::error::{DemError, Result};

/// Entry of the id table for an id whose particle was removed.
pub(crate) const REMOVED: u32 = u32::MAX;

impl<N: NormalForce, R: RollingResistance> System<N, R> {
    /// Whether the particle with stable id `id` is (still) in the system.
    pub fn contains(&self, id: u64) -> bool {
        self.index_of_id
            .get(id as usize)
            .is_some_and(|&k| k != REMOVED)
    }

    /// Number of stable ids issued so far (particles in the system plus removed ones).
    pub fn id_count(&self) -> usize {
        self.index_of_id.len()
    }

    /// Removes the particles with stable ids `ids` (free or wall; in any order, duplicates
    /// allowed) with their contact histories and plane-contact memories, and rebuilds the
    /// neighbour list. The other particles keep their ids and their state.
    ///
    /// The forces of the last evaluation are kept: on the first half kick after the
    /// removal, the remaining particles still feel the removed ones' contacts once, as if
    /// these had left half a step later. The energy the removed particles carry out
    /// (kinetic, rotational, gravitational, elastic of their contacts) leaves the energy
    /// budget, so [`crate::observe::Energy::dissipated`] does not jump.
    ///
    /// Errors: an id that was never issued or was already removed, or a removal that would
    /// leave no particle (the system is then unchanged).
    pub fn remove_particles(&mut self, ids: &[u64]) -> Result<()> {
        let n = self.p.len();
        let mut drop = vec![false; n];
        for &id in ids {
            if !self.contains(id) {
                return Err(DemError::InvalidParameter {
                    field: "remove_particles id".into(),
                    value: id.to_string(),
                    allowed: format!(
                        "the stable id of a particle in the system (ids issued: 0..{})",
                        self.index_of_id.len()
                    ),
                });
            }
            drop[self.index_of_id[id as usize] as usize] = true;
        }
        let kept: Vec<u32> = (0..n as u32).filter(|&k| !drop[k as usize]).collect();
        if kept.len() == n {
            return Ok(());
        }
        if kept.is_empty() {
            return Err(DemError::InvalidParameter {
                field: "remove_particles ids".into(),
                value: format!("{} ids", ids.len()),
                allowed: "at least one particle left in the system".into(),
            });
        }
        let e_before = self.mechanical_energy();
        for (k, _) in drop.iter().enumerate().filter(|(_, d)| **d) {
            self.index_of_id[self.p.id[k] as usize] = REMOVED;
        }
        // new index of each old one (kept particles only)
        let mut new_of_old = vec![REMOVED; n];
        for (a, &o) in kept.iter().enumerate() {
            new_of_old[o as usize] = a as u32;
        }
        self.p.permute(&kept);
        self.ref_pos = kept.iter().map(|&o| self.ref_pos[o as usize]).collect();
        let np = self.planes.len();
        if np > 0 {
            self.plane_spring = plane_rows(&self.plane_spring, &kept, np);
            if !self.plane_plastic.is_empty() {
                self.plane_plastic = plane_rows(&self.plane_plastic, &kept, np);
            }
        }
        let mut old_mc = std::mem::take(&mut self.mesh_contacts);
        self.mesh_contacts = kept
            .iter()
            .map(|&o| std::mem::take(&mut old_mc[o as usize]))
            .collect();
        for (k, &id) in self.p.id.iter().enumerate() {
            self.index_of_id[id as usize] = k as u32;
        }
        // the old list without the removed particles' pairs, in the new indices: the
        // renumbering is monotone, so it stays sorted by (i, j)
        let old = std::mem::take(&mut self.list);
        let m = kept.len();
        let plastic = !old.plastic.is_empty();
        let mut list = PairList::default();
        let mut row_start = vec![0u32; m + 1];
        for q in 0..old.len() {
            let (a, b) = (new_of_old[old.i[q] as usize], new_of_old[old.j[q] as usize]);
            if a == REMOVED || b == REMOVED {
                continue;
            }
            list.i.push(a);
            list.j.push(b);
            list.shift.push(old.shift[q]);
            list.spring.push(old.spring[q]);
            if plastic {
                list.plastic.push(old.plastic[q]);
            }
            row_start[a as usize + 1] += 1;
        }
        for k in 0..m {
            row_start[k + 1] += row_start[k];
        }
        list.row_start = row_start;
        self.list = list;
        self.n_free = self.p.free_count();
        self.grid = Grid::new(&self.sbox, &self.p.radius, self.params.skin);
        self.partition = Partition::default();
        self.cross_buf.clear();
        self.block_work.clear();
        self.rebuild();
        self.initial_energy -= e_before - self.mechanical_energy();
        Ok(())
    }
}

/// The rows (`np` entries per particle) of the `kept` particles, in order.
pub(crate) fn plane_rows<T: Copy>(v: &[T], kept: &[u32], np: usize) -> Vec<T> {
    // allocated at its exact size: a `collect` of the flattened rows cannot know the length
    // and grows by doubling (up to twice the bytes, kept for the whole run)
    let mut out = Vec::with_capacity(kept.len() * np);
    for &o in kept {
        out.extend_from_slice(&v[o as usize * np..(o as usize + 1) * np]);
    }
    out
}
