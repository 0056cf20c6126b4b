//! Reader of LAMMPS/LIGGGHTS data files (`write_data`, `read_data`) of the granular atom
//! style, to start a run from another code's state.
//!
//! ```text
//! LAMMPS data file via write_data, ...       (title line, ignored)
//!
//! 4374 atoms
//! 2 atom types
//! 0 0.04 xlo xhi
//! 0 0.02 ylo yhi
//! 0 0.2 zlo zhi
//!
//! Masses                                      (optional: checked, not used)
//! 1 1.047e-05
//!
//! Atoms # granular                            (or `# sphere`, or no comment)
//! id type diameter density x y z [ix iy iz]
//!
//! Velocities                                  (optional; zero when absent)
//! id vx vy vz wx wy wz
//! ```
//!
//! SI units throughout (`units si`, as LIGGGHTS writes them). Header lines: `N atoms`,
//! `M atom types`, the three `lo hi` box lines; zero counts of bonds, angles, dihedrals and
//! impropers (and their types) are accepted, anything else in the header is refused, and so
//! are tilt factors (`xy xz yz`: triclinic boxes). The `Atoms` section's style comment, where
//! present, must be `granular` or `sphere` (the same columns: LIGGGHTS' `granular` is LAMMPS'
//! `sphere`); LIGGGHTS 3.8 writes none, and then the columns are read as those. Image flags
//! `ix iy iz` are checked as integers and dropped: the positions are the wrapped ones a run
//! starts from. `Pair Coeffs` and the other force-field sections are skipped; an unknown
//! section is refused with the list of known ones. Every error names the file, the line and
//! the field; the atom count is checked against the file's length before anything is
//! allocated for it.

use crate::error::{DemError, Result};
use std::collections::HashMap;
use std::path::Path;

/// One atom of a data file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DataAtom {
    /// Atom id.
    pub id: u64,
    /// Atom type (1-based, as in LAMMPS).
    pub atom_type: u32,
    /// Diameter [m].
    pub diameter: f64,
    /// Density [kg/m^3].
    pub density: f64,
    /// Position [m].
    pub position: [f64; 3],
    /// Velocity [m/s] (zero when the file has no Velocities section).
    pub velocity: [f64; 3],
    /// Angular velocity [rad/s].
    pub angular_velocity: [f64; 3],
}

/// The content of a data file.
#[derive(Debug, Clone, PartialEq)]
pub struct LammpsData {
    /// Number of atom types.
    pub n_types: u32,
    /// Lower box corner [m].
    pub lo: [f64; 3],
    /// Upper box corner [m].
    pub hi: [f64; 3],
    /// Atoms in file order.
    pub atoms: Vec<DataAtom>,
}

/// The atom styles whose `Atoms` lines are `id type diameter density x y z [ix iy iz]`.
pub const SUPPORTED_STYLES: [&str; 2] = ["granular", "sphere"];

/// Sections that hold no per-atom state and are skipped.
const SKIPPED_SECTIONS: [&str; 14] = [
    "Pair Coeffs",
    "PairIJ Coeffs",
    "Bond Coeffs",
    "Angle Coeffs",
    "Dihedral Coeffs",
    "Improper Coeffs",
    "Bonds",
    "Angles",
    "Dihedrals",
    "Impropers",
    "Atom Type Labels",
    "Bond Type Labels",
    "Angle Type Labels",
    "Dihedral Type Labels",
];

/// Reads a data file from disk; errors name the path.
pub fn read_data(path: impl AsRef<Path>) -> Result<LammpsData> {
    let path = path.as_ref();
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| err(&name, 1, "file", format!("cannot be read as text: {e}")))?;
    LammpsData::parse(&text, &name)
}

fn err(src: &str, line: usize, field: &str, reason: impl Into<String>) -> DemError {
    DemError::DataFile {
        source_name: src.to_string(),
        line,
        field: field.to_string(),
        reason: reason.into(),
    }
}

fn num<T: std::str::FromStr>(src: &str, line: usize, field: &str, s: &str) -> Result<T> {
    s.parse::<T>()
        .map_err(|_| err(src, line, field, format!("`{s}` is not a valid number")))
}

/// A finite real number (positions, velocities and box bounds; `inf` and `nan` parse as f64
/// but describe no state).
fn fnum(src: &str, line: usize, field: &str, s: &str) -> Result<f64> {
    let v: f64 = num(src, line, field, s)?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(err(
            src,
            line,
            field,
            format!("`{s}` is not a finite number"),
        ))
    }
}

/// A finite number > 0 (diameters, densities, masses).
fn positive(src: &str, line: usize, field: &str, s: &str) -> Result<f64> {
    let v = fnum(src, line, field, s)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(err(src, line, field, format!("{v} (allowed: > 0)")))
    }
}

#[derive(PartialEq, Clone, Copy)]
enum Sec {
    Header,
    Masses,
    Atoms,
    Velocities,
    Skip,
}

/// What the header has said so far.
struct Header {
    n_atoms: Option<usize>,
    n_types: u32,
    lo: [f64; 3],
    hi: [f64; 3],
}

impl Header {
    fn line(&mut self, src: &str, ln: usize, w: &[&str], text_len: usize) -> Result<()> {
        const ZERO_OK: [&str; 8] = [
            "bonds",
            "bond types",
            "angles",
            "angle types",
            "dihedrals",
            "dihedral types",
            "impropers",
            "improper types",
        ];
        let rest = w[1..].join(" ");
        if w.len() == 2 && w[1] == "atoms" {
            let n: usize = num(src, ln, "atoms", w[0])?;
            // An atom line holds at least 7 values and separators (14 bytes): a count the
            // file has no room for is refused before anything is allocated for it.
            if n > text_len / 14 {
                return Err(err(
                    src,
                    ln,
                    "atoms",
                    format!(
                        "{n} atoms: the file ({text_len} bytes) has room for at most {} atom \
                         lines",
                        text_len / 14
                    ),
                ));
            }
            self.n_atoms = Some(n);
        } else if w.len() == 3 && rest == "atom types" {
            let n: u32 = num(src, ln, "atom types", w[0])?;
            if n == 0 {
                return Err(err(src, ln, "atom types", "0 (allowed: >= 1)"));
            }
            self.n_types = n;
        } else if w.len() == 4 && ["xlo", "ylo", "zlo"].contains(&w[2]) {
            let k = ["xlo", "ylo", "zlo"]
                .iter()
                .position(|x| *x == w[2])
                .expect("matched");
            if w[3] != ["xhi", "yhi", "zhi"][k] {
                return Err(err(
                    src,
                    ln,
                    w[3],
                    format!("expected `{} {}`", w[2], ["xhi", "yhi", "zhi"][k]),
                ));
            }
            self.lo[k] = fnum(src, ln, w[2], w[0])?;
            self.hi[k] = fnum(src, ln, w[3], w[1])?;
            if self.hi[k] <= self.lo[k] {
                return Err(err(
                    src,
                    ln,
                    w[3],
                    format!("{} must be > {} ({})", self.hi[k], w[2], self.lo[k]),
                ));
            }
        } else if w.len() == 6 && w[3..] == ["xy", "xz", "yz"] {
            return Err(err(
                src,
                ln,
                "xy xz yz",
                "tilt factors (a triclinic box) are not supported: the box must be orthogonal",
            ));
        } else if ZERO_OK.contains(&rest.as_str()) {
            let n: u64 = num(src, ln, &rest, w[0])?;
            if n != 0 {
                return Err(err(
                    src,
                    ln,
                    &rest,
                    format!("{n} (allowed: 0; molecular topology is not supported)"),
                ));
            }
        } else {
            return Err(err(
                src,
                ln,
                "header",
                format!(
                    "`{}` (allowed: `N atoms`, `M atom types`, `lo hi xlo xhi` (and y, z), zero \
                     counts of bonds, angles, dihedrals, impropers)",
                    w.join(" ")
                ),
            ));
        }
        Ok(())
    }
}

impl LammpsData {
    /// Parses the text of a data file; `source_name` names it in errors.
    pub fn parse(text: &str, source_name: &str) -> Result<Self> {
        let src = source_name;
        let mut h = Header {
            n_atoms: None,
            n_types: 1,
            lo: [f64::NAN; 3],
            hi: [f64::NAN; 3],
        };
        let mut atoms: Vec<DataAtom> = Vec::new();
        let mut ids: HashMap<u64, usize> = HashMap::new();
        let mut atom_lines: Vec<usize> = Vec::new();
        let mut vel: HashMap<u64, ([f64; 3], [f64; 3], usize)> = HashMap::new();
        let mut sec = Sec::Header;
        let mut seen_atoms = false;
        for (ln0, raw) in text.lines().enumerate().skip(1) {
            let ln = ln0 + 1;
            let (body, comment) = match raw.split_once('#') {
                Some((b, c)) => (b.trim(), Some(c.trim())),
                None => (raw.trim(), None),
            };
            if body.is_empty() {
                continue;
            }
            let w: Vec<&str> = body.split_whitespace().collect();
            // Section keywords start with a capital letter; data lines with a number.
            if w[0].starts_with(|c: char| c.is_ascii_uppercase()) {
                sec = match body {
                    "Atoms" => {
                        if let Some(style) = comment.filter(|c| !c.is_empty())
                            && !SUPPORTED_STYLES.contains(&style)
                        {
                            return Err(err(
                                src,
                                ln,
                                "Atoms",
                                format!(
                                    "atom style `{style}` is not supported (supported: {}, \
                                     whose lines are `id type diameter density x y z [ix iy iz]`)",
                                    SUPPORTED_STYLES.join(", ")
                                ),
                            ));
                        }
                        if seen_atoms {
                            return Err(err(src, ln, "Atoms", "a second Atoms section"));
                        }
                        seen_atoms = true;
                        let Some(n) = h.n_atoms else {
                            return Err(err(
                                src,
                                ln,
                                "atoms",
                                "the header has no `N atoms` line before the Atoms section",
                            ));
                        };
                        atoms.reserve_exact(n);
                        atom_lines.reserve_exact(n);
                        Sec::Atoms
                    }
                    "Velocities" => Sec::Velocities,
                    "Masses" => Sec::Masses,
                    s if SKIPPED_SECTIONS.contains(&s) => Sec::Skip,
                    s => {
                        return Err(err(
                            src,
                            ln,
                            "section",
                            format!(
                                "`{s}` (known: Atoms, Velocities, Masses, {})",
                                SKIPPED_SECTIONS.join(", ")
                            ),
                        ));
                    }
                };
                continue;
            }
            match sec {
                Sec::Header => h.line(src, ln, &w, text.len())?,
                Sec::Masses => {
                    if w.len() != 2 {
                        return Err(err(
                            src,
                            ln,
                            "Masses",
                            format!("{} columns; expected `type mass`", w.len()),
                        ));
                    }
                    let t: u32 = num(src, ln, "type", w[0])?;
                    if t == 0 || t > h.n_types {
                        return Err(err(
                            src,
                            ln,
                            "type",
                            format!("{t} outside 1..={}", h.n_types),
                        ));
                    }
                    positive(src, ln, "mass", w[1])?;
                }
                Sec::Atoms => {
                    if w.len() != 7 && w.len() != 10 {
                        return Err(err(
                            src,
                            ln,
                            "Atoms",
                            format!(
                                "{} columns; expected `id type diameter density x y z [ix iy iz]`",
                                w.len()
                            ),
                        ));
                    }
                    let id: u64 = num(src, ln, "id", w[0])?;
                    let atom_type: u32 = num(src, ln, "type", w[1])?;
                    if atom_type == 0 || atom_type > h.n_types {
                        return Err(err(
                            src,
                            ln,
                            "type",
                            format!("{atom_type} outside 1..={}", h.n_types),
                        ));
                    }
                    let diameter = positive(src, ln, "diameter", w[2])?;
                    let density = positive(src, ln, "density", w[3])?;
                    let position = [
                        fnum(src, ln, "x", w[4])?,
                        fnum(src, ln, "y", w[5])?,
                        fnum(src, ln, "z", w[6])?,
                    ];
                    if w.len() == 10 {
                        for (k, name) in ["ix", "iy", "iz"].iter().enumerate() {
                            num::<i64>(src, ln, name, w[7 + k])?;
                        }
                    }
                    if atoms.len() == h.n_atoms.unwrap_or(0) {
                        return Err(err(
                            src,
                            ln,
                            "Atoms",
                            format!("more atom lines than the header's {} atoms", atoms.len()),
                        ));
                    }
                    if let Some(first) = ids.insert(id, ln) {
                        return Err(err(
                            src,
                            ln,
                            "id",
                            format!("atom {id} appears twice (first on line {first})"),
                        ));
                    }
                    atom_lines.push(ln);
                    atoms.push(DataAtom {
                        id,
                        atom_type,
                        diameter,
                        density,
                        position,
                        velocity: [0.0; 3],
                        angular_velocity: [0.0; 3],
                    });
                }
                Sec::Velocities => {
                    if w.len() != 7 {
                        return Err(err(
                            src,
                            ln,
                            "Velocities",
                            format!("{} columns; expected `id vx vy vz wx wy wz`", w.len()),
                        ));
                    }
                    let id: u64 = num(src, ln, "id", w[0])?;
                    let mut v = [0.0; 6];
                    for (k, name) in ["vx", "vy", "vz", "wx", "wy", "wz"].iter().enumerate() {
                        v[k] = fnum(src, ln, name, w[k + 1])?;
                    }
                    if let Some(old) = vel.insert(id, ([v[0], v[1], v[2]], [v[3], v[4], v[5]], ln))
                    {
                        return Err(err(
                            src,
                            ln,
                            "id",
                            format!(
                                "velocity of atom {id} given twice (first on line {})",
                                old.2
                            ),
                        ));
                    }
                }
                Sec::Skip => {}
            }
        }
        let last = text.lines().count().max(1);
        if h.lo.iter().chain(&h.hi).any(|v| v.is_nan()) {
            return Err(err(
                src,
                last,
                "xlo xhi / ylo yhi / zlo zhi",
                "box bounds missing",
            ));
        }
        let (lo, hi) = (h.lo, h.hi);
        let box_max = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
        for (a, &line) in atoms.iter().zip(&atom_lines) {
            if a.diameter > 2.0 * box_max {
                return Err(err(
                    src,
                    line,
                    "diameter",
                    format!(
                        "atom {}: diameter {} is larger than the box ({box_max} m)",
                        a.id, a.diameter
                    ),
                ));
            }
            for k in 0..3 {
                let slack = 1e-9 * (hi[k] - lo[k]);
                if !(a.position[k] >= lo[k] - slack && a.position[k] <= hi[k] + slack) {
                    return Err(err(
                        src,
                        line,
                        ["x", "y", "z"][k],
                        format!(
                            "atom {}: {} outside the box [{}, {}]",
                            a.id, a.position[k], lo[k], hi[k]
                        ),
                    ));
                }
            }
        }
        match h.n_atoms {
            None => return Err(err(src, last, "atoms", "the header has no `N atoms` line")),
            Some(n) if n != atoms.len() => {
                return Err(err(
                    src,
                    last,
                    "atoms",
                    format!("header says {n} atoms, Atoms section has {}", atoms.len()),
                ));
            }
            Some(_) => {}
        }
        for a in &mut atoms {
            if let Some((v, w, _)) = vel.remove(&a.id) {
                a.velocity = v;
                a.angular_velocity = w;
            }
        }
        if let Some((id, (_, _, ln))) = vel.into_iter().min_by_key(|e| e.1.2) {
            return Err(err(
                src,
                ln,
                "id",
                format!("velocity for atom {id}, which is not in Atoms"),
            ));
        }
        Ok(Self {
            n_types: h.n_types,
            lo,
            hi,
            atoms,
        })
    }
}
