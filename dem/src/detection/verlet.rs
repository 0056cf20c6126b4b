//! The Verlet (neighbour) list: a half list of pairs `(i, j)`, `i < j`, sorted by `(i, j)`,
//! stored CSR-like (rows by `i`), with the periodic image of each pair and the contact history
//! per entry. The list holds every pair closer than `R_i + R_j + skin` and is rebuilt when
//! two particles may have moved towards each other by `skin` since the last build (the
//! bound of `crate::system::displacement`); histories are carried over by merging the old
//! and the new sorted lists.

use super::grid::Grid;
use crate::boundary::SimBox;
use crate::contact::PlasticMemory;
use crate::particles::ParticleKind;
use nalgebra::Vector3;
use rayon::prelude::*;

/// The 27 image shifts `s * L` (s in {-1, 0, 1}^3), index `(s_x+1)*9 + (s_y+1)*3 + (s_z+1)`.
pub(crate) fn shift_table(sbox: &SimBox) -> [Vector3<f64>; 27] {
    let l = sbox.lengths();
    let mut t = [Vector3::zeros(); 27];
    for (idx, e) in t.iter_mut().enumerate() {
        let s = [
            (idx / 9) as f64 - 1.0,
            ((idx / 3) % 3) as f64 - 1.0,
            (idx % 3) as f64 - 1.0,
        ];
        *e = Vector3::new(s[0] * l[0], s[1] * l[1], s[2] * l[2]);
    }
    t
}

/// The neighbour list with its contact histories.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct PairList {
    /// First particle of each pair.
    pub i: Vec<u32>,
    /// Second particle of each pair (> i).
    pub j: Vec<u32>,
    /// Image shift index of each pair: `d = x_i - x_j - shift`.
    pub shift: Vec<u8>,
    /// Row starts: pairs of particle `k` as first are `row_start[k]..row_start[k+1]`.
    pub row_start: Vec<u32>,
    /// Tangential spring force on i per pair [N] (zero: no contact).
    pub spring: Vec<Vector3<f64>>,
    /// Plastic memory per pair (empty unless the plastic model is used).
    pub plastic: Vec<PlasticMemory>,
}

impl PairList {
    /// Number of pairs.
    pub fn len(&self) -> usize {
        self.i.len()
    }
}

/// Minimum-image separation `x_a - x_b`: squared distance and shift index.
#[inline(always)]
fn image(pa: &Vector3<f64>, pb: &Vector3<f64>, l: &Vector3<f64>, per: [bool; 3]) -> (f64, u8) {
    let mut d = pa - pb;
    let mut idx = 0usize;
    for k in 0..3 {
        let mut s = 0i32;
        if per[k] {
            if d[k] > 0.5 * l[k] {
                s = 1;
            } else if d[k] < -0.5 * l[k] {
                s = -1;
            }
            d[k] -= s as f64 * l[k];
        }
        idx = idx * 3 + (s + 1) as usize;
    }
    (d.norm_squared(), idx as u8)
}

/// Pairs as (sort key `i << 32 | j`, shift index).
type KeyedPairs = Vec<(u64, u8)>;

/// Visits every cell of `level` that meets the cube of half-width `reach` around `x`, with
/// the image of each visit: `img` is the shift index (as [`shift_table`]) under which the
/// cell's spheres are met, `x - x_j - shifts[img]` the separation of `x` from the image of
/// `x_j` near it (the convention of [`PairList::shift`] for the pair `(x, x_j)`). Along a periodic
/// axis with few cells a cell can be met once per image; the exact distance of each image
/// decides, and since every periodic length is at least twice the largest cut-off
/// ([`crate::system`] refuses a smaller box), at most one image of a pair is within reach.
/// Along a bounded axis the cube is clipped to the grid (positions there are inside the box).
#[inline]
fn cells_near(
    level: &super::grid::Level,
    sbox: &SimBox,
    x: &Vector3<f64>,
    reach: f64,
    mut visit: impl FnMut(u32, u8),
) {
    let n = level.dims.map(|d| d as i64);
    let mut range = [(0i64, 0i64); 3];
    for (k, r) in range.iter_mut().enumerate() {
        let a = ((x[k] - reach - sbox.lo[k]) / level.width[k]).floor() as i64;
        let b = ((x[k] + reach - sbox.lo[k]) / level.width[k]).floor() as i64;
        *r = if sbox.periodic[k] {
            (a, b)
        } else {
            (a.max(0), b.min(n[k] - 1))
        };
    }
    // a cell index `c` outside `0..n` along a periodic axis is cell `c mod n` seen through
    // the image `w = floor(c / n)`: its spheres are met at `x_j + w L`, the shift `S = w`
    let wrap = |c: i64, n: i64| (c.rem_euclid(n) as usize, (1 + c.div_euclid(n)) as u8);
    for cx in range[0].0..=range[0].1 {
        let (ix, sx) = wrap(cx, n[0]);
        for cy in range[1].0..=range[1].1 {
            let (iy, sy) = wrap(cy, n[1]);
            for cz in range[2].0..=range[2].1 {
                let (iz, sz) = wrap(cz, n[2]);
                visit(level.linear([ix, iy, iz]) as u32, sx * 9 + sy * 3 + sz);
            }
        }
    }
}

/// Particles per parallel task of the list build.
const BUILD_CHUNK: usize = 512;

/// Finds all pairs closer than `R_i + R_j + skin` (wall-wall pairs excluded), sorted by key.
///
/// Same-level pairs: the outer loop runs over particles in index order (after the spatial
/// reordering, that is cell by cell), each scanning the 27 cells around its own for partners
/// of larger index (cell items are sorted, so the scan starts after `i`); each particle's
/// partners are sorted, so the concatenation is sorted without a global sort. Cross-level
/// pairs are found from the larger particle in the cells of the smaller level's grid within
/// its reach ([`cells_near`]), sorted and merged in.
pub(crate) fn find_pairs(
    grid: &Grid,
    sbox: &SimBox,
    pos: &[Vector3<f64>],
    radius: &[f64],
    kind: &[ParticleKind],
    skin: f64,
) -> Vec<(u64, u8)> {
    let l = sbox.lengths();
    let per = sbox.periodic;
    let n = pos.len();
    let is_wall = |k: usize| matches!(kind[k], ParticleKind::Wall { .. });
    let shifts = shift_table(sbox);
    let chunks: Vec<(KeyedPairs, KeyedPairs)> = (0..n.div_ceil(BUILD_CHUNK))
        .into_par_iter()
        .map(|c| {
            let mut same: Vec<(u64, u8)> = Vec::with_capacity(BUILD_CHUNK * 8);
            let mut cross: Vec<(u64, u8)> = Vec::new();
            let mut row: Vec<(u32, u8)> = Vec::with_capacity(32);
            let mut st = [0u32; 27];
            let mut sh = [0u8; 27];
            let mut ns = 0usize;
            let mut exact = false;
            let mut last_cell = (usize::MAX, usize::MAX);
            for i in c * BUILD_CHUNK..((c + 1) * BUILD_CHUNK).min(n) {
                let li = grid.level_of[i] as usize;
                let level = &grid.levels[li];
                let cc = level.coords(sbox, &pos[i]);
                let cell = (li, level.linear(cc));
                if cell != last_cell {
                    ns = level.stencil(sbox, cc, &mut st, &mut sh);
                    exact = level.images_exact(sbox);
                    last_cell = cell;
                }
                let wi = is_wall(i);
                let ri = radius[i] + skin;
                let xi = pos[i];
                row.clear();
                for (&nc, &cs) in st[..ns].iter().zip(&sh[..ns]) {
                    let items = level.cell_items(nc);
                    let from = items.partition_point(|&j| j as usize <= i);
                    // each stencil cell is one periodic image when the grid is wide enough
                    let xs = xi - shifts[cs as usize];
                    for &ju in &items[from..] {
                        let j = ju as usize;
                        if wi && is_wall(j) {
                            continue;
                        }
                        let (d2, s) = if exact {
                            ((xs - pos[j]).norm_squared(), cs)
                        } else {
                            image(&xi, &pos[j], &l, per)
                        };
                        let cut = ri + radius[j];
                        if d2 < cut * cut {
                            row.push((ju, s));
                        }
                    }
                }
                row.sort_unstable_by_key(|e| e.0);
                same.extend(row.iter().map(|&(j, s)| (((i as u64) << 32) | j as u64, s)));
                // partners in smaller levels, found from the larger sphere: the cells of the
                // smaller level that meet the cube of half-width `r_i + r_max + skin` around
                // it (a few dozen cells of one or two small spheres each, where the larger
                // level's 27 cells around a small sphere held mostly spheres out of reach)
                for small in &grid.levels[..li] {
                    let reach = ri + small.r_max;
                    cells_near(small, sbox, &xi, reach, |cell, img| {
                        // the small spheres' image `x_j + shifts[img]` near `x_i`
                        let xs = xi - shifts[img as usize];
                        for &ju in small.cell_items(cell) {
                            let j = ju as usize;
                            if wi && is_wall(j) {
                                continue;
                            }
                            let d2 = (xs - pos[j]).norm_squared();
                            let cut = ri + radius[j];
                            if d2 < cut * cut {
                                // d = x_i - x_j - shift with `img` for (i, j); reversed for (j, i)
                                if i < j {
                                    cross.push((((i as u64) << 32) | j as u64, img));
                                } else {
                                    cross.push((((j as u64) << 32) | i as u64, 26 - img));
                                }
                            }
                        }
                    });
                }
            }
            (same, cross)
        })
        .collect();
    let total: usize = chunks.iter().map(|c| c.0.len()).sum();
    let mut same = Vec::with_capacity(total);
    let mut cross = Vec::new();
    for (a, b) in chunks {
        same.extend(a);
        cross.extend(b);
    }
    if cross.is_empty() {
        return same;
    }
    cross.par_sort_unstable_by_key(|p| p.0);
    // merge the two sorted lists (keys are unique: a pair is same-level or cross-level)
    let mut out = Vec::with_capacity(same.len() + cross.len());
    let (mut a, mut b) = (0, 0);
    while a < same.len() || b < cross.len() {
        if b == cross.len() || (a < same.len() && same[a].0 < cross[b].0) {
            out.push(same[a]);
            a += 1;
        } else {
            out.push(cross[b]);
            b += 1;
        }
    }
    out
}

/// Builds the new list from sorted `pairs`, carrying over the histories of `old` (whose
/// particles were reordered by `perm`, new index -> old index, since it was built). Every
/// new pair looks its history up in its own row of the old list, so the build is parallel
/// over pairs and its result does not depend on the thread count.
pub(crate) fn build_list(
    n: usize,
    pairs: &[(u64, u8)],
    old: &PairList,
    perm: Option<&[u32]>,
    plastic: bool,
) -> PairList {
    let m = pairs.len();
    let i: Vec<u32> = pairs.par_iter().map(|&(k, _)| (k >> 32) as u32).collect();
    let j: Vec<u32> = pairs.par_iter().map(|&(k, _)| k as u32).collect();
    let shift: Vec<u8> = pairs.par_iter().map(|&(_, s)| s).collect();
    // rows are contiguous in the sorted pairs: each row starts at its first key
    let row_start: Vec<u32> = (0..=n)
        .into_par_iter()
        .map(|k| pairs.partition_point(|p| (p.0 >> 32) < k as u64) as u32)
        .collect();
    let mut spring = vec![Vector3::zeros(); m];
    let mut plas = if plastic {
        vec![PlasticMemory::default(); m]
    } else {
        Vec::new()
    };
    if old.len() > 0 && old.row_start.len() == n + 1 {
        // the old history of new pair (a, b): its spring on the new first particle
        let lookup = |q: usize| -> Option<(Vector3<f64>, PlasticMemory)> {
            let (a, b) = (i[q], j[q]);
            let (oa, ob) = match perm {
                None => (a, b),
                Some(p) => (p[a as usize], p[b as usize]),
            };
            // the spring is the force on the first particle: flip with the order
            let (lo, hi, sign) = if oa < ob {
                (oa, ob, 1.0)
            } else {
                (ob, oa, -1.0)
            };
            let (r0, r1) = (
                old.row_start[lo as usize] as usize,
                old.row_start[lo as usize + 1] as usize,
            );
            let k = r0 + old.j[r0..r1].binary_search(&hi).ok()?;
            let pm = if plastic {
                old.plastic.get(k).copied().unwrap_or_default()
            } else {
                PlasticMemory::default()
            };
            let active = old.spring[k] != Vector3::zeros() || (plastic && pm.f_max > 0.0);
            active.then(|| (old.spring[k] * sign, pm))
        };
        if plastic {
            spring
                .par_iter_mut()
                .zip(plas.par_iter_mut())
                .enumerate()
                .for_each(|(q, (s, p))| {
                    if let Some((sp, pm)) = lookup(q) {
                        *s = sp;
                        *p = pm;
                    }
                });
        } else {
            spring.par_iter_mut().enumerate().for_each(|(q, s)| {
                if let Some((sp, _)) = lookup(q) {
                    *s = sp;
                }
            });
        }
    }
    PairList {
        i,
        j,
        shift,
        row_start,
        spring,
        plastic: plas,
    }
}

/// Block size of the fixed particle blocks used for deterministic reductions [particles].
pub(crate) const BLOCK: usize = 256;

/// The split of particles (and their rows of pairs) into contiguous ranges processed in
/// parallel, and the bookkeeping for pairs whose second particle lies in a later range.
///
/// Ranges are unions of whole [`BLOCK`]s, balanced by pairs plus particles plus weighted
/// pairs in contact. A pair whose both
/// particles lie in the same range is accumulated directly; a *cross* pair (`j` in a later
/// range) is evaluated first into a buffer slot; its range adds it to `i` in row order and the
/// range of `j` adds it (as `incoming`) before its own pairs. The floating-point summation
/// order of every particle is then that of a serial loop over the sorted list, whatever the
/// number of ranges, so results are bitwise independent of the thread count.
#[derive(Debug, Clone, Default)]
pub(crate) struct Partition {
    /// The number of ranges asked for (the thread count).
    pub want: usize,
    /// Particle ranges `[start, end)`.
    pub ranges: Vec<(usize, usize)>,
    /// Cross pair indices (in pair order), grouped by the range of `i`.
    pub cross: Vec<u32>,
    /// Start of each range's cross pairs in `cross` (len ranges + 1).
    pub cross_start: Vec<usize>,
    /// Incoming entries `(particle, slot)` sorted by (particle, pair), grouped by range.
    pub incoming: Vec<(u32, u32)>,
    /// Start of each range's incoming entries (len ranges + 1).
    pub incoming_start: Vec<usize>,
}

impl Partition {
    /// Splits `n` particles of `list` into at most `want` ranges, balanced by the work
    /// `pairs + particles + contact_weight x contacts`, where `contacts[b]` is the number of
    /// pairs in contact among the rows of block `b` (empty: no contact term). The split
    /// changes no result (see above), only the balance of the threads.
    pub fn new(
        n: usize,
        list: &PairList,
        want: usize,
        contacts: &[u32],
        contact_weight: f64,
    ) -> Self {
        let n_blocks = n.div_ceil(BLOCK).max(1);
        let r = want.clamp(1, n_blocks);
        let mut ranges = Vec::with_capacity(r);
        // the work before each block boundary b * BLOCK, b = 0..=n_blocks
        let mut before = Vec::with_capacity(n_blocks + 1);
        let mut c = 0.0f64;
        for b in 0..=n_blocks {
            let k = (b * BLOCK).min(n);
            before.push(list.row_start.get(k).map_or(0.0, |&v| v as f64) + k as f64 + c);
            if let Some(&cb) = contacts.get(b) {
                c += contact_weight * cb as f64;
            }
        }
        let total = before[n_blocks];
        let mut start = 0usize;
        for t in 0..r {
            let end = if t + 1 == r {
                n
            } else {
                // first block boundary where the work reaches (t+1)/r
                let target = total * (t + 1) as f64 / r as f64;
                let mut b = start / BLOCK + 1;
                while b < n_blocks && before[b] < target {
                    b += 1;
                }
                (b * BLOCK).min(n)
            };
            if end > start {
                ranges.push((start, end));
                start = end;
            }
        }
        let mut range_of = vec![0u32; n];
        for (t, &(a, b)) in ranges.iter().enumerate() {
            range_of[a..b].iter_mut().for_each(|x| *x = t as u32);
        }
        let mut cross = Vec::new();
        let mut cross_start = vec![0usize];
        let mut inc: Vec<(u32, u32, u32)> = Vec::new(); // (j, pair, slot)
        for &(a, b) in &ranges {
            let p0 = list.row_start[a] as usize;
            let p1 = list.row_start[b] as usize;
            for p in p0..p1 {
                let j = list.j[p] as usize;
                if j >= b {
                    inc.push((j as u32, p as u32, cross.len() as u32));
                    cross.push(p as u32);
                }
            }
            cross_start.push(cross.len());
        }
        inc.sort_unstable_by_key(|e| ((e.0 as u64) << 32) | e.1 as u64);
        let mut incoming = Vec::with_capacity(inc.len());
        let mut incoming_start = vec![0usize; ranges.len() + 1];
        for &(j, _, slot) in &inc {
            incoming.push((j, slot));
            incoming_start[range_of[j as usize] as usize + 1] += 1;
        }
        for t in 0..ranges.len() {
            incoming_start[t + 1] += incoming_start[t];
        }
        Self {
            want,
            ranges,
            cross,
            cross_start,
            incoming,
            incoming_start,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A list of `n` particles with `per_row` pairs in every row (partners the next ones).
    fn uniform_list(n: usize, per_row: usize) -> PairList {
        let mut l = PairList::default();
        l.row_start.push(0);
        for i in 0..n {
            for j in i + 1..(i + 1 + per_row).min(n) {
                l.i.push(i as u32);
                l.j.push(j as u32);
                l.shift.push(13);
                l.spring.push(Vector3::zeros());
            }
            l.row_start.push(l.i.len() as u32);
        }
        l
    }

    #[test]
    fn contacts_move_the_split_towards_the_dense_blocks() {
        let n = 8 * BLOCK;
        let list = uniform_list(n, 4);
        // no contact term: the middle block boundary
        let even = Partition::new(n, &list, 2, &[], 0.0);
        assert_eq!(even.ranges, vec![(0, 4 * BLOCK), (4 * BLOCK, n)]);
        // every pair of the first two blocks in contact, weight 4: the first range shrinks
        let mut contacts = vec![0u32; 8];
        contacts[0] = (4 * BLOCK) as u32;
        contacts[1] = (4 * BLOCK) as u32;
        let dense = Partition::new(n, &list, 2, &contacts, 4.0);
        assert_eq!(dense.ranges.len(), 2);
        assert!(
            dense.ranges[0].1 < 4 * BLOCK,
            "split {:?} should move below the middle",
            dense.ranges
        );
        // weight 0 ignores the counts
        let ignored = Partition::new(n, &list, 2, &contacts, 0.0);
        assert_eq!(ignored.ranges, even.ranges);
        // the ranges cover every particle once, whatever the weights
        for p in [&even, &dense] {
            assert_eq!(p.ranges.first().unwrap().0, 0);
            assert_eq!(p.ranges.last().unwrap().1, n);
            assert!(p.ranges.windows(2).all(|w| w[0].1 == w[1].0));
        }
    }
}
