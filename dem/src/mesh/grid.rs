//! Broad phase of the mesh contacts: a static uniform grid over the mesh's bounding box in
//! its reference frame, each cell listing the triangles whose bounding box meets it. Built
//! once; queries are read-only, so any number of threads may share it, and their answers
//! (sorted triangle indices) do not depend on the order of anything.

use super::geometry::Triangle;
use nalgebra::Vector3;

type V3 = Vector3<f64>;

/// The triangle grid (compressed rows: `start[c]..start[c + 1]` of `items` for cell `c`).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct TriGrid {
    lo: V3,
    hi: V3,
    cell: f64,
    dims: [usize; 3],
    start: Vec<u32>,
    items: Vec<u32>,
}

impl TriGrid {
    /// Heap bytes of the grid (allocated capacity).
    pub fn heap_bytes(&self) -> usize {
        crate::system::heap_bytes(&self.start) + crate::system::heap_bytes(&self.items)
    }

    /// The grid of `tris` (at least one). The cell side is the mean largest bounding-box
    /// extent of the triangles, enlarged until the grid has at most `8 n + 64` cells.
    pub fn new(tris: &[Triangle]) -> Self {
        let boxes: Vec<(V3, V3)> = tris.iter().map(|t| t.aabb()).collect();
        let mut lo = boxes[0].0;
        let mut hi = boxes[0].1;
        let mut ext = 0.0;
        for (a, b) in &boxes {
            lo = lo.inf(a);
            hi = hi.sup(b);
            ext += (b - a).max();
        }
        let span = hi - lo;
        let mut cell = (ext / boxes.len() as f64)
            .max(1e-12 * span.max())
            .max(f64::MIN_POSITIVE);
        let max_cells = 8 * tris.len() + 64;
        let dims_of = |c: f64| -> [usize; 3] {
            [0, 1, 2].map(|ax| ((span[ax] / c).ceil() as usize).clamp(1, 1 << 20))
        };
        let mut dims = dims_of(cell);
        while dims.iter().product::<usize>() > max_cells {
            cell *= 1.5;
            dims = dims_of(cell);
        }
        let n_cells = dims.iter().product::<usize>();
        let mut g = Self {
            lo,
            hi,
            cell,
            dims,
            start: Vec::new(),
            items: Vec::new(),
        };
        // counting pass, then fill: each cell's triangles in increasing index order
        let mut count = vec![0u32; n_cells + 1];
        for (a, b) in &boxes {
            let (c0, c1) = g.range(*a, *b);
            for z in c0[2]..=c1[2] {
                for y in c0[1]..=c1[1] {
                    for x in c0[0]..=c1[0] {
                        count[g.linear([x, y, z]) + 1] += 1;
                    }
                }
            }
        }
        for c in 0..n_cells {
            count[c + 1] += count[c];
        }
        let mut fill = count.clone();
        let mut items = vec![0u32; count[n_cells] as usize];
        for (k, (a, b)) in boxes.iter().enumerate() {
            let (c0, c1) = g.range(*a, *b);
            for z in c0[2]..=c1[2] {
                for y in c0[1]..=c1[1] {
                    for x in c0[0]..=c1[0] {
                        let c = g.linear([x, y, z]);
                        items[fill[c] as usize] = k as u32;
                        fill[c] += 1;
                    }
                }
            }
        }
        g.start = count;
        g.items = items;
        g
    }

    fn linear(&self, c: [usize; 3]) -> usize {
        (c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]
    }

    /// The cell coordinates (inclusive) spanned by the box `a..b`, clamped to the grid.
    fn range(&self, a: V3, b: V3) -> ([usize; 3], [usize; 3]) {
        let f = |v: f64, ax: usize| -> usize {
            let c = ((v - self.lo[ax]) / self.cell).floor();
            if c <= 0.0 {
                0
            } else {
                (c as usize).min(self.dims[ax] - 1)
            }
        };
        (
            [0, 1, 2].map(|ax| f(a[ax], ax)),
            [0, 1, 2].map(|ax| f(b[ax], ax)),
        )
    }

    /// Appends to `out` the triangles listed in the cells met by the cube of half side `r`
    /// about `x`, sorted and without repeats (nothing when the cube misses the mesh's box).
    pub fn query(&self, x: V3, r: f64, out: &mut Vec<u32>) {
        let (a, b) = (x.add_scalar(-r), x.add_scalar(r));
        if (0..3).any(|ax| b[ax] < self.lo[ax] || a[ax] > self.hi[ax]) {
            return;
        }
        let first = out.len();
        let (c0, c1) = self.range(a, b);
        for z in c0[2]..=c1[2] {
            for y in c0[1]..=c1[1] {
                for xx in c0[0]..=c1[0] {
                    let c = self.linear([xx, y, z]);
                    out.extend_from_slice(
                        &self.items[self.start[c] as usize..self.start[c + 1] as usize],
                    );
                }
            }
        }
        out[first..].sort_unstable();
        let mut w = first;
        for k in first..out.len() {
            if k == first || out[k] != out[w - 1] {
                out[w] = out[k];
                w += 1;
            }
        }
        out.truncate(w);
    }
}
