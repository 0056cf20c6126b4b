//! The versioned TOML case file, shared by every system: the header (`version`, `system`),
//! the error type that names the file, the line and the field, and the field checks
//! ([`Fields`]) a system's resolver uses to turn raw values into validated ones.
//!
//! Header: every case file starts with
//!
//! ```toml
//! version = 1                # the case-file format version this build reads
//! system = "periodic_chute"  # which system runs it (`case = ...` is the same key)
//! ```
//!
//! The rest of the file belongs to the system. A file of another format version gets
//! `format version N, this build reads 1`.

use serde::Deserialize;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// The case-file format version this build reads.
pub const CASE_VERSION: i64 = 1;

/// What went wrong reading or validating a case file. Every variant names the file; content
/// errors carry the line and the field.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CaseError {
    /// The file could not be read.
    #[error("reading case file {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Not valid TOML, or an unknown, missing or mistyped key.
    #[error("{}: {message}", located(path, *line))]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line of the offending text (0 when unknown).
        line: usize,
        /// The parser's message (it names the key).
        message: String,
    },
    /// A value outside its allowed range, or inconsistent with another one.
    #[error("{}: `{field}` = {value} is not allowed (allowed: {allowed})", located(path, *line))]
    Invalid {
        /// The file.
        path: PathBuf,
        /// 1-based line of the value (0 when the field is missing or derived).
        line: usize,
        /// Dotted name of the field, e.g. `mixture.species[1].diameter`.
        field: String,
        /// The value given.
        value: String,
        /// The allowed range or values.
        allowed: String,
    },
}

/// `path:line`, or `path` alone where the line is not known (0).
fn located(path: &Path, line: usize) -> String {
    if line == 0 {
        path.display().to_string()
    } else {
        format!("{}:{line}", path.display())
    }
}

/// 1-based line number of byte offset `pos`.
pub fn line_of(text: &str, pos: usize) -> usize {
    text.as_bytes()[..pos.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// Deserialises the whole text into a system's raw (serde) case type; syntax errors and
/// unknown, missing or mistyped keys become [`CaseError::Parse`] with their line.
pub fn parse_raw<T: serde::de::DeserializeOwned>(text: &str, path: &Path) -> Result<T, CaseError> {
    toml::from_str(text).map_err(|e| CaseError::Parse {
        path: path.to_path_buf(),
        line: e.span().map(|s| line_of(text, s.start)).unwrap_or(0),
        message: e.message().trim().to_string(),
    })
}

/// The header of a case file: its format version and its system.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Header {
    /// Format version (checked: [`CASE_VERSION`]).
    pub version: i64,
    /// The system's name.
    pub system: String,
    /// The key that named it (`system`, or `case` in files written before the framework).
    pub key: &'static str,
    /// 1-based line of the system key.
    pub line: usize,
}

#[derive(Deserialize)]
struct RawHeader {
    version: Option<Spanned<i64>>,
    system: Option<Spanned<String>>,
    case: Option<Spanned<String>>,
}

/// Reads and checks the header (other keys are left to the system).
pub fn read_header(text: &str, path: &Path) -> Result<Header, CaseError> {
    let raw: RawHeader = parse_raw(text, path)?;
    let f = Fields::new(text, path);
    let version = match &raw.version {
        None => return Err(f.err(None, "version", "(missing)", &CASE_VERSION.to_string())),
        Some(v) => v,
    };
    f.version(version)?;
    let (key, s) = match (raw.system, raw.case) {
        (Some(s), None) => ("system", s),
        (None, Some(c)) => ("case", c),
        (Some(s), Some(_)) => {
            return Err(f.err(
                Some(s.span()),
                "system",
                format!("\"{}\"", s.get_ref()),
                "one of `system` and `case` (the same key, older spelling), not both",
            ));
        }
        (None, None) => {
            return Err(f.err(
                None,
                "system",
                "(missing)",
                "a `system = \"NAME\"` line naming the system of the case",
            ));
        }
    };
    Ok(Header {
        version: *version.get_ref(),
        line: line_of(text, s.span().start),
        system: s.into_inner(),
        key,
    })
}

/// One end of an allowed interval.
#[derive(Debug, Clone, Copy)]
pub enum End {
    /// The end value itself is excluded.
    Open(f64),
    /// The end value is allowed.
    Closed(f64),
}

/// Field checks with the file, line and field in every error.
#[derive(Debug, Clone, Copy)]
pub struct Fields<'a> {
    /// The case-file text (for line numbers).
    pub text: &'a str,
    /// The file named in errors.
    pub path: &'a Path,
}

impl<'a> Fields<'a> {
    /// Checks over `text`, named `path` in errors.
    pub fn new(text: &'a str, path: &'a Path) -> Self {
        Self { text, path }
    }

    /// An [`CaseError::Invalid`] at the span `at` (or no line).
    pub fn err<T: std::fmt::Display>(
        &self,
        at: Option<std::ops::Range<usize>>,
        field: &str,
        value: T,
        allowed: &str,
    ) -> CaseError {
        CaseError::Invalid {
            path: self.path.to_path_buf(),
            line: at.map(|r| line_of(self.text, r.start)).unwrap_or(0),
            field: field.to_string(),
            value: value.to_string(),
            allowed: allowed.to_string(),
        }
    }

    /// Checks the format version: `format version N, this build reads 1` otherwise.
    pub fn version(&self, v: &Spanned<i64>) -> Result<(), CaseError> {
        let n = *v.get_ref();
        if n == CASE_VERSION {
            return Ok(());
        }
        Err(self.err(
            Some(v.span()),
            "version",
            n,
            &format!("{CASE_VERSION} (format version {n}, this build reads {CASE_VERSION})"),
        ))
    }

    /// Checks that the system key names `want`.
    pub fn system(&self, key: &str, v: &Spanned<String>, want: &str) -> Result<(), CaseError> {
        if v.get_ref() == want {
            return Ok(());
        }
        Err(self.err(
            Some(v.span()),
            key,
            format!("\"{}\"", v.get_ref()),
            &format!("\"{want}\""),
        ))
    }

    /// Checks that `v` lies between `lo` and `hi` (each end open or closed).
    pub fn range(
        &self,
        v: &Spanned<f64>,
        field: &str,
        lo: End,
        hi: End,
        unit: &str,
    ) -> Result<f64, CaseError> {
        let x = *v.get_ref();
        let ok_lo = match lo {
            End::Open(l) => x > l,
            End::Closed(l) => x >= l,
        };
        let ok_hi = match hi {
            End::Open(h) => x < h,
            End::Closed(h) => x <= h,
        };
        if x.is_finite() && ok_lo && ok_hi {
            return Ok(x);
        }
        let l = match lo {
            End::Open(l) => format!("({l}"),
            End::Closed(l) => format!("[{l}"),
        };
        let h = match hi {
            End::Open(h) if h.is_infinite() => "inf)".to_string(),
            End::Open(h) => format!("{h})"),
            End::Closed(h) => format!("{h}]"),
        };
        Err(self.err(Some(v.span()), field, x, &format!("{l}, {h}{unit}")))
    }

    /// Checks `v > 0` and finite.
    pub fn positive(&self, v: &Spanned<f64>, field: &str, unit: &str) -> Result<f64, CaseError> {
        self.range(v, field, End::Open(0.0), End::Open(f64::INFINITY), unit)
    }

    /// `default` when the field is absent, else `check` of it.
    pub fn opt(
        &self,
        v: &Option<Spanned<f64>>,
        default: f64,
        check: impl Fn(&Spanned<f64>) -> Result<f64, CaseError>,
    ) -> Result<f64, CaseError> {
        match v {
            None => Ok(default),
            Some(s) => check(s),
        }
    }

    /// `output.vtk_encoding`: `"ascii"` or `"binary"`, `default` when absent.
    pub fn vtk_encoding(
        &self,
        v: &Option<Spanned<String>>,
        default: dem::io::vtk::VtkEncoding,
    ) -> Result<dem::io::vtk::VtkEncoding, CaseError> {
        match v {
            None => Ok(default),
            Some(e) => e.get_ref().parse().map_err(|_| {
                self.err(
                    Some(e.span()),
                    "output.vtk_encoding",
                    format!("\"{}\"", e.get_ref()),
                    "\"ascii\", \"binary\"",
                )
            }),
        }
    }

    /// Checks an integer in `[lo, hi]`.
    pub fn int(&self, v: &Spanned<i64>, field: &str, lo: i64, hi: i64) -> Result<i64, CaseError> {
        let n = *v.get_ref();
        if (lo..=hi).contains(&n) {
            Ok(n)
        } else {
            Err(self.err(Some(v.span()), field, n, &format!("[{lo}, {hi}]")))
        }
    }

    /// Checks a run or output name: 1-64 characters from letters, digits, `_`, `-`, `.`.
    pub fn name(&self, v: &Option<Spanned<String>>, default: &str) -> Result<String, CaseError> {
        match v {
            None => Ok(default.to_string()),
            Some(n) => {
                let s = n.get_ref();
                let ok = !s.is_empty()
                    && s.len() <= 64
                    && s.chars()
                        .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.');
                if ok {
                    Ok(s.clone())
                } else {
                    Err(self.err(
                        Some(n.span()),
                        "name",
                        format!("\"{s}\""),
                        "1-64 characters from letters, digits, `_`, `-`, `.`",
                    ))
                }
            }
        }
    }

    /// Checks that an interval is a whole number of `unit`s (to 1e-6 relative), so that
    /// rounding to whole samples or windows never shortens a run or drops a window; returns
    /// the number.
    pub fn multiple(
        &self,
        at: &Spanned<f64>,
        field: &str,
        total: f64,
        unit: f64,
        unit_name: &str,
    ) -> Result<u64, CaseError> {
        let n = total / unit;
        let k = n.round();
        if k >= 1.0 && (n - k).abs() <= 1e-6 * k {
            return Ok(k as u64);
        }
        Err(self.err(
            Some(at.span()),
            field,
            total,
            &format!(
                "a whole number of {unit_name} ({unit} s): {} or {} s, not {n:.4} of them",
                fmt_g(n.floor().max(1.0) * unit),
                fmt_g(n.ceil().max(1.0) * unit),
            ),
        ))
    }
}

fn fmt_g(x: f64) -> String {
    let s = format!("{x:.9}");
    let s = s.trim_end_matches('0');
    s.trim_end_matches('.').to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_numbers_are_one_based() {
        assert_eq!(line_of("a\nb\nc", 0), 1);
        assert_eq!(line_of("a\nb\nc", 2), 2);
        assert_eq!(line_of("a\nb\nc", 4), 3);
    }

    #[test]
    fn header_names_system_and_version() {
        let p = Path::new("c.toml");
        let h = read_header("version = 1\nsystem = \"pegs\"\n[x]\ny = 1\n", p).unwrap();
        assert_eq!((h.system.as_str(), h.key, h.line), ("pegs", "system", 2));
        let h = read_header("version = 1\ncase = \"periodic_chute\"\n", p).unwrap();
        assert_eq!((h.system.as_str(), h.key), ("periodic_chute", "case"));
        let e = read_header("version = 3\nsystem = \"pegs\"\n", p).unwrap_err();
        assert!(
            e.to_string().contains("c.toml:1")
                && e.to_string()
                    .contains("format version 3, this build reads 1"),
            "{e}"
        );
        let e = read_header("version = 1\n", p).unwrap_err().to_string();
        assert!(e.contains("`system`"), "{e}");
    }

    #[test]
    fn multiple_refuses_a_remainder() {
        let text = "d = 1.05\n";
        #[derive(Deserialize)]
        struct R {
            d: Spanned<f64>,
        }
        let r: R = toml::from_str(text).unwrap();
        let f = Fields::new(text, Path::new("c.toml"));
        let e = f
            .multiple(&r.d, "run.duration", 1.05, 0.1, "profile intervals")
            .unwrap_err()
            .to_string();
        assert!(e.contains("c.toml:1") && e.contains("1 or 1.1 s"), "{e}");
        assert_eq!(f.multiple(&r.d, "x", 1.0, 0.1, "y").unwrap(), 10);
    }
}
