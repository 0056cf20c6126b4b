//! Numbered series: `*` patterns and the sort by timestep.

use super::{DumpError, DumpFrame, ReadOptions, read_dump_with};
use std::path::{Path, PathBuf};

/// Expands one argument: a path with a `*` in its file name matches the files of that
/// directory (one `*`, any text); a path without `*` is returned as is. Compressed files
/// match like any other (`flow_*.dump.gz`).
pub fn expand_pattern(arg: &Path) -> Result<Vec<PathBuf>, DumpError> {
    let name = arg
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let Some(star) = name.find('*') else {
        return Ok(vec![arg.to_path_buf()]);
    };
    let (pre, post) = (&name[..star], &name[star + 1..]);
    let dir = match arg.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let rd = std::fs::read_dir(&dir).map_err(|source| DumpError::Io {
        path: dir.clone(),
        source,
    })?;
    let mut out = Vec::new();
    for e in rd {
        let e = e.map_err(|source| DumpError::Io {
            path: dir.clone(),
            source,
        })?;
        let n = e.file_name().to_string_lossy().into_owned();
        if n.len() >= pre.len() + post.len() && n.starts_with(pre) && n.ends_with(post) {
            out.push(dir.join(n));
        }
    }
    if out.is_empty() {
        return Err(DumpError::NoMatch(arg.display().to_string()));
    }
    out.sort();
    Ok(out)
}

/// Reads a series of dump files (each may hold several snapshots; `*` patterns are expanded,
/// see [`expand_pattern`]) and returns all snapshots sorted by timestep. The same timestep
/// twice is an error.
pub fn read_series(paths: &[PathBuf]) -> Result<Vec<DumpFrame>, DumpError> {
    read_series_with(paths, &ReadOptions::default())
}

/// [`read_series`] with read options (a radius per atom type for dumps without a radius
/// column).
pub fn read_series_with(
    paths: &[PathBuf],
    opts: &ReadOptions,
) -> Result<Vec<DumpFrame>, DumpError> {
    let mut files = Vec::new();
    for p in paths {
        files.extend(expand_pattern(p)?);
    }
    let mut frames = Vec::new();
    for f in &files {
        frames.extend(read_dump_with(f, opts)?);
    }
    frames.sort_by_key(|f| f.timestep);
    for w in frames.windows(2) {
        if w[0].timestep == w[1].timestep {
            return Err(DumpError::DuplicateTimestep {
                timestep: w[0].timestep,
                first: w[0].source.clone(),
                second: w[1].source.clone(),
            });
        }
    }
    Ok(frames)
}
