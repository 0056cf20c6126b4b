//! Multi-level cell grids (cell lists).
//!
//! Particles are sorted into levels by radius (level `l` holds radii in
//! `[r_min 2^l, r_min 2^(l+1))`); each level has its own grid with cells at least
//! `2 r_max(l) + skin` wide. A pair of the same level is found in the 27 cells around a
//! particle; a larger particle finds its smaller partners in the cells of the smaller level's
//! grid within its reach (after Ogarko & Luding 2012, who search from the smaller side). The
//! cost stays O(N) for any size ratio (14 mm spheres and 1 mm wall particles do not make the
//! small ones share huge cells).
//! Cells are filled by a counting sort; only non-empty cells are visited (the seed's modified
//! NBS loop, sec. 2.2.3).

use crate::boundary::SimBox;
use nalgebra::Vector3;

/// One grid level.
#[derive(Debug, Clone, Default)]
pub(crate) struct Level {
    /// Number of cells per axis.
    pub dims: [usize; 3],
    /// Cell width per axis [m].
    pub width: [f64; 3],
    /// Largest radius in the level [m].
    pub r_max: f64,
    /// Start of each cell's items in `items` (len = cells + 1).
    pub start: Vec<u32>,
    /// Particle indices sorted by cell.
    pub items: Vec<u32>,
    /// Indices of the non-empty cells, ascending.
    pub nonempty: Vec<u32>,
}

impl Level {
    fn new(sbox: &SimBox, cell_min: f64, r_max: f64) -> Self {
        let l = sbox.lengths();
        let mut dims = [1usize; 3];
        let mut width = [0.0; 3];
        for k in 0..3 {
            // cap the cell count so huge boxes of few particles stay cheap
            let n = ((l[k] / cell_min).floor() as usize).clamp(1, 1 << 10);
            dims[k] = n;
            width[k] = l[k] / n as f64;
        }
        Self {
            dims,
            width,
            r_max,
            ..Default::default()
        }
    }

    /// Cell coordinates of `x`, clamped to the grid (positions are wrapped into the box along
    /// periodic axes before the grid is used, so clamping only absorbs round-off there).
    #[inline(always)]
    pub fn coords(&self, sbox: &SimBox, x: &Vector3<f64>) -> [usize; 3] {
        let mut c = [0usize; 3];
        for k in 0..3 {
            let f = ((x[k] - sbox.lo[k]) / self.width[k]).floor();
            let n = self.dims[k] as i64;
            c[k] = (f as i64).clamp(0, n - 1) as usize;
        }
        c
    }

    /// Whether every periodic axis has at least 3 cells, so that each cell of a stencil is
    /// one definite periodic image (see [`Level::stencil`]).
    pub fn images_exact(&self, sbox: &SimBox) -> bool {
        (0..3).all(|k| !sbox.periodic[k] || self.dims[k] >= 3)
    }

    /// Linear cell index (x slowest, so contiguous index ranges are slabs in x).
    #[inline(always)]
    pub fn linear(&self, c: [usize; 3]) -> usize {
        (c[0] * self.dims[1] + c[1]) * self.dims[2] + c[2]
    }

    /// Number of cells.
    pub fn n_cells(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }

    /// The distinct cells adjacent to (and including) cell `c`, with the periodic image
    /// shift index of each (`(s_x+1)*9 + (s_y+1)*3 + (s_z+1)`, `s = -1` when the neighbour
    /// cell was reached by wrapping below 0, `+1` above `n - 1`; exact only when
    /// [`Level::images_exact`]); returns how many were written.
    #[inline]
    pub fn stencil(
        &self,
        sbox: &SimBox,
        c: [usize; 3],
        out: &mut [u32; 27],
        shift: &mut [u8; 27],
    ) -> usize {
        let mut axis: [[(usize, u8); 3]; 3] = [[(0, 1); 3]; 3];
        let mut na = [0usize; 3];
        for k in 0..3 {
            let n = self.dims[k] as i64;
            let mut m = 0;
            for o in -1i64..=1 {
                let v = c[k] as i64 + o;
                let (w, s) = if sbox.periodic[k] {
                    (
                        v.rem_euclid(n),
                        if v < 0 {
                            0u8
                        } else if v >= n {
                            2
                        } else {
                            1
                        },
                    )
                } else if v < 0 || v >= n {
                    continue;
                } else {
                    (v, 1)
                };
                let w = w as usize;
                if !axis[k][..m].iter().any(|e| e.0 == w) {
                    axis[k][m] = (w, s);
                    m += 1;
                }
            }
            na[k] = m;
        }
        let mut cnt = 0;
        for &(a, sa) in &axis[0][..na[0]] {
            for &(b, sb) in &axis[1][..na[1]] {
                for &(cc, sc) in &axis[2][..na[2]] {
                    out[cnt] = self.linear([a, b, cc]) as u32;
                    shift[cnt] = sa * 9 + sb * 3 + sc;
                    cnt += 1;
                }
            }
        }
        cnt
    }

    /// Items of cell `cell`.
    #[inline(always)]
    pub fn cell_items(&self, cell: u32) -> &[u32] {
        let c = cell as usize;
        &self.items[self.start[c] as usize..self.start[c + 1] as usize]
    }
}

/// All grid levels and the level of each particle.
#[derive(Debug, Clone, Default)]
pub(crate) struct Grid {
    /// Levels, small to large radii.
    pub levels: Vec<Level>,
    /// Level of each particle.
    pub level_of: Vec<u8>,
}

impl Grid {
    /// Assigns levels from the radii and sizes the grids for skin `skin`.
    pub fn new(sbox: &SimBox, radius: &[f64], skin: f64) -> Self {
        let r_min = radius.iter().cloned().fold(f64::INFINITY, f64::min);
        let mut level_of = Vec::with_capacity(radius.len());
        let mut r_max: Vec<f64> = Vec::new();
        for &r in radius {
            let l = ((r / r_min).log2().floor().max(0.0) as usize).min(15);
            if r_max.len() <= l {
                r_max.resize(l + 1, 0.0);
            }
            r_max[l] = r_max[l].max(r);
            level_of.push(l as u8);
        }
        // drop empty levels, renumber
        let mut remap = vec![0u8; r_max.len()];
        let mut levels = Vec::new();
        for (l, &rm) in r_max.iter().enumerate() {
            if rm > 0.0 {
                remap[l] = levels.len() as u8;
                levels.push(Level::new(sbox, 2.0 * rm + skin, rm));
            }
        }
        for l in &mut level_of {
            *l = remap[*l as usize];
        }
        Self { levels, level_of }
    }

    /// Largest interaction distance (two largest radii plus skin) [m].
    pub fn max_cutoff(&self, skin: f64) -> f64 {
        self.levels.last().map_or(0.0, |l| 2.0 * l.r_max + skin)
    }

    /// Fills every level's cells with its particles (counting sort, deterministic).
    pub fn fill(&mut self, sbox: &SimBox, pos: &[Vector3<f64>]) {
        for (li, level) in self.levels.iter_mut().enumerate() {
            let nc = level.n_cells();
            let mut count = vec![0u32; nc + 1];
            let mut cell_of = Vec::new();
            for (k, x) in pos.iter().enumerate() {
                if self.level_of[k] as usize == li {
                    let c = level.linear(level.coords(sbox, x));
                    count[c + 1] += 1;
                    cell_of.push((k as u32, c as u32));
                }
            }
            for c in 0..nc {
                count[c + 1] += count[c];
            }
            let mut fill = count.clone();
            let mut items = vec![0u32; cell_of.len()];
            for &(k, c) in &cell_of {
                items[fill[c as usize] as usize] = k;
                fill[c as usize] += 1;
            }
            level.nonempty = (0..nc as u32)
                .filter(|&c| count[c as usize + 1] > count[c as usize])
                .collect();
            level.start = count;
            level.items = items;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn size_ratio_fourteen_gets_its_own_levels() {
        let sbox = SimBox::new([0.0; 3], [0.1; 3], [true; 3]);
        let radius = [5e-4, 5e-4, 7e-3, 7e-3, 5e-4];
        let g = Grid::new(&sbox, &radius, 2.5e-4);
        assert_eq!(g.levels.len(), 2);
        assert_eq!(g.level_of, vec![0, 0, 1, 1, 0]);
        // small particles live in cells sized for them, not for the 14 mm spheres
        assert!(g.levels[0].width[0] < 2.0 * (2.0 * 5e-4 + 2.5e-4));
        assert!(g.levels[1].width[0] >= 2.0 * 7e-3 + 2.5e-4);
    }

    #[test]
    fn stencil_dedupes_short_periodic_axes() {
        let sbox = SimBox::new([0.0; 3], [0.01, 0.004, 0.01], [true, true, false]);
        let mut g = Grid::new(&sbox, &[1e-3], 1e-4);
        g.fill(&sbox, &[Vector3::new(0.005, 0.002, 0.0)]);
        let l = &g.levels[0];
        assert_eq!(l.dims[1], 1);
        let mut st = [0u32; 27];
        let mut sh = [0u8; 27];
        let n = l.stencil(&sbox, [0, 0, 0], &mut st, &mut sh);
        assert!(!l.images_exact(&sbox));
        // x: 3 distinct (periodic), y: 1 (single cell), z: 2 (non-periodic edge)
        assert_eq!(n, 6);
        let mut v = st[..n].to_vec();
        v.sort_unstable();
        v.dedup();
        assert_eq!(v.len(), n);
    }
}
