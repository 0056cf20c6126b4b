//! Precomputed edge and vertex data of a mesh: which triangles share each edge, and whether
//! an edge or a vertex is flat (its triangles within [`FLAT_ANGLE`] of coplanar), convex or
//! concave. The contact search uses it to drop the edge and vertex contacts that a
//! neighbouring face already accounts for (see [`super::contact`]).

use super::geometry::Triangle;
use std::collections::HashMap;

/// Largest angle [rad] between the normals of two triangles sharing an edge for which the
/// edge counts as flat (a triangulated plane, also after the `f32` rounding of STL).
pub const FLAT_ANGLE: f64 = 1e-3;

/// How an edge of a triangle folds, seen from the side its normal points to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fold {
    /// Not shared with exactly one other triangle (mesh boundary or non-manifold edge): a
    /// sharp edge.
    Boundary,
    /// The neighbour is coplanar within [`FLAT_ANGLE`].
    Flat,
    /// The neighbour bends away (a ridge): edge contacts are real.
    Convex,
    /// The neighbour bends towards this side (a valley): the faces account for any contact.
    Concave,
}

impl Fold {
    /// The fold seen from the other side.
    pub fn flipped(self) -> Fold {
        match self {
            Fold::Convex => Fold::Concave,
            Fold::Concave => Fold::Convex,
            f => f,
        }
    }
}

/// Per-triangle edge folds (edge k as in [`super::geometry::Feature::Edge`]) and per-vertex
/// flatness (interior vertex whose triangles are all coplanar within [`FLAT_ANGLE`]).
pub(crate) fn classify(
    triangles: &[[u32; 3]],
    tris: &[Triangle],
    n_vertices: usize,
) -> (Vec<[Fold; 3]>, Vec<bool>) {
    let cos_flat = FLAT_ANGLE.cos();
    let mut edges: HashMap<(u32, u32), Vec<(u32, u8)>> = HashMap::new();
    for (t, tv) in triangles.iter().enumerate() {
        for k in 0..3u8 {
            let (u, v) = (tv[k as usize], tv[(k as usize + 1) % 3]);
            edges
                .entry((u.min(v), u.max(v)))
                .or_default()
                .push((t as u32, k));
        }
    }
    let mut folds = vec![[Fold::Boundary; 3]; triangles.len()];
    // a vertex is flat while every edge at it has two coplanar triangles
    let mut vflat = vec![true; n_vertices];
    let mut vnormal: Vec<Option<nalgebra::Vector3<f64>>> = vec![None; n_vertices];
    for (t, tv) in triangles.iter().enumerate() {
        for &v in tv {
            let n = tris[t].normal;
            match vnormal[v as usize] {
                None => vnormal[v as usize] = Some(n),
                Some(m) => {
                    if m.dot(&n).abs() <= cos_flat {
                        vflat[v as usize] = false;
                    }
                }
            }
        }
    }
    // iterate edges in a fixed order (the hash map's is not)
    let mut keys: Vec<(u32, u32)> = edges.keys().copied().collect();
    keys.sort_unstable();
    for key in keys {
        let list = &edges[&key];
        if list.len() != 2 {
            vflat[key.0 as usize] = false;
            vflat[key.1 as usize] = false;
            continue;
        }
        for (me, other) in [(list[0], list[1]), (list[1], list[0])] {
            let (ta, tb) = (&tris[me.0 as usize], &tris[other.0 as usize]);
            let fold = if ta.normal.dot(&tb.normal).abs() > cos_flat {
                Fold::Flat
            } else {
                // the vertex of the neighbour opposite the shared edge
                let opp = triangles[other.0 as usize][(other.1 as usize + 2) % 3];
                let bv = [tb.a, tb.a + tb.ab, tb.a + tb.ac];
                let o = bv[triangles[other.0 as usize]
                    .iter()
                    .position(|&x| x == opp)
                    .unwrap_or(0)];
                if (o - ta.a).dot(&ta.normal) < 0.0 {
                    Fold::Convex
                } else {
                    Fold::Concave
                }
            };
            folds[me.0 as usize][me.1 as usize] = fold;
        }
    }
    (folds, vflat)
}
