//! VTK XML PolyData output (`.vtp`, one file per output step) and a `.pvd` time series, for
//! ParaView.
//!
//! Each particle is a point (a `Verts` cell of one vertex) with point data `id`, `radius`
//! [m], `species`, `wall` (1 for wall particles, which are included), `velocity` [m/s] and
//! `angular_velocity` [rad/s]. Data are written as ASCII with the shortest representation
//! that round-trips every `f64`, so the files hold exactly the snapshot's values. In
//! ParaView, the "Point Gaussian" representation with `radius` as scale array (or the Glyph
//! filter, sphere glyphs scaled by `radius` with factor 2) draws the spheres.
//!
//! ```no_run
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! use dem::io::vtk::VtkSeries;
//! # let snapshots: Vec<dem::fields::Snapshot> = Vec::new();
//! let mut series = VtkSeries::new("out", "particles")?;
//! for s in &snapshots {
//!     series.write_step(s)?; // out/particles_000000.vtp, ..., and out/particles.pvd
//! }
//! # Ok(()) }
//! ```

use super::write_atomic;
use crate::fields::{FieldsError, Snapshot};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Errors of the VTK writer.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum VtkError {
    /// A file could not be written.
    #[error("writing {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The snapshot is inconsistent.
    #[error("invalid snapshot at t = {time}: {source}")]
    Snapshot {
        /// Its time.
        time: f64,
        /// What is wrong.
        source: FieldsError,
    },
    /// A base name that would not make a plain file name.
    #[error("invalid base name `{0}` (allowed: letters, digits, `_`, `-`, `.`)")]
    BadName(String),
}

fn push_array<T: std::fmt::Display>(
    out: &mut String,
    ty: &str,
    name: &str,
    comps: usize,
    vals: impl Iterator<Item = T>,
) {
    let _ = write!(out, "        <DataArray type=\"{ty}\" Name=\"{name}\" ");
    if comps > 1 {
        let _ = write!(out, "NumberOfComponents=\"{comps}\" ");
    }
    out.push_str("format=\"ascii\">\n");
    let mut k = 0;
    for v in vals {
        if k % 9 == 0 {
            out.push_str("          ");
        }
        let _ = write!(out, "{v}");
        k += 1;
        out.push(if k % 9 == 0 { '\n' } else { ' ' });
    }
    if k % 9 != 0 {
        out.push('\n');
    }
    out.push_str("        </DataArray>\n");
}

/// The `.vtp` document of one snapshot.
pub fn vtp_string(snap: &Snapshot) -> Result<String, VtkError> {
    snap.validate().map_err(|source| VtkError::Snapshot {
        time: snap.time,
        source,
    })?;
    let n = snap.len();
    let mut s = String::with_capacity(200 + n * 160);
    s.push_str("<?xml version=\"1.0\"?>\n");
    s.push_str(
        "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n",
    );
    s.push_str("  <PolyData>\n");
    let _ = writeln!(
        s,
        "    <Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"{n}\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">"
    );
    s.push_str("      <PointData Scalars=\"radius\" Vectors=\"velocity\">\n");
    push_array(&mut s, "Int64", "id", 1, snap.id.iter());
    push_array(&mut s, "Float64", "radius", 1, snap.radius.iter());
    push_array(&mut s, "Int32", "species", 1, snap.species.iter());
    push_array(
        &mut s,
        "UInt8",
        "wall",
        1,
        snap.is_wall.iter().map(|&w| u8::from(w)),
    );
    push_array(
        &mut s,
        "Float64",
        "velocity",
        3,
        snap.velocity.iter().flatten(),
    );
    push_array(
        &mut s,
        "Float64",
        "angular_velocity",
        3,
        snap.angular_velocity.iter().flatten(),
    );
    s.push_str("      </PointData>\n");
    s.push_str("      <Points>\n");
    push_array(
        &mut s,
        "Float64",
        "Points",
        3,
        snap.position.iter().flatten(),
    );
    s.push_str("      </Points>\n");
    s.push_str("      <Verts>\n");
    push_array(&mut s, "Int64", "connectivity", 1, 0..n as i64);
    push_array(&mut s, "Int64", "offsets", 1, 1..=n as i64);
    s.push_str("      </Verts>\n");
    s.push_str("    </Piece>\n  </PolyData>\n</VTKFile>\n");
    Ok(s)
}

/// Writes one snapshot as a `.vtp` file (atomically).
pub fn write_vtp(path: &Path, snap: &Snapshot) -> Result<(), VtkError> {
    let doc = vtp_string(snap)?;
    write_atomic(path, doc.as_bytes()).map_err(|source| VtkError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// The `.pvd` collection document for `(time, file name)` entries.
pub fn pvd_string(entries: &[(f64, String)]) -> String {
    let mut s = String::new();
    s.push_str("<?xml version=\"1.0\"?>\n");
    s.push_str("<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n");
    s.push_str("  <Collection>\n");
    for (t, f) in entries {
        let _ = writeln!(
            s,
            "    <DataSet timestep=\"{t}\" group=\"\" part=\"0\" file=\"{f}\"/>"
        );
    }
    s.push_str("  </Collection>\n</VTKFile>\n");
    s
}

/// A time series of `.vtp` files with its `.pvd` index, in one directory.
///
/// Step `k` goes to `<dir>/<base>_<k:06>.vtp`; after every step `<dir>/<base>.pvd` is
/// rewritten (atomically) so that an interrupted run still leaves a valid series.
#[derive(Debug)]
pub struct VtkSeries {
    dir: PathBuf,
    base: String,
    entries: Vec<(f64, String)>,
}

impl VtkSeries {
    /// A new series in `dir` (created if missing) with file names starting with `base`.
    pub fn new(dir: impl AsRef<Path>, base: &str) -> Result<Self, VtkError> {
        if base.is_empty()
            || !base
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))
        {
            return Err(VtkError::BadName(base.to_string()));
        }
        let dir = dir.as_ref().to_path_buf();
        std::fs::create_dir_all(&dir).map_err(|source| VtkError::Io {
            path: dir.clone(),
            source,
        })?;
        Ok(VtkSeries {
            dir,
            base: base.to_string(),
            entries: Vec::new(),
        })
    }

    /// Writes the next step and updates the `.pvd`; returns the path of the `.vtp`.
    pub fn write_step(&mut self, snap: &Snapshot) -> Result<PathBuf, VtkError> {
        let name = format!("{}_{:06}.vtp", self.base, self.entries.len());
        let path = self.dir.join(&name);
        write_vtp(&path, snap)?;
        self.entries.push((snap.time, name));
        let pvd = self.pvd_path();
        write_atomic(&pvd, pvd_string(&self.entries).as_bytes()).map_err(|source| {
            VtkError::Io {
                path: pvd.clone(),
                source,
            }
        })?;
        Ok(path)
    }

    /// Path of the `.pvd` index.
    pub fn pvd_path(&self) -> PathBuf {
        self.dir.join(format!("{}.pvd", self.base))
    }

    /// Steps written so far: `(time, file name)`.
    pub fn entries(&self) -> &[(f64, String)] {
        &self.entries
    }
}
