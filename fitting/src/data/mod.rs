//! Datasets: `dataset.toml` + a profile CSV, loaded, validated and written.
//!
//! A dataset holds depth profiles `c(y, t)` of the small-species fraction in a flowing layer that
//! started from a known (usually well-mixed) state. The format:
//!
//! ```toml
//! name = "my-run"
//! description = "Periodic chute, 2 mm / 4 mm glass beads"
//!
//! [mixture]
//! d_small = 0.002   # m
//! d_large = 0.004   # m
//! c_mean = 0.5      # depth-averaged small-species fraction
//!
//! [flow]
//! height = 0.03     # m, depth of the flowing layer
//!
//! [files]
//! profiles = "profiles.csv"
//!
//! [units]           # optional: the unit of each CSV column (written by segflow)
//! t = "s"
//! y = "m"
//! c = "1"           # "1": dimensionless
//!
//! [provenance]      # optional, free form (DEM code, run, seed, ...)
//! code = "segflow-dem"
//! ```
//!
//! The `[units]` table says what the columns are in (SI, [`COLUMN_UNITS`]); the reader accepts
//! only those units, so a table that names another (`t = "ms"`) is an error naming the key.
//!
//! The CSV has the columns `t` (s), `y` [m above the base, centre of a bin], `c` (bin average),
//! `c_err` (one standard deviation), `gamma_dot` [1/s] and optionally `T` [m^2/s^2, granular
//! temperature], `vx` [m/s, mean streamwise velocity], `phi` (solid volume fraction). The bins
//! are equal and tile `[0, height]`; every time carries the same bins; the earliest time is the
//! initial condition. [`Dataset::load`] rejects anything else with the file, line and column.
//!
//! Files: this one (the types, the TOML header, loading and writing), [`rows`] (the CSV
//! reader and the checks of each row), [`profiles`] (the gridded view and its structure
//! checks).

mod noise;
mod profiles;
mod rows;

pub use noise::NoiseGrid;
pub use profiles::Profiles;
use profiles::build_profiles;
use rows::{check_row, read_csv};

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Free-form provenance of a dataset (DEM code, case file, seed, ...), stored as the optional
/// `[provenance]` table of `dataset.toml`.
pub type Provenance = toml::Table;

/// One row of the profile CSV: one bin at one time.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// Time since the start of the flow (s), `>= 0`.
    pub t: f64,
    /// Bin centre, height above the base (m), in `[0, height]`.
    pub y: f64,
    /// Bin-averaged small-species volume fraction (dimensionless; noise may push it slightly
    /// outside `[0, 1]`).
    pub c: f64,
    /// One standard deviation of `c`, `> 0`.
    pub c_err: f64,
    /// Measured local shear rate [1/s], `>= 0`.
    pub gamma_dot: f64,
    /// Granular temperature [m^2/s^2], `> 0` (CSV column `T`).
    pub temperature: Option<f64>,
    /// Mean streamwise velocity [m/s] (CSV column `vx`).
    pub vx: Option<f64>,
    /// Solid volume fraction, in `(0, 1]` (CSV column `phi`).
    pub phi: Option<f64>,
    /// Further optional columns by name (one of [`EXTRA_COLUMNS`]): measurement flags and
    /// direct measurements that the fit does not need but the diagnosis and the reports use.
    #[serde(default)]
    pub extra: BTreeMap<String, f64>,
}

impl Row {
    /// The value of an extra column on this row.
    pub fn get(&self, column: &str) -> Option<f64> {
        self.extra.get(column).copied()
    }
}

/// Extra optional CSV columns, with their meaning (documented in tests/data/README.md):
///
/// - `boundary`: fraction of the frames of the profile window in which the bin lay in a
///   boundary layer (at least half of it within `d_large` of the base or of the free
///   surface found in that frame: a large sphere cannot be centred closer than
///   `d_large / 2`, its volume reaches `d_large`), in `[0, 1]`; bins with a time-mean fraction `>= 1/2` are left out of the fit by
///   default.
/// - `c_err_rep`: across-replica standard error of `c` (datasets averaged over independent
///   realisations), `> 0`.
/// - `p`: pressure [Pa], `>= 0`.
/// - `I`: inertial number `gamma_dot d / sqrt(p / rho_s)`, `>= 0`.
/// - `w_s`: measured segregation velocity of the small species relative to the mixture
///   [m/s, positive downward, as `w`].
/// - `D_msd`: diffusivity from the mean-square displacement normal to the base [m^2/s],
///   `>= 0`.
/// - `p_err`: standard error of `p` [Pa] (the error model of `c`), `>= 0`.
pub const EXTRA_COLUMNS: [&str; 9] = [
    "boundary",
    "c_err_rep",
    "p",
    "I",
    "w_s",
    "w_s_err",
    "D_msd",
    "D_msd_err",
    "p_err",
];

/// A dataset: the mixture, the flow depth and the profile rows.
///
/// Construct it in code (all fields are public) and write it with [`Dataset::write`], or read
/// one with [`Dataset::load`]. [`Dataset::profiles`] checks the structure and gives the gridded
/// view that the fits use.
#[derive(Debug, Clone, PartialEq)]
pub struct Dataset {
    /// Short name (used in reports).
    pub name: String,
    /// One-line description.
    pub description: String,
    /// Diameter of the small species (m), `> 0`.
    pub d_small: f64,
    /// Diameter of the large species (m), `> d_small`.
    pub d_large: f64,
    /// Depth-averaged small-species volume fraction, in `(0, 1)`.
    pub c_mean: f64,
    /// Depth of the flowing layer (m), `> 0`.
    pub height: f64,
    /// The profile rows, in file order.
    pub rows: Vec<Row>,
    /// Optional free-form provenance (the `[provenance]` table).
    pub provenance: Option<Provenance>,
}

/// What went wrong reading, checking or writing a dataset. Every variant names the file (or
/// the dataset) and, for CSV content, the line and column.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DataError {
    /// A file could not be read.
    #[error("reading {path}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A file could not be written.
    #[error("writing {path}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// `dataset.toml` is not valid TOML or has unknown, missing or mistyped keys.
    #[error("{path}: {message}")]
    Toml {
        /// The file.
        path: PathBuf,
        /// The parser's message, which names the key and the line.
        message: String,
    },
    /// A `dataset.toml` value is outside its allowed range.
    #[error("{path}: key `{key}` = {value} is out of range (allowed: {allowed})")]
    KeyOutOfRange {
        /// The file.
        path: PathBuf,
        /// The key, with its table (`mixture.d_small`).
        key: &'static str,
        /// The value found.
        value: f64,
        /// The allowed range, in words.
        allowed: &'static str,
    },
    /// The CSV header lacks a required column.
    #[error("{path}, line 1: missing column `{column}` (required: t, y, c, c_err, gamma_dot)")]
    MissingColumn {
        /// The file.
        path: PathBuf,
        /// The missing column.
        column: &'static str,
    },
    /// The CSV header has a column that is not known.
    #[error(
        "{path}, line 1: unknown column `{column}` (known: t, y, c, c_err, gamma_dot, T, vx, phi, \
         boundary, c_err_rep, p, I, w_s, w_s_err, D_msd, D_msd_err, p_err)"
    )]
    UnknownColumn {
        /// The file.
        path: PathBuf,
        /// The unknown column.
        column: String,
    },
    /// The CSV header names a column twice.
    #[error("{path}, line 1: column `{column}` appears twice")]
    DuplicateColumn {
        /// The file.
        path: PathBuf,
        /// The repeated column.
        column: String,
    },
    /// The CSV is malformed (wrong number of fields, bad encoding).
    #[error("{path}, line {line}: {message}")]
    Csv {
        /// The file.
        path: PathBuf,
        /// The line (1-based; the header is line 1).
        line: u64,
        /// What the CSV reader reported.
        message: String,
    },
    /// A cell is not a number, or is NaN or infinite.
    #[error("{path}, line {line}, column `{column}`: `{text}` is not a finite number")]
    NotANumber {
        /// The file.
        path: PathBuf,
        /// The line (1-based).
        line: u64,
        /// The column.
        column: &'static str,
        /// The cell's text.
        text: String,
    },
    /// A cell is outside its allowed range.
    #[error("{path}, line {line}, column `{column}`: {value} is out of range (allowed: {allowed})")]
    ValueOutOfRange {
        /// The file (or the dataset's name for an in-memory dataset).
        path: PathBuf,
        /// The line (1-based; for an in-memory dataset the row index + 2).
        line: u64,
        /// The column.
        column: &'static str,
        /// The value found.
        value: f64,
        /// The allowed range, in words.
        allowed: String,
    },
    /// The bins of a profile are not equal bins tiling `[0, height]`, or differ between times.
    #[error("{path}, line {line}, column `y`: {message}")]
    Bins {
        /// The file.
        path: PathBuf,
        /// The line of the offending row (1-based).
        line: u64,
        /// What is wrong.
        message: String,
    },
    /// A column that is optional is present on some rows only (in-memory datasets).
    #[error(
        "{path}, line {line}, column `{column}`: value missing (the column is set on other rows)"
    )]
    PartialColumn {
        /// The dataset.
        path: PathBuf,
        /// The line (row index + 2).
        line: u64,
        /// The column.
        column: &'static str,
    },
    /// There is no initial profile, or no later profile to fit.
    #[error("{path}: {message}")]
    Profiles {
        /// The file.
        path: PathBuf,
        /// What is missing.
        message: String,
    },
}

/// The `dataset.toml` file as written on disk.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TomlFile {
    name: String,
    #[serde(default)]
    description: String,
    mixture: TomlMixture,
    flow: TomlFlow,
    files: TomlFiles,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    units: Option<BTreeMap<String, String>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    provenance: Option<toml::Table>,
}

/// The unit of every profile column (`"1"`: dimensionless), as the optional `[units]` table
/// of `dataset.toml` states them.
pub const COLUMN_UNITS: [(&str, &str); 17] = [
    ("t", "s"),
    ("y", "m"),
    ("c", "1"),
    ("c_err", "1"),
    ("gamma_dot", "1/s"),
    ("T", "m^2/s^2"),
    ("vx", "m/s"),
    ("phi", "1"),
    ("boundary", "1"),
    ("c_err_rep", "1"),
    ("p", "Pa"),
    ("I", "1"),
    ("w_s", "m/s"),
    ("w_s_err", "m/s"),
    ("D_msd", "m^2/s"),
    ("D_msd_err", "m^2/s"),
    ("p_err", "Pa"),
];

/// The unit of the profile column `column` ([`COLUMN_UNITS`]).
pub fn column_unit(column: &str) -> Option<&'static str> {
    COLUMN_UNITS
        .iter()
        .find(|(c, _)| *c == column)
        .map(|(_, u)| *u)
}

/// Checks a `[units]` table: known columns in the units the reader assumes.
fn check_units(path: &Path, units: &BTreeMap<String, String>) -> Result<(), DataError> {
    for (column, unit) in units {
        let message = match column_unit(column) {
            None => format!(
                "[units] key `{column}`: not a column (allowed: {})",
                COLUMN_UNITS
                    .iter()
                    .map(|(c, _)| *c)
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            Some(u) if u == unit.trim() => continue,
            Some(u) => format!(
                "[units] key `{column}` = \"{unit}\": the column is read in {u} (allowed: \"{u}\"; convert the column)"
            ),
        };
        return Err(DataError::Toml {
            path: path.to_path_buf(),
            message,
        });
    }
    Ok(())
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TomlMixture {
    d_small: f64,
    d_large: f64,
    c_mean: f64,
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TomlFlow {
    height: f64,
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TomlFiles {
    profiles: String,
}

/// The CSV columns, in the order they are written.
const REQUIRED: [&str; 5] = ["t", "y", "c", "c_err", "gamma_dot"];
const OPTIONAL: [&str; 3] = ["T", "vx", "phi"];

/// Relative tolerance on bin centres, as a fraction of the bin width (covers values printed
/// with a few significant digits).
const BIN_TOL: f64 = 1e-3;

impl Dataset {
    /// Reads a dataset from its folder or its `dataset.toml`, and checks it completely
    /// (see the module documentation for the rules).
    pub fn load(path: &Path) -> Result<Dataset, DataError> {
        let toml_path = if path.is_dir() {
            path.join("dataset.toml")
        } else {
            path.to_path_buf()
        };
        let text = std::fs::read_to_string(&toml_path).map_err(|source| DataError::Read {
            path: toml_path.clone(),
            source,
        })?;
        let file: TomlFile = toml::from_str(&text).map_err(|e| DataError::Toml {
            path: toml_path.clone(),
            message: toml_message(&text, &e),
        })?;
        if let Some(u) = &file.units {
            check_units(&toml_path, u)?;
        }
        check_header_values(
            &toml_path,
            file.mixture.d_small,
            file.mixture.d_large,
            file.mixture.c_mean,
            file.flow.height,
        )?;
        let dir = toml_path.parent().unwrap_or_else(|| Path::new("."));
        let csv_path = dir.join(&file.files.profiles);
        let (rows, lines) = read_csv(&csv_path, file.flow.height)?;
        let ds = Dataset {
            name: file.name,
            description: file.description,
            d_small: file.mixture.d_small,
            d_large: file.mixture.d_large,
            c_mean: file.mixture.c_mean,
            height: file.flow.height,
            rows,
            provenance: file.provenance,
        };
        build_profiles(&ds, &csv_path, &lines)?;
        check_c_mean(&ds, &toml_path)?;
        Ok(ds)
    }

    /// Checks the dataset (values and structure) and returns the gridded profiles.
    /// Errors name the dataset and the row as line `index + 2` (the line it has once written).
    pub fn profiles(&self) -> Result<Profiles, DataError> {
        let path = PathBuf::from(format!("dataset `{}`", self.name));
        check_header_values(&path, self.d_small, self.d_large, self.c_mean, self.height)?;
        let lines: Vec<u64> = (0..self.rows.len()).map(|i| i as u64 + 2).collect();
        for (row, &line) in self.rows.iter().zip(&lines) {
            check_row(row, self.height, &path, line)?;
        }
        build_profiles(self, &path, &lines)
    }

    /// Whether the rows carry a granular temperature (column `T`).
    pub fn has_temperature(&self) -> bool {
        !self.rows.is_empty() && self.rows.iter().all(|r| r.temperature.is_some())
    }

    /// Writes `dataset.toml` and `profiles.csv` into `dir` (created if needed), each file
    /// atomically (temporary file in the same folder, then rename). The dataset is checked
    /// first, so what is written loads again.
    pub fn write(&self, dir: &Path) -> Result<(), DataError> {
        self.profiles()?;
        std::fs::create_dir_all(dir).map_err(|source| DataError::Write {
            path: dir.to_path_buf(),
            source,
        })?;
        let file = TomlFile {
            name: self.name.clone(),
            description: self.description.clone(),
            mixture: TomlMixture {
                d_small: self.d_small,
                d_large: self.d_large,
                c_mean: self.c_mean,
            },
            flow: TomlFlow {
                height: self.height,
            },
            files: TomlFiles {
                profiles: "profiles.csv".to_string(),
            },
            units: None,
            provenance: self.provenance.clone(),
        };
        let toml_path = dir.join("dataset.toml");
        let has = |f: fn(&Row) -> bool| self.rows.iter().any(f);
        let opt = [
            has(|r| r.temperature.is_some()),
            has(|r| r.vx.is_some()),
            has(|r| r.phi.is_some()),
        ];
        let extra: Vec<&str> = EXTRA_COLUMNS
            .iter()
            .copied()
            .filter(|c| self.rows.iter().any(|r| r.extra.contains_key(*c)))
            .collect();
        let mut csv = String::new();
        let mut header: Vec<&str> = REQUIRED.to_vec();
        header.extend(
            OPTIONAL
                .iter()
                .zip(opt)
                .filter(|(_, o)| *o)
                .map(|(n, _)| *n),
        );
        header.extend(extra.iter().copied());
        let file = TomlFile {
            units: Some(
                header
                    .iter()
                    .filter_map(|c| column_unit(c).map(|u| (c.to_string(), u.to_string())))
                    .collect(),
            ),
            ..file
        };
        let text = toml::to_string(&file).map_err(|e| DataError::Toml {
            path: toml_path.clone(),
            message: e.to_string(),
        })?;
        csv.push_str(&header.join(","));
        csv.push('\n');
        for r in &self.rows {
            // `{}` prints the shortest text that reads back to the same f64.
            csv.push_str(&format!(
                "{},{},{},{},{}",
                r.t, r.y, r.c, r.c_err, r.gamma_dot
            ));
            for (v, o) in [r.temperature, r.vx, r.phi].into_iter().zip(opt) {
                if o {
                    // `profiles()` above guarantees a column is set on all rows or none.
                    csv.push_str(&format!(",{}", v.unwrap_or(f64::NAN)));
                }
            }
            for c in &extra {
                csv.push_str(&format!(",{}", r.get(c).unwrap_or(f64::NAN)));
            }
            csv.push('\n');
        }
        write_atomic(&dir.join("profiles.csv"), csv.as_bytes())?;
        write_atomic(&toml_path, text.as_bytes())
    }
}

/// [`fsio::write_atomic`] (a reader never sees a partial file) with the path in the error.
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), DataError> {
    fsio::write_atomic(path, bytes).map_err(|source| DataError::Write {
        path: path.to_path_buf(),
        source,
    })
}

/// The declared `mixture.c_mean` must be the depth average the data show: the mean of `c`
/// over the bins of the initial profile (the earliest time, the state the mixture starts
/// from; weighted by `phi` where given), within 0.05 plus four standard errors. A header that disagrees would silently feed
/// every prediction a composition the data do not have.
fn check_c_mean(ds: &Dataset, toml_path: &Path) -> Result<(), DataError> {
    let t0 = ds.rows.iter().map(|r| r.t).fold(f64::INFINITY, f64::min);
    let first: Vec<&Row> = ds.rows.iter().filter(|r| r.t == t0).collect();
    // Weighted by the solid fraction where the file has it (c_mean is a fraction of the
    // solid volume), else every bin alike.
    let w = |r: &Row| r.phi.unwrap_or(1.0);
    let n: f64 = first.iter().map(|r| w(r)).sum();
    let mean = first.iter().map(|r| w(r) * r.c).sum::<f64>() / n;
    let se = first
        .iter()
        .map(|r| (w(r) * r.c_err).powi(2))
        .sum::<f64>()
        .sqrt()
        / n;
    let tol = 0.05 + 4.0 * se;
    if (mean - ds.c_mean).abs() > tol {
        return Err(DataError::Profiles {
            path: toml_path.to_path_buf(),
            message: format!(
                "key `mixture.c_mean` = {} disagrees with the initial profile (t = {t0}), whose \
                 mean c is {mean:.4} (allowed: within {tol:.3} of it); set c_mean to the \
                 depth-averaged composition",
                ds.c_mean
            ),
        });
    }
    Ok(())
}

/// A TOML error as `line L, column C: what` (the parser's own text spans several lines with
/// a drawing of the offending line).
fn toml_message(text: &str, e: &toml::de::Error) -> String {
    let what = e.message().trim_end().replace('\n', "; ");
    match e.span() {
        Some(span) => {
            let before = &text[..span.start.min(text.len())];
            let line = before.matches('\n').count() + 1;
            let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
            format!("line {line}, column {column}: {what}")
        }
        None => what,
    }
}

/// A CSV reader error in words (the reader's own `Debug` text is not meant for users).
fn csv_message(e: &csv::Error) -> String {
    match e.kind() {
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => format!("{len} fields, but the header has {expected_len}"),
        csv::ErrorKind::Utf8 { err, .. } => format!(
            "field {} is not valid UTF-8 text (the file must be a UTF-8 CSV)",
            err.field() + 1
        ),
        _ => e.to_string(),
    }
}

fn check_header_values(
    path: &Path,
    d_small: f64,
    d_large: f64,
    c_mean: f64,
    height: f64,
) -> Result<(), DataError> {
    let bad = |key: &'static str, value: f64, allowed: &'static str| DataError::KeyOutOfRange {
        path: path.to_path_buf(),
        key,
        value,
        allowed,
    };
    if !(d_small.is_finite() && d_small > 0.0) {
        return Err(bad("mixture.d_small", d_small, "> 0 m"));
    }
    if !(d_large.is_finite() && d_large > d_small) {
        return Err(bad("mixture.d_large", d_large, "> mixture.d_small"));
    }
    if !(c_mean > 0.0 && c_mean < 1.0) {
        return Err(bad("mixture.c_mean", c_mean, "0 < c_mean < 1"));
    }
    if !(height.is_finite() && height > 0.0) {
        return Err(bad("flow.height", height, "> 0 m"));
    }
    Ok(())
}
