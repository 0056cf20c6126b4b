//! Particle file input and output: VTK for ParaView ([`vtk`]), LAMMPS/LIGGGHTS
//! `dump custom` import ([`dump`]) and data files (`write_data`, [`data`]).
//!
//! Every file is written atomically ([`write_atomic`]): the bytes go to a temporary file in
//! the same directory, are flushed, and the file is renamed over the target, so a reader sees
//! the old file or the complete new one.

pub mod data;
pub mod dump;
pub mod vtk;

use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes `bytes` to `path` atomically (temporary sibling `.<name>.tmp-<pid>`, fsync,
/// rename). On failure the temporary file is removed and an existing `path` is untouched.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".to_string());
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}
