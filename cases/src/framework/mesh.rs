//! `[[mesh]]`: triangle-mesh walls read from STL files (LIGGGHTS `fix mesh/surface` with
//! `fix move/mesh`), the raw form shared by the case files of every system that takes them,
//! and its resolution into a [`MeshSpec`] (checked: the file is read and its triangles
//! validated while the case is parsed, so a bad mesh is reported before any run starts).
//!
//! ```toml
//! [[mesh]]
//! file = "base.stl"        # relative to the case file; ASCII or binary STL
//! material = "steel"       # a [materials] name
//! scale = 0.001            # STL units -> m (default 1)
//! offset = [0.0, 0.0, 0.0] # m, added after scaling (default 0)
//! motion = "vibration"     # "fixed" (default) or a motion the system names
//! ```

use super::casefile::{CaseError, End, Fields};
use dem::mesh::TriMesh;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use toml::Spanned;

/// One `[[mesh]]` table as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawMesh {
    /// STL file, relative to the case file's folder.
    pub file: Spanned<String>,
    /// Material name.
    pub material: Spanned<String>,
    /// Factor from STL units to metres (default 1).
    pub scale: Option<Spanned<f64>>,
    /// Translation after scaling [m] (default 0).
    pub offset: Option<Spanned<Vec<f64>>>,
    /// `fixed` (default) or one of the system's motions.
    pub motion: Option<Spanned<String>>,
}

/// A resolved `[[mesh]]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MeshSpec {
    /// The STL file (the case file's folder joined).
    pub file: PathBuf,
    /// Index of the material in the system's material list.
    pub material: usize,
    /// STL units -> m.
    pub scale: f64,
    /// Translation [m].
    pub offset: [f64; 3],
    /// The motion's name (`fixed` or one the system offers).
    pub motion: String,
    /// Lower and upper corner of the mesh's bounding box at rest [m].
    pub bounds: [[f64; 3]; 2],
}

impl MeshSpec {
    /// Reads, scales and moves the mesh.
    pub fn load(&self) -> dem::Result<TriMesh> {
        TriMesh::read_stl(&self.file)?.transformed(self.scale, self.offset)
    }
}

/// Resolves the `[[mesh]]` tables: `material` maps a material name to its index (its error
/// names the field), `motions` are the motion names the system offers besides `fixed`.
pub fn resolve(
    f: &Fields<'_>,
    raw: &[RawMesh],
    material: impl Fn(&Spanned<String>, &str) -> Result<usize, CaseError>,
    motions: &[&str],
) -> Result<Vec<MeshSpec>, CaseError> {
    let dir = f.path.parent().unwrap_or(Path::new(""));
    let mut out = Vec::with_capacity(raw.len());
    for (k, m) in raw.iter().enumerate() {
        let field = |name: &str| format!("mesh[{k}].{name}");
        let material = material(&m.material, &field("material"))?;
        let scale = f.opt(&m.scale, 1.0, |v| {
            f.range(
                v,
                &field("scale"),
                End::Open(0.0),
                End::Open(f64::INFINITY),
                " (STL units to m)",
            )
        })?;
        let offset = match &m.offset {
            None => [0.0; 3],
            Some(v) => match v.get_ref().as_slice() {
                &[x, y, z] if [x, y, z].iter().all(|c| c.is_finite()) => [x, y, z],
                other => {
                    return Err(f.err(
                        Some(v.span()),
                        &field("offset"),
                        format!("{other:?}"),
                        "three finite numbers [x, y, z] in m",
                    ));
                }
            },
        };
        let motion = match &m.motion {
            None => "fixed".to_string(),
            Some(v) => {
                let s = v.get_ref();
                if s != "fixed" && !motions.contains(&s.as_str()) {
                    let allowed: Vec<String> = std::iter::once("fixed")
                        .chain(motions.iter().copied())
                        .map(|n| format!("\"{n}\""))
                        .collect();
                    return Err(f.err(
                        Some(v.span()),
                        &field("motion"),
                        format!("\"{s}\""),
                        &allowed.join(", "),
                    ));
                }
                s.clone()
            }
        };
        let file = dir.join(m.file.get_ref());
        let mut spec = MeshSpec {
            file,
            material,
            scale,
            offset,
            motion,
            bounds: [[0.0; 3]; 2],
        };
        let mesh = spec.load().map_err(|e| {
            f.err(
                Some(m.file.span()),
                &field("file"),
                format!("\"{}\"", m.file.get_ref()),
                &format!("a readable STL file of non-degenerate triangles ({e})"),
            )
        })?;
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for v in mesh.vertices() {
            for ax in 0..3 {
                lo[ax] = lo[ax].min(v[ax]);
                hi[ax] = hi[ax].max(v[ax]);
            }
        }
        spec.bounds = [lo, hi];
        out.push(spec);
    }
    Ok(out)
}
