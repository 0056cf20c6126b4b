//! The contacts of one sphere with one mesh, in the mesh's reference frame: the candidate
//! triangles from the grid, their closest points, the rules that keep one contact where a
//! sphere touches several triangles of one smooth surface, and the carrying of the
//! tangential history from one triangle to its neighbour.
//!
//! Rules (docs/models.md, "Mesh walls"), for the sphere centre `x` and radius `R`:
//! 1. every triangle whose closest point is nearer than `R` is a candidate: on the face the
//!    normal is the triangle's (sign of the side of `x`) and the distance the height above
//!    its plane; on an edge or a vertex the normal points from the closest point to `x`;
//! 2. an edge shared with a coplanar neighbour (within [`FLAT_ANGLE`]) and an interior vertex
//!    whose triangles are all coplanar are no features: such a candidate is taken as a face
//!    contact of its triangle (the plane extended across the edge), ranked after true faces;
//!    an edge that is concave seen from `x` is dropped (a face of the neighbour is nearer);
//! 3. candidates are sorted by (rank: face, flat edge or vertex, sharp edge, sharp vertex;
//!    distance; triangle index) and accepted in that order unless an accepted one has a
//!    normal within [`FLAT_ANGLE`] of theirs, so a triangulated plane gives exactly one
//!    contact, a ridge touched from its two triangles one, a concave corner one per face.
//!
//! History: a contact keeps its spring while its triangle stays in contact; a new contact
//! takes over the spring of a contact of the same mesh that ended at the same step if their
//! triangles share a vertex and their normals are within 60 degrees (the sphere rolled onto
//! the neighbour), the best aligned one first.

use super::TriMesh;
use super::geometry::{Feature, Touch, touch};
use super::topology::{FLAT_ANGLE, Fold};
use crate::contact::PlasticMemory;
use nalgebra::Vector3;

type V3 = Vector3<f64>;

/// Least cosine between the normals of an ended and a new contact for the history transfer.
pub const TRANSFER_COS: f64 = 0.5;

/// The memory of one sphere-triangle contact (stored per particle).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MeshContact {
    /// Index of the mesh wall.
    pub mesh: u32,
    /// Triangle index in the mesh.
    pub tri: u32,
    /// Contact normal in the mesh's reference frame (from the wall to the sphere).
    pub normal: V3,
    /// Overlap at the last force evaluation [m] (for the elastic energy).
    pub overlap: f64,
    /// Tangential spring force on the sphere [N] (world frame).
    pub spring: V3,
    /// Plastic loading memory (plastic normal model only).
    pub plastic: PlasticMemory,
}

/// The candidate of triangle `k` with its rank (rule 2), if any.
fn ranked(mesh: &TriMesh, k: u32, x: V3, r: f64) -> Option<(u8, Touch)> {
    let t = mesh.triangle(k as usize);
    let mut c = touch(t, k, x, r)?;
    let h = (x - t.a).dot(&t.normal);
    let as_face = |c: &mut Touch| {
        c.normal = if h >= 0.0 { t.normal } else { -t.normal };
        c.dist = h.abs();
        c.point = x - c.normal * c.dist;
    };
    match c.feature {
        Feature::Face => Some((0, c)),
        Feature::Edge(e) => {
            let fold = mesh.fold(k, e);
            let fold = if h >= 0.0 { fold } else { fold.flipped() };
            match fold {
                Fold::Flat => {
                    as_face(&mut c);
                    Some((1, c))
                }
                Fold::Concave => None,
                Fold::Convex | Fold::Boundary => Some((2, c)),
            }
        }
        Feature::Vertex(v) => {
            if mesh.vertex_flat(mesh.triangles()[k as usize][v as usize]) {
                as_face(&mut c);
                Some((1, c))
            } else {
                Some((3, c))
            }
        }
    }
}

/// Scratch space of the contact search (one per thread).
#[derive(Debug, Default)]
pub(crate) struct Scratch {
    cand: Vec<u32>,
    ranked: Vec<(u8, Touch)>,
}

/// Appends to `out` the accepted contacts (rules 1-3) of the sphere (`x`, `r`, reference
/// frame) with `mesh`.
pub(crate) fn find(mesh: &TriMesh, x: V3, r: f64, s: &mut Scratch, out: &mut Vec<Touch>) {
    s.cand.clear();
    s.ranked.clear();
    mesh.candidates(x, r, &mut s.cand);
    s.ranked
        .extend(s.cand.iter().filter_map(|&k| ranked(mesh, k, x, r)));
    s.ranked.sort_unstable_by(|a, b| {
        a.0.cmp(&b.0)
            .then(a.1.dist.total_cmp(&b.1.dist))
            .then(a.1.tri.cmp(&b.1.tri))
    });
    let cos = FLAT_ANGLE.cos();
    let first = out.len();
    for (_, c) in &s.ranked {
        if out[first..].iter().all(|a| a.normal.dot(&c.normal) <= cos) {
            out.push(*c);
        }
    }
}

/// The histories of the new contacts `touches` of mesh `mesh_id`, appended to `next`: the
/// old contact of the same triangle, else a transfer (see the module doc), else zero.
/// `used[j]` marks the old contacts already continued or transferred.
pub(crate) fn carry(
    mesh_id: u32,
    mesh: &TriMesh,
    touches: &[Touch],
    old: &[MeshContact],
    used: &mut [bool],
    next: &mut Vec<MeshContact>,
) {
    let first = next.len();
    for t in touches {
        let same = old.iter().position(|o| o.mesh == mesh_id && o.tri == t.tri);
        let mut c = MeshContact {
            mesh: mesh_id,
            tri: t.tri,
            normal: t.normal,
            ..MeshContact::default()
        };
        if let Some(j) = same {
            used[j] = true;
            c.spring = old[j].spring;
            c.plastic = old[j].plastic;
        } else {
            // marked for the transfer pass below
            c.overlap = f64::NAN;
        }
        next.push(c);
    }
    for c in &mut next[first..] {
        if !c.overlap.is_nan() {
            continue;
        }
        c.overlap = 0.0;
        let mut best: Option<(f64, usize)> = None;
        for (j, o) in old.iter().enumerate() {
            if used[j] || o.mesh != mesh_id || !mesh.adjacent(o.tri, c.tri) {
                continue;
            }
            let d = o.normal.dot(&c.normal);
            if d > TRANSFER_COS && best.is_none_or(|(bd, _)| d > bd) {
                best = Some((d, j));
            }
        }
        if let Some((_, j)) = best {
            used[j] = true;
            c.spring = old[j].spring;
            c.plastic = old[j].plastic;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mesh(v: &[[f64; 3]], t: &[[u32; 3]]) -> TriMesh {
        TriMesh::new(v.iter().map(|&p| V3::from(p)).collect(), t.to_vec()).unwrap()
    }

    fn contacts(m: &TriMesh, x: [f64; 3], r: f64) -> Vec<Touch> {
        let mut out = Vec::new();
        find(m, V3::from(x), r, &mut Scratch::default(), &mut out);
        out
    }

    const SQUARE: [[f64; 3]; 4] = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
    ];

    #[test]
    fn flat_square_gives_one_contact_even_on_its_diagonal() {
        let m = mesh(&SQUARE, &[[0, 1, 2], [0, 2, 3]]);
        for x in [[0.5, 0.5, 0.05], [0.3, 0.3, -0.05], [0.7, 0.2, 0.05]] {
            let c = contacts(&m, x, 0.1);
            assert_eq!(c.len(), 1, "{x:?}: {c:?}");
            assert_eq!(c[0].normal.z.abs(), 1.0);
            assert!((c[0].dist - 0.05).abs() < 1e-15);
        }
        // beyond the boundary edge x = 1: a real edge contact
        let c = contacts(&m, [1.05, 0.5, 0.0], 0.1);
        assert_eq!(c.len(), 1);
        assert_eq!(c[0].feature, Feature::Edge(1));
        assert!((c[0].normal - V3::new(1.0, 0.0, 0.0)).norm() < 1e-15);
    }

    #[test]
    fn concave_corner_gives_one_contact_per_face() {
        let mut v = SQUARE.to_vec();
        v.extend([[0.0, 1.0, 1.0], [0.0, 0.0, 1.0]]);
        let m = mesh(&v, &[[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 5]]);
        let c = contacts(&m, [0.05, 0.5, 0.05], 0.1);
        assert_eq!(c.len(), 2, "{c:?}");
        assert!(c.iter().all(|t| t.feature == Feature::Face));
        assert!(c.iter().any(|t| t.normal == V3::new(0.0, 0.0, 1.0)));
        assert!(c.iter().any(|t| t.normal.x.abs() == 1.0));
    }

    #[test]
    fn convex_ridge_gives_one_edge_contact() {
        // a roof: ridge along y at x = z = 0, faces falling to z = -0.5 at x = -1 and x = 1
        let v = [
            [0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [-1.0, 0.0, -0.5],
            [-1.0, 1.0, -0.5],
            [1.0, 0.0, -0.5],
            [1.0, 1.0, -0.5],
        ];
        let m = mesh(&v, &[[0, 1, 3], [0, 3, 2], [0, 4, 5], [0, 5, 1]]);
        let c = contacts(&m, [0.0, 0.5, 0.05], 0.1);
        assert_eq!(c.len(), 1, "{c:?}");
        assert!(matches!(c[0].feature, Feature::Edge(_)));
        assert!((c[0].normal - V3::new(0.0, 0.0, 1.0)).norm() < 1e-15);
        assert!((c[0].dist - 0.05).abs() < 1e-15);
    }

    #[test]
    fn history_moves_to_the_neighbour_only() {
        let m = mesh(&SQUARE, &[[0, 1, 2], [0, 2, 3]]);
        let old = [MeshContact {
            mesh: 0,
            tri: 0,
            normal: V3::new(0.0, 0.0, 1.0),
            spring: V3::new(1.0, 2.0, 0.0),
            ..MeshContact::default()
        }];
        let t = contacts(&m, [0.2, 0.6, 0.05], 0.1);
        assert_eq!(t[0].tri, 1);
        let (mut used, mut next) = (vec![false], Vec::new());
        carry(0, &m, &t, &old, &mut used, &mut next);
        assert_eq!(next[0].spring, old[0].spring);
        assert!(used[0]);
        // another mesh's contact is not taken over
        let (mut used, mut next) = (vec![false], Vec::new());
        carry(1, &m, &t, &old, &mut used, &mut next);
        assert_eq!(next[0].spring, V3::zeros());
    }
}
