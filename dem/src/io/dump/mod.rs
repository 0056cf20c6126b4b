//! Import of LAMMPS/LIGGGHTS `dump custom` text files, plain or gzip-compressed.
//!
//! A file holds one or more snapshots, each of the form
//!
//! ```text
//! ITEM: TIME                       (optional, `dump_modify time yes`)
//! 0.0123
//! ITEM: TIMESTEP
//! 769231
//! ITEM: NUMBER OF ATOMS
//! 7916
//! ITEM: BOX BOUNDS pp pp ff
//! 0 0.06
//! 0 0.04
//! 0 0.2
//! ITEM: ATOMS id type x y z vx vy vz radius
//! 1 3 0.00131766 0.00131793 0.000993962 0 0 0 0.001
//! ...
//! ```
//!
//! Columns are found by name in the `ITEM: ATOMS` header, in any order; extra columns are
//! ignored. Required: `id`, `type`, `vx vy vz` and at least one position axis (`x`, or
//! unwrapped `xu`, or scaled `xs`; the same for y and z). Optional:
//!
//! - position axes: LIGGGHTS' own averaging output has `id type z vx vy vz`. A missing axis
//!   is marked in [`DumpFrame::has_position`] and its coordinate is the box mid-plane, so a
//!   [`Snapshot`] stays well formed and everything that only bins along the present axes
//!   (depth profiles) is exact; whatever needs the missing axis (2-D maps, strips along it,
//!   VTK output) must ask [`DumpFrame::require_position`] first, which names the column.
//! - `radius` (or `diameter`): without it every atom's radius comes from
//!   [`ReadOptions::radius_of_type`]; a type with neither is an error naming the type, the
//!   file and the line. When the dump has the column, the column wins (it is what the run
//!   used, per atom) and the mapping is not consulted.
//! - `omegax omegay omegaz` (zero when absent).
//! - `fx fy fz` ([`DumpFrame::force`]): LAMMPS' `f`, the total force on the atom after every
//!   fix of that step (contacts, gravity, walls) [N]; all three or none.
//!
//! Box bounds: the three `lo hi` lines; an axis is periodic when its flag is `pp` (LAMMPS
//! flags `f`, `s`, `m` are non-periodic). Triclinic boxes (`xy xz yz`) are refused. Trailing
//! spaces and blank lines are accepted. Every error names the file and the line.
//!
//! A gzip file (recognised by its magic bytes `1f 8b`, whatever its name) is unpacked while it
//! is read ([`read_dump`]); other compressed formats are named in the error.
//! [`read_series`] reads numbered series (`flow_767308.dump`, `dump.*.txt`, `flow_*.dump.gz`,
//! ...) and sorts the snapshots by timestep; [`DumpFrame::to_snapshot`] converts to a
//! [`Snapshot`].

mod atoms;
mod parse;
mod series;

pub use parse::{parse_dump, parse_dump_with};
pub use series::{expand_pattern, read_series, read_series_with};

use crate::fields::Snapshot;
use std::collections::BTreeMap;
use std::io::Read;
use std::path::{Path, PathBuf};

/// The position column of each axis, as messages name it.
pub const AXIS_COLUMNS: [&str; 3] = ["x (or xu, xs)", "y (or yu, ys)", "z (or zu, zs)"];

/// Errors of the dump reader.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DumpError {
    /// The file could not be read.
    #[error("reading {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// Malformed content.
    #[error("{path}:{line}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// Line number (1-based).
        line: usize,
        /// What is wrong and what was expected.
        message: String,
    },
    /// A required column is not in the `ITEM: ATOMS` header.
    #[error(
        "{path}:{line}: column `{column}` missing in the ITEM: ATOMS header (columns: {found})"
    )]
    MissingColumn {
        /// The file.
        path: PathBuf,
        /// Line of the header.
        line: usize,
        /// The missing column (or alternatives).
        column: &'static str,
        /// The columns present.
        found: String,
    },
    /// The same timestep twice in a series.
    #[error("timestep {timestep} appears twice: {first} and {second}")]
    DuplicateTimestep {
        /// The timestep.
        timestep: u64,
        /// First file.
        first: PathBuf,
        /// Second file.
        second: PathBuf,
    },
    /// A snapshot's time cannot be determined.
    #[error(
        "{path}: timestep {timestep} has no ITEM: TIME; give the time-step size (--timestep-size) to get t = step x dt"
    )]
    NoTime {
        /// The file.
        path: PathBuf,
        /// The timestep.
        timestep: u64,
    },
    /// An atom whose radius is neither in the dump nor in [`ReadOptions::radius_of_type`].
    #[error(
        "{path}:{line}: atom type {atom_type} has no radius: the ITEM: ATOMS header has no \
         `radius` (or `diameter`) column and no radius is given for type {atom_type} (types \
         with a radius: {known}; give one per type, e.g. --radius-of-type {atom_type}=0.001)"
    )]
    NoRadius {
        /// The file.
        path: PathBuf,
        /// Line of the first atom of that type.
        line: usize,
        /// The atom type.
        atom_type: u32,
        /// The types the mapping has (comma-separated, `` when none).
        known: String,
    },
    /// A position axis that a use needs is not in the dump.
    #[error(
        "{path}:{line}: {needed_for} needs the position column `{column}`, which the ITEM: ATOMS \
         header lacks (columns: {found})"
    )]
    MissingPosition {
        /// The file.
        path: PathBuf,
        /// Line of the snapshot's `ITEM: TIMESTEP`.
        line: usize,
        /// The missing column (with its alternatives).
        column: &'static str,
        /// What needs it.
        needed_for: String,
        /// The columns present.
        found: String,
    },
    /// A gzip file whose stream cannot be unpacked.
    #[error("{path}: the file is gzip-compressed but its stream cannot be unpacked: {source}")]
    Gzip {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A glob pattern matched nothing.
    #[error("no file matches {0}")]
    NoMatch(String),
    /// A value out of range in the conversion options.
    #[error("{field} = {value} is out of range (allowed: {allowed})")]
    OutOfRange {
        /// The option.
        field: &'static str,
        /// Its value.
        value: String,
        /// The allowed range.
        allowed: &'static str,
    },
}

/// One snapshot of a dump file, as read.
#[derive(Debug, Clone, PartialEq)]
pub struct DumpFrame {
    /// The file it came from.
    pub source: PathBuf,
    /// Line of its `ITEM: TIMESTEP`.
    pub line: usize,
    /// The timestep number.
    pub timestep: u64,
    /// The simulated time from `ITEM: TIME`, where present [s].
    pub time: Option<f64>,
    /// Lower box corner [m].
    pub box_lo: [f64; 3],
    /// Upper box corner [m].
    pub box_hi: [f64; 3],
    /// Periodicity per axis (`pp` flags).
    pub periodic: [bool; 3],
    /// Column names of the `ITEM: ATOMS` header.
    pub columns: Vec<String>,
    /// Atom ids.
    pub id: Vec<u64>,
    /// Atom types (LAMMPS numbering, from 1).
    pub atom_type: Vec<u32>,
    /// Which position axes (x, y, z) the dump has. A missing axis holds the box mid-plane
    /// `(lo + hi) / 2` in [`DumpFrame::position`] (and in the snapshot): a placeholder that
    /// keeps every particle inside the box, never data; see [`DumpFrame::require_position`].
    pub has_position: [bool; 3],
    /// The column the radii come from (`radius` or `diameter`); `None`: from
    /// [`ReadOptions::radius_of_type`].
    pub radius_column: Option<String>,
    /// Positions [m] (unscaled; a missing axis at the box mid-plane).
    pub position: Vec<[f64; 3]>,
    /// Velocities [m/s].
    pub velocity: Vec<[f64; 3]>,
    /// Angular velocities [rad/s] (zero where the dump has no `omega` columns).
    pub angular_velocity: Vec<[f64; 3]>,
    /// Radii [m].
    pub radius: Vec<f64>,
    /// Forces `fx fy fz` [N] where the dump has them: LAMMPS' per-atom `f`, the total force on
    /// the atom after all fixes of that step.
    pub force: Option<Vec<[f64; 3]>>,
}

/// How dump files are read.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ReadOptions {
    /// Radius [m] per atom type, for dumps without a `radius` (or `diameter`) column (a
    /// column, where present, wins).
    pub radius_of_type: BTreeMap<u32, f64>,
}

impl ReadOptions {
    /// Checks the radii: types from 1, radii finite and > 0.
    pub fn validate(&self) -> Result<(), DumpError> {
        for (&t, &r) in &self.radius_of_type {
            if t == 0 {
                return Err(DumpError::OutOfRange {
                    field: "radius of type: type",
                    value: "0".into(),
                    allowed: "atom types from 1",
                });
            }
            if !(r > 0.0 && r.is_finite()) {
                return Err(DumpError::OutOfRange {
                    field: "radius of type: radius",
                    value: format!("{t}={r}"),
                    allowed: "finite, > 0 m",
                });
            }
        }
        Ok(())
    }
}

/// How dump atoms become snapshot particles.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ImportOptions {
    /// Atom types that are wall particles (frozen base, walls).
    pub wall_types: Vec<u32>,
    /// Time-step size [s] for `t = timestep x dt` where the dump has no `ITEM: TIME`.
    pub timestep_size: Option<f64>,
    /// Subtracted from every time [s] (e.g. the moment the flow started), default 0.
    pub time_offset: f64,
}

impl DumpFrame {
    /// Number of atoms.
    pub fn len(&self) -> usize {
        self.id.len()
    }

    /// Whether the frame holds no atom.
    pub fn is_empty(&self) -> bool {
        self.id.is_empty()
    }

    /// The frame's time: `ITEM: TIME` if present, else `timestep x dt`, minus the offset.
    pub fn time(&self, opts: &ImportOptions) -> Result<f64, DumpError> {
        let t = match (self.time, opts.timestep_size) {
            (Some(t), _) => t,
            (None, Some(dt)) => self.timestep as f64 * dt,
            (None, None) => {
                return Err(DumpError::NoTime {
                    path: self.source.clone(),
                    timestep: self.timestep,
                });
            }
        };
        Ok(t - opts.time_offset)
    }

    /// An error naming the missing column unless the dump has the position axis `axis`
    /// (0 = x, 1 = y, 2 = z); `needed_for` says what needs it ("strips along x").
    pub fn require_position(&self, axis: usize, needed_for: &str) -> Result<(), DumpError> {
        if self.has_position[axis] {
            return Ok(());
        }
        Err(DumpError::MissingPosition {
            path: self.source.clone(),
            line: self.line,
            column: AXIS_COLUMNS[axis],
            needed_for: needed_for.to_string(),
            found: self.columns.join(" "),
        })
    }

    /// Converts to a [`Snapshot`] (a missing position axis at the box mid-plane, see
    /// [`DumpFrame::has_position`]; forces stay in the frame): species = type - 1, `is_wall` for the `wall_types`.
    pub fn to_snapshot(&self, opts: &ImportOptions) -> Result<Snapshot, DumpError> {
        if let Some(dt) = opts.timestep_size
            && !(dt > 0.0 && dt.is_finite())
        {
            return Err(DumpError::OutOfRange {
                field: "timestep size",
                value: dt.to_string(),
                allowed: "finite, > 0 s",
            });
        }
        Ok(Snapshot {
            time: self.time(opts)?,
            id: self.id.clone(),
            position: self.position.clone(),
            velocity: self.velocity.clone(),
            angular_velocity: self.angular_velocity.clone(),
            radius: self.radius.clone(),
            species: self
                .atom_type
                .iter()
                .map(|&t| t.saturating_sub(1))
                .collect(),
            is_wall: self
                .atom_type
                .iter()
                .map(|t| opts.wall_types.contains(t))
                .collect(),
            box_lo: self.box_lo,
            box_hi: self.box_hi,
            periodic: self.periodic,
        })
    }
}

/// Reads every snapshot of one dump file (plain text, or gzip by its magic bytes).
pub fn read_dump(path: impl AsRef<Path>) -> Result<Vec<DumpFrame>, DumpError> {
    read_dump_with(path, &ReadOptions::default())
}

/// [`read_dump`] with read options (a radius per atom type).
pub fn read_dump_with(
    path: impl AsRef<Path>,
    opts: &ReadOptions,
) -> Result<Vec<DumpFrame>, DumpError> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|source| DumpError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let bytes = gunzip_if_gzip(bytes, path)?;
    let text = dump_text(&bytes, path)?;
    parse_dump_with(text, path, opts)
}

/// The bytes unpacked when they start with the gzip magic `1f 8b` (every member of a
/// multi-member file, as `gunzip` does), else unchanged.
pub fn gunzip_if_gzip(bytes: Vec<u8>, path: &Path) -> Result<Vec<u8>, DumpError> {
    if !bytes.starts_with(GZIP_MAGIC) {
        return Ok(bytes);
    }
    let mut out = Vec::with_capacity(bytes.len().saturating_mul(4));
    flate2::read::MultiGzDecoder::new(&bytes[..])
        .read_to_end(&mut out)
        .map_err(|source| DumpError::Gzip {
            path: path.to_path_buf(),
            source,
        })?;
    Ok(out)
}

const GZIP_MAGIC: &[u8] = b"\x1f\x8b";

/// The bytes of a dump file as text, or an error that says what the file is instead: a gzip
/// or other compressed file (by its magic number), or text that is not UTF-8 (with the line).
/// [`read_dump`] unpacks gzip before it calls this.
pub fn dump_text<'a>(bytes: &'a [u8], path: &Path) -> Result<&'a str, DumpError> {
    let parse = |line: usize, message: String| DumpError::Parse {
        path: path.to_path_buf(),
        line,
        message,
    };
    let compressed = [
        (GZIP_MAGIC, "gzip", "gunzip"),
        (&b"BZh"[..], "bzip2", "bunzip2"),
        (&b"\xfd7zXZ\x00"[..], "xz", "unxz"),
        (&b"\x28\xb5\x2f\xfd"[..], "zstd", "unzstd"),
    ];
    for (magic, kind, tool) in compressed {
        if bytes.starts_with(magic) {
            return Err(parse(
                1,
                format!(
                    "the file is {kind}-compressed; dumps are read as text (or gzip, through \
                     read_dump): decompress it first (`{tool} {}`)",
                    path.display()
                ),
            ));
        }
    }
    std::str::from_utf8(bytes).map_err(|e| {
        let at = e.valid_up_to();
        let line = bytes[..at].iter().filter(|&&b| b == b'\n').count() + 1;
        parse(
            line,
            format!(
                "byte {at} (0x{:02x}) is not UTF-8 text: not a `dump custom` text file",
                bytes[at]
            ),
        )
    })
}
