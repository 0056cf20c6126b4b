//! Triangle-mesh walls (LIGGGHTS `fix mesh/surface` + `fix move/mesh`): a rigid triangle
//! mesh read from STL ([`TriMesh::read_stl`]), with a material and a prescribed rigid
//! [`Motion`], interacting with spheres through the same contact law as the plane walls.
//!
//! | file | content |
//! | --- | --- |
//! | `stl.rs` | the ASCII and binary STL reader |
//! | `geometry.rs` | closest point on a triangle, classified face / edge / vertex |
//! | `grid.rs` | the broad phase: a static uniform grid of triangle bounding boxes |
//! | `contact.rs` | the contacts of one sphere with one mesh: dedupe and history transfer |
//!
//! All geometry is kept in the mesh's reference frame (its position at t = 0): a sphere
//! centre is mapped back by the inverse motion at time t, looked up in the grid built once,
//! and the contact normal, point and wall velocity are mapped forward again.

pub mod contact;
pub mod geometry;
pub(crate) mod grid;
pub mod stl;
pub mod topology;

use crate::error::{DemError, Result, invalid};
use crate::material::MaterialId;
use crate::walls::Motion;
use geometry::Triangle;
use grid::TriGrid;
use nalgebra::Vector3;
use std::collections::HashMap;
use std::path::Path;

type V3 = Vector3<f64>;

/// A rigid triangle mesh: welded vertices, triangles (vertex indices, counter-clockwise
/// seen from the side the normal points to), per-triangle precomputed edge data and the
/// broad-phase grid.
#[derive(Debug, Clone, PartialEq)]
pub struct TriMesh {
    vertices: Vec<V3>,
    triangles: Vec<[u32; 3]>,
    tris: Vec<Triangle>,
    folds: Vec<[topology::Fold; 3]>,
    vertex_flat: Vec<bool>,
    grid: TriGrid,
}

impl TriMesh {
    /// Heap bytes of the mesh: vertices, triangles, their planes and folds, and the grid
    /// (allocated capacity).
    pub fn heap_bytes(&self) -> usize {
        use crate::system::heap_bytes as cap;
        cap(&self.vertices)
            + cap(&self.triangles)
            + cap(&self.tris)
            + cap(&self.folds)
            + cap(&self.vertex_flat)
            + self.grid.heap_bytes()
    }

    /// A mesh from vertex triples (as read from STL): exactly equal vertices are welded
    /// (which the history transfer across edges relies on). Refuses an empty list and
    /// degenerate (zero-area or non-finite) triangles, naming the index.
    pub fn from_facets(facets: &[[V3; 3]]) -> Result<Self> {
        let mut vertices: Vec<V3> = Vec::new();
        let mut index: HashMap<[u64; 3], u32> = HashMap::new();
        let mut triangles = Vec::with_capacity(facets.len());
        for f in facets {
            let mut t = [0u32; 3];
            for (j, v) in f.iter().enumerate() {
                // +0.0 and -0.0 are one vertex
                let key = [
                    (v.x + 0.0).to_bits(),
                    (v.y + 0.0).to_bits(),
                    (v.z + 0.0).to_bits(),
                ];
                t[j] = *index.entry(key).or_insert_with(|| {
                    vertices.push(*v);
                    (vertices.len() - 1) as u32
                });
            }
            triangles.push(t);
        }
        Self::new(vertices, triangles)
    }

    /// A mesh from vertices and triangles (indices into `vertices`).
    pub fn new(vertices: Vec<V3>, triangles: Vec<[u32; 3]>) -> Result<Self> {
        if triangles.is_empty() {
            return Err(invalid("mesh.triangles", 0, "at least one triangle"));
        }
        if triangles.len() >= u32::MAX as usize / 2 {
            return Err(invalid(
                "mesh.triangles",
                triangles.len(),
                "fewer than 2^31",
            ));
        }
        let mut tris = Vec::with_capacity(triangles.len());
        for (k, t) in triangles.iter().enumerate() {
            if let Some(&bad) = t.iter().find(|&&i| i as usize >= vertices.len()) {
                return Err(invalid(
                    format!("mesh.triangle[{k}]"),
                    bad,
                    &format!("vertex indices below {}", vertices.len()),
                ));
            }
            let [a, b, c] = t.map(|i| vertices[i as usize]);
            let tri = Triangle::new(a, b, c).ok_or_else(|| {
                invalid(
                    format!("mesh.triangle[{k}]"),
                    format!("{:?} {:?} {:?}", a.as_slice(), b.as_slice(), c.as_slice()),
                    "finite vertices spanning a non-zero area",
                )
            })?;
            tris.push(tri);
        }
        let grid = TriGrid::new(&tris);
        let (folds, vertex_flat) = topology::classify(&triangles, &tris, vertices.len());
        Ok(Self {
            vertices,
            triangles,
            tris,
            folds,
            vertex_flat,
            grid,
        })
    }

    /// Reads an STL file (ASCII or binary, see [`stl`]).
    pub fn read_stl(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let facets = stl::read_stl(path)?;
        Self::from_facets(&facets).map_err(|e| match e {
            DemError::InvalidParameter { field, value, .. } => DemError::MeshFile {
                path: path.to_path_buf(),
                location: field,
                reason: format!("{value}: not a valid triangle"),
            },
            e => e,
        })
    }

    /// The mesh scaled by `scale` about the origin, then translated by `offset` [m] (the
    /// LIGGGHTS `scale` and `move` keywords of `mesh/surface`).
    pub fn transformed(&self, scale: f64, offset: [f64; 3]) -> Result<Self> {
        if !(scale.is_finite() && scale > 0.0) {
            return Err(invalid("mesh.scale", scale, "finite, > 0"));
        }
        if !offset.iter().all(|c| c.is_finite()) {
            return Err(invalid("mesh.offset", format!("{offset:?}"), "finite"));
        }
        let off = V3::from(offset);
        let vertices = self.vertices.iter().map(|v| v * scale + off).collect();
        Self::new(vertices, self.triangles.clone())
    }

    /// The welded vertices [m].
    pub fn vertices(&self) -> &[V3] {
        &self.vertices
    }

    /// The triangles (vertex indices).
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// Number of triangles.
    pub fn len(&self) -> usize {
        self.triangles.len()
    }

    /// Whether the mesh has no triangle (never true for a constructed mesh).
    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty()
    }

    /// The precomputed triangle `k`.
    pub fn triangle(&self, k: usize) -> &Triangle {
        &self.tris[k]
    }

    /// How edge `e` of triangle `k` folds, seen from the side of its normal.
    pub fn fold(&self, k: u32, e: u8) -> topology::Fold {
        self.folds[k as usize][e as usize]
    }

    /// Whether vertex `v` is interior and all its triangles are coplanar.
    pub fn vertex_flat(&self, v: u32) -> bool {
        self.vertex_flat[v as usize]
    }

    /// Whether triangles `a` and `b` share at least one (welded) vertex.
    pub fn adjacent(&self, a: u32, b: u32) -> bool {
        let (ta, tb) = (&self.triangles[a as usize], &self.triangles[b as usize]);
        ta.iter().any(|v| tb.contains(v))
    }

    /// Appends to `out` (sorted, without repeats) the triangles whose bounding box may
    /// meet the cube of half side `r` about `x` (reference frame).
    pub(crate) fn candidates(&self, x: V3, r: f64, out: &mut Vec<u32>) {
        self.grid.query(x, r, out);
    }
}

/// A triangle-mesh wall: a rigid [`TriMesh`] (its position at t = 0), a material and a
/// prescribed rigid motion (any [`Motion`]: a mesh may also rotate).
#[derive(Debug, Clone, PartialEq)]
pub struct MeshWall {
    /// The mesh at t = 0.
    pub mesh: TriMesh,
    /// Material of the wall.
    pub material: MaterialId,
    /// Prescribed rigid motion.
    pub motion: Motion,
}

impl MeshWall {
    /// A fixed mesh wall.
    pub fn new(mesh: TriMesh, material: MaterialId) -> Self {
        Self {
            mesh,
            material,
            motion: Motion::Fixed,
        }
    }

    /// The same wall with motion `m`.
    pub fn with_motion(mut self, m: Motion) -> Self {
        self.motion = m;
        self
    }

    /// Checks the material and the motion.
    pub fn validate(&self, index: usize, n_materials: usize) -> Result<()> {
        if self.material as usize >= n_materials {
            return Err(invalid(
                format!("mesh[{index}].material"),
                self.material,
                "an existing material id",
            ));
        }
        self.motion.validate(index).map_err(|e| match e {
            DemError::InvalidParameter {
                field,
                value,
                allowed,
            } => DemError::InvalidParameter {
                field: field.replacen(
                    &format!("motion[{index}]"),
                    &format!("mesh[{index}].motion"),
                    1,
                ),
                value,
                allowed,
            },
            e => e,
        })
    }

    /// The vertices at time `t` [m].
    pub fn vertices_at(&self, t: f64) -> Vec<V3> {
        self.mesh
            .vertices
            .iter()
            .map(|&v| self.motion.position(v, t))
            .collect()
    }

    /// Writes the triangles at time `t` as a legacy VTK POLYDATA file (ASCII, for
    /// ParaView), atomically.
    pub fn write_vtk(&self, path: &Path, t: f64) -> Result<()> {
        use std::fmt::Write as _;
        let vs = self.vertices_at(t);
        let mut s = String::new();
        let _ = writeln!(
            s,
            "# vtk DataFile Version 3.0\nmesh wall at t = {t} s\nASCII"
        );
        let _ = writeln!(s, "DATASET POLYDATA\nPOINTS {} double", vs.len());
        for v in &vs {
            let _ = writeln!(s, "{:?} {:?} {:?}", v.x, v.y, v.z);
        }
        let nt = self.mesh.triangles.len();
        let _ = writeln!(s, "POLYGONS {nt} {}", 4 * nt);
        for t in &self.mesh.triangles {
            let _ = writeln!(s, "3 {} {} {}", t[0], t[1], t[2]);
        }
        crate::io::write_atomic(path, s.as_bytes()).map_err(|source| DemError::Io {
            action: "writing mesh VTK file",
            path: path.to_path_buf(),
            source,
        })
    }
}
