//! The geometry of the decomposition (no messages): the processor grid, which rank owns a
//! position, and which ranks need a sphere as a ghost (halo) copy.

use crate::boundary::SimBox;
use crate::error::{DemError, Result};
use nalgebra::Vector3;

type V3 = Vector3<f64>;

/// Relative slack of the halo test: the cell boundaries of [`Layout::owner`] and of the
/// distance test are computed in two ways, so a sphere a rounding error outside its cell must
/// still see its partners (an extra ghost is harmless).
const HALO_SLACK: f64 = 1e-9;

/// How the ranks split the box: `dims[k]` sub-domains along axis `k`, rank
/// `r = cx + dims[0] (cy + dims[1] cz)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ProcGrid {
    /// Sub-domains per axis.
    pub dims: [usize; 3],
}

impl ProcGrid {
    /// Number of ranks of the grid.
    pub fn ranks(&self) -> usize {
        self.dims.iter().product()
    }

    /// The grid chosen from the box like LAMMPS' `processors * * 1`: `nranks = px py`,
    /// `pz = 1`, the factorisation with the least sub-domain surface (halo volume), among those
    /// whose sub-domains are at least `halo` wide along every split axis; ties go to the
    /// smaller `px`.
    pub fn choose(sbox: &SimBox, nranks: usize, halo: f64) -> Result<Self> {
        if nranks == 0 {
            return Err(decomposition("the run has 0 ranks".into()));
        }
        let l = sbox.lengths();
        let mut best: Option<(f64, ProcGrid)> = None;
        for px in 1..=nranks {
            if !nranks.is_multiple_of(px) {
                continue;
            }
            let g = ProcGrid {
                dims: [px, nranks / px, 1],
            };
            if g.thin_axis(sbox, halo).is_some() {
                continue;
            }
            let w = [l[0] / px as f64, l[1] / (nranks / px) as f64, l[2]];
            let area = w[0] * w[1] + w[1] * w[2] + w[0] * w[2];
            if best.is_none_or(|(a, _)| area < a) {
                best = Some((area, g));
            }
        }
        best.map(|b| b.1).ok_or_else(|| {
            let most = |k: usize| ((l[k] / halo).floor() as usize).max(1);
            decomposition(format!(
                "{nranks} ranks cannot split the box in x and y into sub-domains at least as wide \
                 as the contact cut-off {halo:e} m (2 r_max + skin): at most {} x {} = {} ranks fit \
                 (box {:e} x {:e} m)",
                most(0),
                most(1),
                most(0) * most(1),
                l[0],
                l[1]
            ))
        })
    }

    /// A given grid, checked against the rank count and the cut-off.
    pub fn given(dims: [usize; 3], sbox: &SimBox, nranks: usize, halo: f64) -> Result<Self> {
        let g = ProcGrid { dims };
        if dims.contains(&0) {
            return Err(decomposition(format!(
                "processor grid {} x {} x {}: every count must be >= 1",
                dims[0], dims[1], dims[2]
            )));
        }
        if g.ranks() != nranks {
            return Err(decomposition(format!(
                "processor grid {} x {} x {} has {} sub-domains, the run has {nranks} ranks \
                 (the product must equal the rank count)",
                dims[0],
                dims[1],
                dims[2],
                g.ranks()
            )));
        }
        if let Some((k, w)) = g.thin_axis(sbox, halo) {
            return Err(decomposition(format!(
                "processor grid {} x {} x {}: sub-domains along {} are {w:e} m wide, thinner \
                 than the contact cut-off {halo:e} m (2 r_max + skin); at most {} ranks fit \
                 along that axis",
                dims[0],
                dims[1],
                dims[2],
                ["x", "y", "z"][k],
                ((sbox.lengths()[k] / halo).floor() as usize).max(1)
            )));
        }
        Ok(g)
    }

    /// The first split axis whose sub-domains are thinner than `halo`, with their width.
    fn thin_axis(&self, sbox: &SimBox, halo: f64) -> Option<(usize, f64)> {
        let l = sbox.lengths();
        (0..3)
            .filter(|&k| self.dims[k] > 1)
            .map(|k| (k, l[k] / self.dims[k] as f64))
            .find(|&(_, w)| w < halo)
    }
}

/// The decomposition of a box over a processor grid with a halo width.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// The processor grid.
    pub grid: ProcGrid,
    /// The (global) box.
    pub sbox: SimBox,
    /// Halo width: the largest interaction distance `2 r_max + skin` [m].
    pub halo: f64,
    width: [f64; 3],
}

impl Layout {
    /// The layout of `grid` over `sbox` with halo `halo` (checked by [`ProcGrid::given`] or
    /// chosen by [`ProcGrid::choose`]).
    pub fn new(grid: ProcGrid, sbox: SimBox, halo: f64) -> Self {
        let l = sbox.lengths();
        let width = [0, 1, 2].map(|k| l[k] / grid.dims[k] as f64);
        Self {
            grid,
            sbox,
            halo,
            width,
        }
    }

    /// Grid coordinates of rank `r`.
    pub fn coords(&self, r: usize) -> [usize; 3] {
        let d = self.grid.dims;
        [r % d[0], (r / d[0]) % d[1], r / (d[0] * d[1])]
    }

    /// Rank of grid coordinates `c`.
    pub fn rank_of(&self, c: [usize; 3]) -> usize {
        let d = self.grid.dims;
        c[0] + d[0] * (c[1] + d[1] * c[2])
    }

    /// The rank that owns a sphere at (wrapped) position `x`: the sub-domain containing it;
    /// along non-periodic axes the outer sub-domains extend to infinity (wall particles may
    /// sit outside the box).
    pub fn owner(&self, x: &V3) -> usize {
        let mut c = [0usize; 3];
        for k in 0..3 {
            let f = ((x[k] - self.sbox.lo[k]) / self.width[k]).floor();
            c[k] = (f as i64).clamp(0, self.grid.dims[k] as i64 - 1) as usize;
        }
        self.rank_of(c)
    }

    /// Bounds of sub-domain `c` along axis `k` (infinite at the outer faces of non-periodic
    /// axes).
    fn bounds(&self, k: usize, c: usize) -> (f64, f64) {
        let lo = self.sbox.lo[k] + c as f64 * self.width[k];
        let hi = self.sbox.lo[k] + (c + 1) as f64 * self.width[k];
        if self.sbox.periodic[k] {
            (lo, hi)
        } else {
            (
                if c == 0 { f64::NEG_INFINITY } else { lo },
                if c + 1 == self.grid.dims[k] {
                    f64::INFINITY
                } else {
                    hi
                },
            )
        }
    }

    /// Distance from `x` to the sub-domain of rank `r`, through the nearest periodic image.
    pub fn distance(&self, r: usize, x: &V3) -> f64 {
        let c = self.coords(r);
        let l = self.sbox.lengths();
        let mut d2 = 0.0;
        for k in 0..3 {
            let (a, b) = self.bounds(k, c[k]);
            let gap = |y: f64| (a - y).max(y - b).max(0.0);
            let mut g = gap(x[k]);
            if self.sbox.periodic[k] {
                g = g.min(gap(x[k] + l[k])).min(gap(x[k] - l[k]));
            }
            d2 += g * g;
        }
        d2.sqrt()
    }

    /// The ranks other than the owner that need a sphere at `x` as a ghost: those whose
    /// sub-domain is within the halo width (the owner's grid neighbours, periodic wrap
    /// included), ascending, each once.
    pub fn ghost_ranks(&self, x: &V3, out: &mut Vec<usize>) {
        out.clear();
        let o = self.owner(x);
        let oc = self.coords(o);
        let d = self.grid.dims;
        let reach = self.halo * (1.0 + HALO_SLACK);
        // sub-domains are at least a halo wide, so only the 3^3 grid neighbours qualify
        let axis = |k: usize| -> Vec<usize> {
            let n = d[k] as i64;
            let mut v: Vec<usize> = (-1i64..=1)
                .filter_map(|s| {
                    let c = oc[k] as i64 + s;
                    if self.sbox.periodic[k] {
                        Some(c.rem_euclid(n) as usize)
                    } else if (0..n).contains(&c) {
                        Some(c as usize)
                    } else {
                        None
                    }
                })
                .collect();
            v.sort_unstable();
            v.dedup();
            v
        };
        let (ax, ay, az) = (axis(0), axis(1), axis(2));
        for &cz in &az {
            for &cy in &ay {
                for &cx in &ax {
                    let r = self.rank_of([cx, cy, cz]);
                    if r != o && self.distance(r, x) <= reach {
                        out.push(r);
                    }
                }
            }
        }
        out.sort_unstable();
    }
}

pub(crate) fn decomposition(reason: String) -> DemError {
    DemError::Decomposition { reason }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chute_box() -> SimBox {
        // a periodic chute: long in x, wide in y, open in z
        SimBox::new([0.0; 3], [0.08, 0.02, 0.05], [true, true, false])
    }

    #[test]
    fn choose_splits_the_long_axis_first() {
        let b = chute_box();
        assert_eq!(ProcGrid::choose(&b, 1, 0.005).unwrap().dims, [1, 1, 1]);
        assert_eq!(ProcGrid::choose(&b, 2, 0.005).unwrap().dims, [2, 1, 1]);
        assert_eq!(ProcGrid::choose(&b, 4, 0.005).unwrap().dims, [4, 1, 1]);
        // 8 x 1 (10 x 20 mm) and 4 x 2 (20 x 10 mm) tie at 1,700 mm^2: the smaller px wins;
        // 2 x 4 (40 x 5 mm) has more surface
        assert_eq!(ProcGrid::choose(&b, 8, 0.005).unwrap().dims, [4, 2, 1]);
        // a cube splits evenly
        let c = SimBox::new([0.0; 3], [0.1; 3], [true; 3]);
        assert_eq!(ProcGrid::choose(&c, 4, 0.01).unwrap().dims, [2, 2, 1]);
    }

    #[test]
    fn choose_respects_the_cut_off() {
        let b = chute_box();
        // halo 15 mm: y (20 mm) cannot be split, x fits 5 slabs
        assert_eq!(ProcGrid::choose(&b, 4, 0.015).unwrap().dims, [4, 1, 1]);
        let e = ProcGrid::choose(&b, 6, 0.015).unwrap_err().to_string();
        assert!(e.contains("at most 5 x 1 = 5 ranks"), "{e}");
        let e = ProcGrid::choose(&b, 0, 0.015).unwrap_err().to_string();
        assert!(e.contains("0 ranks"), "{e}");
    }

    #[test]
    fn given_grids_are_checked() {
        let b = chute_box();
        assert!(ProcGrid::given([2, 2, 1], &b, 4, 0.005).is_ok());
        let e = ProcGrid::given([2, 2, 1], &b, 3, 0.005)
            .unwrap_err()
            .to_string();
        assert!(e.contains("has 4 sub-domains, the run has 3 ranks"), "{e}");
        let e = ProcGrid::given([1, 4, 1], &b, 4, 0.006)
            .unwrap_err()
            .to_string();
        assert!(e.contains("along y are 5e-3 m wide"), "{e}");
        assert!(e.contains("at most 3 ranks"), "{e}");
        let e = ProcGrid::given([0, 4, 1], &b, 0, 0.006)
            .unwrap_err()
            .to_string();
        assert!(e.contains(">= 1"), "{e}");
    }

    #[test]
    fn ownership_tiles_the_box() {
        let b = chute_box();
        let lay = Layout::new(ProcGrid { dims: [4, 2, 1] }, b, 0.004);
        assert_eq!(lay.owner(&V3::new(0.001, 0.001, 0.01)), 0);
        assert_eq!(lay.owner(&V3::new(0.021, 0.001, 0.01)), 1);
        assert_eq!(lay.owner(&V3::new(0.079, 0.019, 0.01)), 7);
        // outside the box along the open axis: clamped (wall particles below the floor)
        assert_eq!(lay.owner(&V3::new(0.041, 0.011, -0.01)), 6);
        for r in 0..8 {
            assert_eq!(lay.rank_of(lay.coords(r)), r);
        }
    }

    #[test]
    fn halo_selection_with_periodic_shifts() {
        let b = chute_box();
        let lay = Layout::new(ProcGrid { dims: [4, 2, 1] }, b, 0.004);
        let mut out = Vec::new();
        // deep inside sub-domain 1 (x in [20, 40) mm, y in [0, 10) mm): no ghost
        lay.ghost_ranks(&V3::new(0.03, 0.005, 0.01), &mut out);
        assert!(out.is_empty(), "{out:?}");
        // near x = 20 mm: a ghost of sub-domain 0 only
        lay.ghost_ranks(&V3::new(0.021, 0.005, 0.01), &mut out);
        assert_eq!(out, [0]);
        // near x = 0 (periodic): a ghost of the last slab (rank 3), through the image
        lay.ghost_ranks(&V3::new(0.001, 0.005, 0.01), &mut out);
        assert_eq!(out, [3]);
        assert!((lay.distance(3, &V3::new(0.001, 0.005, 0.01)) - 0.001).abs() < 1e-12);
        // a corner: x near 0, y near 0 (both periodic): ranks 3, 4, 7 (its neighbours
        // across each face and the diagonal one)
        lay.ghost_ranks(&V3::new(0.001, 0.001, 0.01), &mut out);
        assert_eq!(out, [3, 4, 7]);
        // the diagonal is a Euclidean test: 3 mm in x and y is 4.2 mm away, outside
        lay.ghost_ranks(&V3::new(0.003, 0.003, 0.01), &mut out);
        assert_eq!(out, [3, 4]);
        // two sub-domains along a periodic axis: both faces lead to the same rank, once
        let two = Layout::new(ProcGrid { dims: [2, 1, 1] }, b, 0.004);
        two.ghost_ranks(&V3::new(0.001, 0.01, 0.01), &mut out);
        assert_eq!(out, [1]);
        two.ghost_ranks(&V3::new(0.079, 0.01, 0.01), &mut out);
        assert_eq!(out, [0]);
        // a non-periodic axis has no wrap: z split in two, a sphere at the floor is not a
        // ghost of the top half
        let zsplit = Layout::new(ProcGrid { dims: [1, 1, 2] }, b, 0.004);
        zsplit.ghost_ranks(&V3::new(0.01, 0.01, 0.001), &mut out);
        assert!(out.is_empty(), "{out:?}");
        zsplit.ghost_ranks(&V3::new(0.01, 0.01, 0.024), &mut out);
        assert_eq!(out, [1]);
    }
}
