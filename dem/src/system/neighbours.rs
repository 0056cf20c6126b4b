//! The neighbour-list rebuild: periodic wrapping, spatial reordering (every
//! `reorder_interval` builds), the cell grid and the Verlet list with histories carried over.

use super::System;
use super::remove::plane_rows;
use super::stages::Lap;
use crate::boundary::SimBox;
use crate::contact::{NormalForce, RollingResistance};
use crate::detection::grid::Grid;
use crate::detection::verlet::{self, Partition};
use crate::error::{DemError, Result, invalid};

/// The cell grid for `skin`, refused when the skin is not finite and positive or the
/// cut-off `2 R_max + skin` exceeds half of a periodic length (a sphere would meet its own
/// image twice).
pub(super) fn checked_grid(sbox: &SimBox, radius: &[f64], skin: f64) -> Result<Grid> {
    if !(skin.is_finite() && skin > 0.0) {
        return Err(invalid("skin", skin, "finite, > 0 m"));
    }
    let grid = Grid::new(sbox, radius, skin);
    let cutoff = grid.max_cutoff(skin);
    for ax in 0..3 {
        let l = sbox.hi[ax] - sbox.lo[ax];
        if sbox.periodic[ax] && l < 2.0 * cutoff {
            return Err(DemError::BoxTooSmall {
                axis: ax,
                length: l,
                cutoff,
            });
        }
    }
    Ok(grid)
}

impl<N: NormalForce, R: RollingResistance> System<N, R> {
    /// Sets the Verlet skin [m] (finite, > 0, and the cut-off `2 R_max + skin` at most half
    /// of every periodic length) and rebuilds the neighbour list with it now. The forces of
    /// the current state stay valid (the old list held every contact). The list order, hence
    /// the summation order of later steps, depends on the skin, so results do too (at the
    /// last bits); they stay bitwise independent of the thread count.
    pub fn set_skin(&mut self, skin: f64) -> Result<()> {
        let grid = checked_grid(&self.sbox, &self.p.radius, skin)?;
        self.params.skin = skin;
        self.grid = grid;
        self.rebuild();
        Ok(())
    }

    /// Wraps positions, reorders particles if due, rebuilds grid and neighbour list
    /// (carrying histories over) and the parallel partition.
    pub(crate) fn rebuild(&mut self) {
        let mut clock = Lap::start();
        let n = self.p.len();
        for k in 0..n {
            let (y, img) = self.sbox.wrap(self.p.position[k]);
            if img != [0, 0, 0] {
                self.p.position[k] = y;
                let im = &mut self.p.image[k];
                for ax in 0..3 {
                    im[ax] += img[ax];
                }
            }
        }
        let reorder = self.params.reorder_interval > 0
            && self.n_builds.is_multiple_of(self.params.reorder_interval);
        self.n_builds += 1;
        // the reordering applied (new index -> old index), if any
        let mut moved: Option<Vec<u32>> = None;
        if reorder {
            let level = &self.grid.levels[0];
            let mut keys: Vec<(u64, u32)> = (0..n)
                .map(|k| {
                    (
                        level.linear(level.coords(&self.sbox, &self.p.position[k])) as u64,
                        k as u32,
                    )
                })
                .collect();
            keys.sort_unstable();
            let perm: Vec<u32> = keys.iter().map(|e| e.1).collect();
            if perm.iter().enumerate().any(|(a, &b)| a as u32 != b) {
                self.p.permute(&perm);
                let np = self.planes.len();
                if np > 0 {
                    self.plane_spring = plane_rows(&self.plane_spring, &perm, np);
                    if !self.plane_plastic.is_empty() {
                        self.plane_plastic = plane_rows(&self.plane_plastic, &perm, np);
                    }
                }
                if !self.meshes.is_empty() {
                    let mut old = std::mem::take(&mut self.mesh_contacts);
                    self.mesh_contacts = perm
                        .iter()
                        .map(|&o| std::mem::take(&mut old[o as usize]))
                        .collect();
                }
                for k in 0..n {
                    self.index_of_id[self.p.id[k] as usize] = k as u32;
                }
                self.grid = Grid::new(&self.sbox, &self.p.radius, self.params.skin);
                moved = Some(perm);
            }
        }
        self.stage_times.wrap_reorder += clock.lap();
        self.grid.fill(&self.sbox, &self.p.position);
        self.stage_times.grid_fill += clock.lap();
        let pairs = verlet::find_pairs(
            &self.grid,
            &self.sbox,
            &self.p.position,
            &self.p.radius,
            &self.p.kind,
            self.params.skin,
        );
        self.stage_times.find_pairs += clock.lap();
        let old = std::mem::take(&mut self.list);
        self.list = verlet::build_list(
            n,
            &pairs,
            &old,
            moved.as_deref(),
            self.law.normal.keeps_memory(),
        );
        self.ref_pos.clone_from(&self.p.position);
        self.partition = Partition::default();
        self.stage_times.build_list += clock.lap();
    }
}
