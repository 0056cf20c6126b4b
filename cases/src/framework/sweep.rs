//! A sweep: one case run once per value of one of its fields (`segflow sweep CASE --vary
//! KEY=V1,V2,...`), every point a normal run of the framework, then the system's analysis
//! across the points ([`System::sweep_analysis`]: the critical chute length from the peak
//! heights against the length, the drift against the tooth height, ...).
//!
//! Layout of the sweep folder `DIR`:
//!
//! - `DIR/KEY=VALUE/`: each point's run folder (case file, outputs, `summary.json`), with
//!   the usual rules of [`super::outdir`] (it works in `KEY=VALUE.partial/`);
//! - `DIR/sweep.json`: the key, and for each point its value, folder and summary; with the
//!   system's analysis text;
//! - `DIR/sweep.txt`: the same in words; and whatever files the system's analysis writes.
//!
//! Every point's case is parsed and validated before the first one runs, so a bad value is
//! reported at once. `--resume` continues each point from its own checkpoint: a finished
//! point is taken from its finished checkpoint (only its analysis is redone, which is
//! deterministic), an interrupted one continues, a missing one starts. `--force` reruns
//! every point, replacing each one's earlier results only when its new run has succeeded.

use super::overrides::{self, Override};
use super::run::{RunError, RunOptions, run};
use super::{Mode, System};
use serde::Serialize;
use std::path::{Path, PathBuf};
use toml_edit::Value;

/// One point of a sweep, as the system's analysis sees it.
pub struct SweepPoint<'a, S: System> {
    /// The varied key (dotted path in the case file).
    pub key: &'a str,
    /// The value as written (a TOML literal).
    pub label: &'a str,
    /// The value, when it is a number.
    pub value: Option<f64>,
    /// The resolved case of this point.
    pub case: &'a S::Case,
    /// Its summary.
    pub summary: &'a S::Summary,
    /// Its run folder.
    pub dir: &'a Path,
}

/// Options of a sweep.
#[derive(Debug, Clone)]
pub struct SweepOptions {
    /// The sweep folder.
    pub out: PathBuf,
    /// Fresh, force or resume (applied to each point).
    pub mode: Mode,
    /// Show progress on stderr.
    pub progress: bool,
}

/// A finished point.
#[derive(Debug, Serialize)]
pub struct PointOutcome<C, M> {
    /// The value as written.
    pub label: String,
    /// The value, when a number.
    pub value: Option<f64>,
    /// The point's run folder.
    pub dir: PathBuf,
    /// The resolved case.
    #[serde(skip)]
    pub case: C,
    /// The summary.
    pub summary: M,
}

/// What a sweep gave (also `sweep.json`).
#[derive(Debug, Serialize)]
pub struct SweepOutcome<S: System> {
    /// The system.
    pub system: &'static str,
    /// The varied key.
    pub key: String,
    /// The points in the order given.
    pub points: Vec<PointOutcome<S::Case, S::Summary>>,
    /// The system's analysis across the points, in words (`None`: the system has none).
    pub analysis: Option<String>,
}

/// The folder name of a point: `KEY=VALUE`, with characters other than letters, digits and
/// `._-+=` replaced by `_` (a string value loses its quotes).
pub fn point_folder(key: &str, label: &str) -> String {
    let label = label.trim_matches('"');
    format!("{key}={label}")
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-' | '+' | '=') {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Runs the case text `text` (from `origin`, with `sets` applied first) of system `S` once
/// per value of `key`, then the system's sweep analysis.
pub fn sweep<S: System>(
    text: &str,
    origin: &Path,
    sets: &[Override],
    key: &str,
    values: &[Value],
    opts: &SweepOptions,
) -> Result<SweepOutcome<S>, RunError> {
    let base = overrides::apply(text, origin, sets)?;
    // Parse every point first: a bad value is reported before anything runs.
    let mut points = Vec::with_capacity(values.len());
    let mut folders: Vec<String> = Vec::with_capacity(values.len());
    for v in values {
        let label = overrides::literal(v);
        let o = Override {
            key: key.to_string(),
            value: v.clone(),
        };
        let at = PathBuf::from(format!("{} [{key} = {label}]", origin.display()));
        let text = overrides::apply(&base, &at, &[o])?;
        let case = S::parse(&text, &at)?;
        let folder = point_folder(key, &label);
        if folders.contains(&folder) {
            return Err(RunError::Case(super::CaseError::Invalid {
                path: origin.to_path_buf(),
                line: 0,
                field: key.to_string(),
                value: label,
                allowed: format!("values with distinct folder names (`{folder}` is taken)"),
            }));
        }
        folders.push(folder);
        points.push((label, overrides::number(v), text, case));
    }
    if opts.mode == Mode::Fresh && !super::outdir::absent_or_empty(&opts.out)? {
        return Err(RunError::Folder(super::FolderError::NotEmpty(
            opts.out.clone(),
        )));
    }
    std::fs::create_dir_all(&opts.out).map_err(|source| RunError::Write {
        path: opts.out.clone(),
        source,
    })?;
    let n = points.len();
    let mut done = Vec::with_capacity(n);
    for (i, ((label, value, text, case), folder)) in points.into_iter().zip(folders).enumerate() {
        let dir = opts.out.join(&folder);
        let partial = opts.out.join(format!("{folder}.partial"));
        let mode = match opts.mode {
            Mode::Resume if dir.exists() || partial.exists() => Mode::Resume,
            Mode::Resume | Mode::Fresh => Mode::Fresh,
            Mode::Force => Mode::Force,
        };
        if opts.progress {
            eprintln!("sweep point {}/{n}: {key} = {label}", i + 1);
        }
        let r = run::<S>(
            &case,
            &text,
            &RunOptions {
                out: dir.clone(),
                mode,
                progress: opts.progress,
                stop_after: None,
            },
        )?;
        let summary = r.summary.expect("a run without stop_after completes");
        done.push(PointOutcome {
            label,
            value,
            dir: r.dir,
            case,
            summary,
        });
    }
    let views: Vec<SweepPoint<'_, S>> = done
        .iter()
        .map(|p| SweepPoint {
            key,
            label: &p.label,
            value: p.value,
            case: &p.case,
            summary: &p.summary,
            dir: &p.dir,
        })
        .collect();
    let analysis = S::sweep_analysis(&views, &opts.out, opts.progress)
        .map_err(|e| RunError::System(Box::new(e)))?;
    let outcome = SweepOutcome::<S> {
        system: S::NAME,
        key: key.to_string(),
        points: done,
        analysis,
    };
    write(
        &opts.out.join("sweep.json"),
        &serde_json::to_string_pretty(&outcome).expect("a sweep serialises"),
    )?;
    write(&opts.out.join("sweep.txt"), &text_of(&outcome))?;
    Ok(outcome)
}

/// The sweep in words: one line per point, then the system's analysis.
pub fn text_of<S: System>(o: &SweepOutcome<S>) -> String {
    let mut s = format!(
        "sweep of {} over `{}`: {} points\n",
        o.system,
        o.key,
        o.points.len()
    );
    for p in &o.points {
        s.push_str(&format!(
            "  {} = {:<12} {}\n",
            o.key,
            p.label,
            p.dir.display()
        ));
    }
    if let Some(a) = &o.analysis {
        s.push('\n');
        s.push_str(a);
        if !a.ends_with('\n') {
            s.push('\n');
        }
    }
    s
}

fn write(path: &Path, text: &str) -> Result<(), RunError> {
    crate::fsutil::write_atomic(path, text.as_bytes()).map_err(|source| RunError::Write {
        path: path.to_path_buf(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn point_folders_are_plain_names() {
        assert_eq!(point_folder("chute.length", "2.5"), "chute.length=2.5");
        assert_eq!(point_folder("baffle.shape", "\"S\""), "baffle.shape=S");
        assert_eq!(point_folder("grid.n", "[1, 2]"), "grid.n=_1__2_");
        assert_eq!(point_folder("a", "\"x/../y\""), "a=x_.._y");
    }
}
