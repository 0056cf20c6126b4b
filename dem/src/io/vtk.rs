//! VTK XML PolyData output (`.vtp`, one file per output step) and a `.pvd` time series, for
//! ParaView.
//!
//! Each particle is a point (a `Verts` cell of one vertex) with point data `id`, `radius`
//! [m], `species`, `wall` (1 for wall particles, which are included), `velocity` [m/s] and
//! `angular_velocity` [rad/s]. Two encodings ([`VtkEncoding`]), both exact: ASCII with the
//! shortest representation that round-trips every `f64` (readable in a text editor), or
//! appended raw binary (little-endian, each array preceded by its `UInt64` byte count, in one
//! `<AppendedData encoding="raw">` block after the XML), about a third of the size and
//! faster to read. In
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

/// How the arrays of a `.vtp` are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum VtkEncoding {
    /// Text in the XML, shortest round-trip `f64` representation.
    #[default]
    Ascii,
    /// Appended raw binary: little-endian values after the XML, `UInt64` byte-count headers.
    Binary,
}

impl VtkEncoding {
    /// The name used in case files and on the command line (`ascii`, `binary`).
    pub fn name(self) -> &'static str {
        match self {
            VtkEncoding::Ascii => "ascii",
            VtkEncoding::Binary => "binary",
        }
    }
}

impl std::str::FromStr for VtkEncoding {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "ascii" => Ok(VtkEncoding::Ascii),
            "binary" => Ok(VtkEncoding::Binary),
            other => Err(format!(
                "unknown VTK encoding `{other}` (allowed: \"ascii\", \"binary\")"
            )),
        }
    }
}

/// Little-endian bytes of one array value.
trait LeBytes: Copy + std::fmt::Display {
    fn extend_le(self, out: &mut Vec<u8>);
}
macro_rules! le_bytes {
    ($($t:ty),*) => {$(
        impl LeBytes for $t {
            fn extend_le(self, out: &mut Vec<u8>) {
                out.extend_from_slice(&self.to_le_bytes());
            }
        }
    )*};
}
le_bytes!(i64, i32, u8, f64);
impl<T: LeBytes> LeBytes for &T {
    fn extend_le(self, out: &mut Vec<u8>) {
        (*self).extend_le(out);
    }
}

/// Writes one `<DataArray>` either inline as text or as a reference into `appended`, to
/// which its byte count (`UInt64`) and its little-endian values are added.
fn push_array_enc<T: LeBytes>(
    out: &mut String,
    appended: Option<&mut Vec<u8>>,
    ty: &str,
    name: &str,
    comps: usize,
    vals: impl Iterator<Item = T>,
) {
    let Some(app) = appended else {
        return push_array(out, ty, name, comps, vals);
    };
    let _ = write!(out, "        <DataArray type=\"{ty}\" Name=\"{name}\" ");
    if comps > 1 {
        let _ = write!(out, "NumberOfComponents=\"{comps}\" ");
    }
    let _ = writeln!(out, "format=\"appended\" offset=\"{}\"/>", app.len());
    let head = app.len();
    app.extend_from_slice(&0u64.to_le_bytes());
    for v in vals {
        v.extend_le(app);
    }
    let nbytes = (app.len() - head - 8) as u64;
    app[head..head + 8].copy_from_slice(&nbytes.to_le_bytes());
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

/// The `.vtp` document of one snapshot, ASCII encoding.
pub fn vtp_string(snap: &Snapshot) -> Result<String, VtkError> {
    let bytes = vtp_bytes(snap, VtkEncoding::Ascii)?;
    Ok(String::from_utf8(bytes).expect("the ASCII encoding writes only text"))
}

/// The `.vtp` document of one snapshot in the given encoding.
pub fn vtp_bytes(snap: &Snapshot, encoding: VtkEncoding) -> Result<Vec<u8>, VtkError> {
    snap.validate().map_err(|source| VtkError::Snapshot {
        time: snap.time,
        source,
    })?;
    let n = snap.len();
    let mut s = String::with_capacity(200 + n * 160);
    let mut appended = match encoding {
        VtkEncoding::Ascii => None,
        VtkEncoding::Binary => Some(Vec::with_capacity(48 + n * 97)),
    };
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
    push_array_enc(
        &mut s,
        appended.as_mut(),
        "Int64",
        "id",
        1,
        snap.id.iter().map(|&i| i as i64),
    );
    push_array_enc(
        &mut s,
        appended.as_mut(),
        "Float64",
        "radius",
        1,
        snap.radius.iter(),
    );
    push_array_enc(
        &mut s,
        appended.as_mut(),
        "Int32",
        "species",
        1,
        snap.species.iter().map(|&k| k as i32),
    );
    push_array_enc(
        &mut s,
        appended.as_mut(),
        "UInt8",
        "wall",
        1,
        snap.is_wall.iter().map(|&w| u8::from(w)),
    );
    push_array_enc(
        &mut s,
        appended.as_mut(),
        "Float64",
        "velocity",
        3,
        snap.velocity.iter().flatten(),
    );
    push_array_enc(
        &mut s,
        appended.as_mut(),
        "Float64",
        "angular_velocity",
        3,
        snap.angular_velocity.iter().flatten(),
    );
    s.push_str("      </PointData>\n");
    s.push_str("      <Points>\n");
    push_array_enc(
        &mut s,
        appended.as_mut(),
        "Float64",
        "Points",
        3,
        snap.position.iter().flatten(),
    );
    s.push_str("      </Points>\n");
    s.push_str("      <Verts>\n");
    push_array_enc(
        &mut s,
        appended.as_mut(),
        "Int64",
        "connectivity",
        1,
        0..n as i64,
    );
    push_array_enc(
        &mut s,
        appended.as_mut(),
        "Int64",
        "offsets",
        1,
        1..=n as i64,
    );
    s.push_str("      </Verts>\n");
    s.push_str("    </Piece>\n  </PolyData>\n");
    let mut bytes = s.into_bytes();
    if let Some(app) = appended {
        bytes.extend_from_slice(b"  <AppendedData encoding=\"raw\">\n   _");
        bytes.extend_from_slice(&app);
        bytes.extend_from_slice(b"\n  </AppendedData>\n");
    }
    bytes.extend_from_slice(b"</VTKFile>\n");
    Ok(bytes)
}

/// Writes one snapshot as an ASCII `.vtp` file (atomically).
pub fn write_vtp(path: &Path, snap: &Snapshot) -> Result<(), VtkError> {
    write_vtp_with(path, snap, VtkEncoding::Ascii)
}

/// Writes one snapshot as a `.vtp` file in the given encoding (atomically).
pub fn write_vtp_with(path: &Path, snap: &Snapshot, encoding: VtkEncoding) -> Result<(), VtkError> {
    let doc = vtp_bytes(snap, encoding)?;
    write_atomic(path, &doc).map_err(|source| VtkError::Io {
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

/// Writes `snap` as frame `k = frames.len()` of a series, `<dir>/<base>_<k:06>.vtp` (`dir`
/// created if missing), and appends `(time, file name)` to `frames`: the series of
/// [`VtkSeries`] with the list kept by the caller (a checkpointed recorder), which writes
/// the `.pvd` index ([`pvd_string`]) where and when it wants. Returns the path written.
pub fn write_frame(
    dir: &Path,
    base: &str,
    frames: &mut Vec<(f64, String)>,
    snap: &Snapshot,
    encoding: VtkEncoding,
) -> Result<PathBuf, VtkError> {
    std::fs::create_dir_all(dir).map_err(|source| VtkError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let name = format!("{base}_{:06}.vtp", frames.len());
    let path = dir.join(&name);
    write_vtp_with(&path, snap, encoding)?;
    frames.push((snap.time, name));
    Ok(path)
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
    encoding: VtkEncoding,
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
            encoding: VtkEncoding::Ascii,
        })
    }

    /// The same series writing its steps in `encoding` (ASCII unless set).
    pub fn with_encoding(mut self, encoding: VtkEncoding) -> Self {
        self.encoding = encoding;
        self
    }

    /// Writes the next step and updates the `.pvd`; returns the path of the `.vtp`.
    pub fn write_step(&mut self, snap: &Snapshot) -> Result<PathBuf, VtkError> {
        let path = write_frame(
            &self.dir,
            &self.base,
            &mut self.entries,
            snap,
            self.encoding,
        )?;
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
