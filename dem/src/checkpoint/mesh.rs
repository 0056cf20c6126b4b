//! The mesh-wall section of a checkpoint (format version [`CHECKPOINT_VERSION_MESH`]):
//! written only when the system has mesh walls, so the files of systems without them keep
//! version [`super::CHECKPOINT_VERSION`] and their layout byte for byte.
//!
//! Layout, after the plane histories: the number of meshes, then per mesh its material
//! (`u16`), motion, vertices (length-prefixed, 3 `f64` each) and triangles (length-prefixed,
//! 3 `u32` each); then per particle its mesh contacts (length-prefixed: mesh `u32`, triangle
//! `u32`, normal, overlap, spring, plastic memory).

use super::codec::{R, W};
use crate::error::Result;
use crate::mesh::contact::MeshContact;
use crate::mesh::{MeshWall, TriMesh};
use crate::system::System;

/// Format version of a checkpoint with mesh walls.
pub const CHECKPOINT_VERSION_MESH: u32 = 2;

/// Writes the mesh section.
pub(super) fn save(sys: &System, w: &mut W) {
    w.len(sys.meshes.len());
    for m in &sys.meshes {
        w.u16(m.material);
        w.motion(&m.motion);
        w.len(m.mesh.vertices().len());
        m.mesh.vertices().iter().for_each(|v| w.v3(v));
        w.len(m.mesh.triangles().len());
        m.mesh
            .triangles()
            .iter()
            .for_each(|t| t.iter().for_each(|&i| w.u32(i)));
    }
    for cs in &sys.mesh_contacts {
        w.len(cs.len());
        for c in cs {
            w.u32(c.mesh);
            w.u32(c.tri);
            w.v3(&c.normal);
            w.f64(c.overlap);
            w.v3(&c.spring);
            w.plastic(&c.plastic);
        }
    }
}

/// Reads the mesh section for `n` particles and checks every index.
pub(super) fn restore(
    r: &mut R<'_>,
    n: usize,
    n_materials: usize,
) -> Result<(Vec<MeshWall>, Vec<Vec<MeshContact>>)> {
    let nm = r.len("meshes", 2 + 1 + 8 + 8)?;
    let mut meshes = Vec::with_capacity(nm);
    for k in 0..nm {
        let material = r.u16()?;
        let motion = r.motion()?;
        let vertices = r.vec("mesh vertices", 24, |r| r.v3())?;
        let triangles = r.vec("mesh triangles", 12, |r| Ok([r.u32()?, r.u32()?, r.u32()?]))?;
        let mesh =
            TriMesh::new(vertices, triangles).map_err(|e| r.bad(format!("mesh {k}: {e}")))?;
        let wall = MeshWall {
            mesh,
            material,
            motion,
        };
        wall.validate(k, n_materials)
            .map_err(|e| r.bad(format!("mesh {k}: {e}")))?;
        meshes.push(wall);
    }
    let mut contacts = Vec::with_capacity(n);
    for k in 0..n {
        let cs = r.vec("mesh contacts", 8 + 24 + 8 + 24 + 32, |r| {
            Ok(MeshContact {
                mesh: r.u32()?,
                tri: r.u32()?,
                normal: r.v3()?,
                overlap: r.f64()?,
                spring: r.v3()?,
                plastic: r.plastic()?,
            })
        })?;
        for c in &cs {
            let ok = meshes
                .get(c.mesh as usize)
                .is_some_and(|m| (c.tri as usize) < m.mesh.len());
            if !ok {
                return Err(r.bad(format!(
                    "particle {k}: mesh contact with mesh {} triangle {} does not exist",
                    c.mesh, c.tri
                )));
            }
        }
        contacts.push(cs);
    }
    Ok((meshes, contacts))
}
