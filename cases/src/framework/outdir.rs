//! Output folders that lose nothing.
//!
//! Rules (docs/cases.md, "Output folders"):
//!
//! - A run never writes into its output folder `OUT` while it runs. It works in the sibling
//!   `OUT.partial/` and renames it into place when the run is complete; until then `OUT`
//!   (earlier results and their case file) is untouched, so a failed or interrupted run
//!   leaves them intact. An interrupted run leaves `OUT.partial/` with its checkpoint.
//! - A fresh run refuses a non-empty `OUT` (or `OUT.partial/`) unless `--force`; with
//!   `--force` the earlier results are replaced only when the new run has succeeded.
//! - `--resume` continues from `OUT.partial/checkpoint.bin`, or from `OUT/checkpoint.bin`
//!   of a finished run (redoing what follows it): `OUT` is then linked file by file into
//!   `OUT.partial/` (hard links where the file system allows, else copies; every write
//!   replaces a file by renaming, so the linked originals are never changed).
//! - The lock file `.OUT.lock` beside `OUT` (created exclusively, holding the process id)
//!   stops two runs writing one folder; a lock whose process is gone (Linux: no
//!   `/proc/PID`) is taken over.
//! - Replacing `OUT`: `OUT` is renamed to `.OUT.old-PID`, `OUT.partial` to `OUT`, then the
//!   old folder is removed; if the second rename fails the first is undone.

use std::path::{Path, PathBuf};

/// How a run treats an existing output folder.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// A new run: `OUT` and `OUT.partial` must be absent or empty.
    Fresh,
    /// A new run that replaces earlier results once it succeeds.
    Force,
    /// Continue from a checkpoint.
    Resume,
}

/// Why an output folder cannot be used (a usage error: nothing was written).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FolderError {
    /// The folder holds earlier results.
    #[error(
        "output folder {0} is not empty (earlier results): give --force to replace them once \
         the new run succeeds, --resume to continue from its checkpoint, or another --out"
    )]
    NotEmpty(PathBuf),
    /// An interrupted run's working folder is there.
    #[error("{0} holds an interrupted run: give --resume to continue it, or --force to start over")]
    Interrupted(PathBuf),
    /// `--resume` without a checkpoint.
    #[error(
        "--resume: no checkpoint in {out} or {work} (start the run without --resume)",
        out = .0.display(),
        work = .1.display()
    )]
    NoCheckpoint(PathBuf, PathBuf),
    /// Another run holds the lock.
    #[error(
        "output folder {out} is being written by another run (process {pid}, lock file {lock}): \
         wait for it to end, or remove the lock file if no such run is going on",
        out = .out.display(),
        lock = .lock.display()
    )]
    Locked {
        /// The output folder.
        out: PathBuf,
        /// The lock file.
        lock: PathBuf,
        /// The process id written in it.
        pid: String,
    },
    /// The output path has no parent or file name.
    #[error("output folder {0}: not a folder path with a name")]
    BadPath(PathBuf),
    /// A file-system operation failed.
    #[error("{what} {path}: {source}")]
    Io {
        /// What was being done.
        what: &'static str,
        /// The path.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

fn io<'a>(what: &'static str, path: &'a Path) -> impl FnOnce(std::io::Error) -> FolderError + 'a {
    move |source| FolderError::Io {
        what,
        path: path.to_path_buf(),
        source,
    }
}

/// Whether `p` is absent or an empty folder.
pub(crate) fn absent_or_empty(p: &Path) -> Result<bool, FolderError> {
    match std::fs::read_dir(p) {
        Ok(mut it) => Ok(it.next().is_none()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(true),
        Err(e) if e.kind() == std::io::ErrorKind::NotADirectory => Ok(false),
        Err(source) => Err(FolderError::Io {
            what: "reading",
            path: p.to_path_buf(),
            source,
        }),
    }
}

/// The lock on an output folder; the lock file is removed on drop.
#[derive(Debug)]
pub struct Lock {
    path: PathBuf,
}

impl Lock {
    /// Takes the lock file `path` for output folder `out`.
    pub fn take(path: &Path, out: &Path) -> Result<Lock, FolderError> {
        use std::io::Write;
        for _ in 0..2 {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(path)
            {
                Ok(mut f) => {
                    let _ = writeln!(f, "{}", std::process::id());
                    return Ok(Lock {
                        path: path.to_path_buf(),
                    });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let pid = std::fs::read_to_string(path)
                        .unwrap_or_default()
                        .trim()
                        .to_string();
                    let gone = Path::new("/proc/self").exists()
                        && !pid.is_empty()
                        && pid.chars().all(|c| c.is_ascii_digit())
                        && !Path::new("/proc").join(&pid).exists();
                    if gone {
                        let _ = std::fs::remove_file(path);
                        continue;
                    }
                    return Err(FolderError::Locked {
                        out: out.to_path_buf(),
                        lock: path.to_path_buf(),
                        pid: if pid.is_empty() {
                            "unknown".into()
                        } else {
                            pid
                        },
                    });
                }
                Err(source) => {
                    return Err(FolderError::Io {
                        what: "creating lock file",
                        path: path.to_path_buf(),
                        source,
                    });
                }
            }
        }
        Err(FolderError::Locked {
            out: out.to_path_buf(),
            lock: path.to_path_buf(),
            pid: "unknown".into(),
        })
    }
}

impl Drop for Lock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

/// The folders of one run: where it works and where its results go.
#[derive(Debug)]
pub struct RunDir {
    /// The output folder `OUT` (complete results only).
    pub out: PathBuf,
    /// The working folder `OUT.partial`.
    pub work: PathBuf,
    /// Where the checkpoint to resume from is (`None`: a fresh run).
    pub resume_from: Option<PathBuf>,
    _lock: Lock,
}

/// The checkpoint file name in a run folder.
pub const CHECKPOINT_FILE: &str = "checkpoint.bin";

impl RunDir {
    /// Locks `out` and prepares the working folder for `mode`.
    pub fn open(out: &Path, mode: Mode) -> Result<RunDir, FolderError> {
        let name = out
            .file_name()
            .ok_or_else(|| FolderError::BadPath(out.to_path_buf()))?
            .to_string_lossy()
            .into_owned();
        let parent = match out.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        std::fs::create_dir_all(&parent).map_err(io("creating", &parent))?;
        let lock = Lock::take(&parent.join(format!(".{name}.lock")), out)?;
        let work = parent.join(format!("{name}.partial"));
        let mut resume_from = None;
        match mode {
            Mode::Fresh => {
                if !absent_or_empty(out)? {
                    return Err(FolderError::NotEmpty(out.to_path_buf()));
                }
                if !absent_or_empty(&work)? {
                    return Err(FolderError::Interrupted(work));
                }
                std::fs::create_dir_all(&work).map_err(io("creating", &work))?;
            }
            Mode::Force => {
                if work.exists() {
                    std::fs::remove_dir_all(&work).map_err(io("removing", &work))?;
                }
                std::fs::create_dir_all(&work).map_err(io("creating", &work))?;
            }
            Mode::Resume => {
                let in_work = work.join(CHECKPOINT_FILE);
                let in_out = out.join(CHECKPOINT_FILE);
                if in_work.is_file() {
                    resume_from = Some(in_work);
                } else if in_out.is_file() {
                    resume_from = Some(in_out);
                } else {
                    return Err(FolderError::NoCheckpoint(out.to_path_buf(), work));
                }
            }
        }
        Ok(RunDir {
            out: out.to_path_buf(),
            work,
            resume_from,
            _lock: lock,
        })
    }

    /// For a resume from the finished `OUT`: links `OUT` into the working folder (after the
    /// checkpoint was read and checked, so that a refused resume leaves nothing behind).
    pub fn materialise(&self) -> Result<(), FolderError> {
        if self.work.join(CHECKPOINT_FILE).is_file() {
            return Ok(());
        }
        if self.work.exists() {
            std::fs::remove_dir_all(&self.work).map_err(io("removing", &self.work))?;
        }
        link_tree(&self.out, &self.work)
    }

    /// Puts the working folder in place of `OUT` (the run is complete).
    pub fn commit(self) -> Result<PathBuf, FolderError> {
        let out = self.out.clone();
        if out.exists() {
            if absent_or_empty(&out)? {
                std::fs::remove_dir(&out).map_err(io("removing", &out))?;
                std::fs::rename(&self.work, &out).map_err(io("renaming into", &out))?;
            } else {
                let name = out.file_name().expect("checked").to_string_lossy();
                let old = out.with_file_name(format!(".{name}.old-{}", std::process::id()));
                std::fs::rename(&out, &old).map_err(io("moving aside", &out))?;
                if let Err(e) = std::fs::rename(&self.work, &out) {
                    let _ = std::fs::rename(&old, &out);
                    return Err(FolderError::Io {
                        what: "renaming into",
                        path: out,
                        source: e,
                    });
                }
                std::fs::remove_dir_all(&old).map_err(io("removing", &old))?;
            }
        } else {
            std::fs::rename(&self.work, &out).map_err(io("renaming into", &out))?;
        }
        Ok(out)
    }
}

/// Recreates the tree `from` under `to` with hard links (copies where linking fails).
fn link_tree(from: &Path, to: &Path) -> Result<(), FolderError> {
    std::fs::create_dir_all(to).map_err(io("creating", to))?;
    for entry in std::fs::read_dir(from).map_err(io("reading", from))? {
        let entry = entry.map_err(io("reading", from))?;
        let src = entry.path();
        let dst = to.join(entry.file_name());
        let ty = entry.file_type().map_err(io("reading", &src))?;
        if ty.is_dir() {
            link_tree(&src, &dst)?;
        } else if std::fs::hard_link(&src, &dst).is_err() {
            std::fs::copy(&src, &dst).map_err(io("copying", &src))?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fresh_run_refuses_results_and_commit_replaces_them_only_at_the_end() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        let rd = RunDir::open(&out, Mode::Fresh).unwrap();
        std::fs::write(rd.work.join("a.txt"), b"first").unwrap();
        assert!(!out.exists(), "nothing in OUT while the run works");
        rd.commit().unwrap();
        assert_eq!(std::fs::read(out.join("a.txt")).unwrap(), b"first");
        // a second fresh run is refused, and leaves the results alone
        let e = RunDir::open(&out, Mode::Fresh).unwrap_err();
        assert!(matches!(e, FolderError::NotEmpty(_)), "{e}");
        // --force: the old results stay until the new run commits
        let rd = RunDir::open(&out, Mode::Force).unwrap();
        std::fs::write(rd.work.join("b.txt"), b"second").unwrap();
        assert!(out.join("a.txt").is_file());
        drop(rd); // the run failed: nothing committed
        assert!(out.join("a.txt").is_file());
        let rd = RunDir::open(&out, Mode::Force).unwrap();
        std::fs::write(rd.work.join("b.txt"), b"second").unwrap();
        rd.commit().unwrap();
        assert!(!out.join("a.txt").exists() && out.join("b.txt").is_file());
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("out")], "no leftovers");
    }

    #[test]
    fn lock_stops_a_second_run_on_one_folder() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        let first = RunDir::open(&out, Mode::Fresh).unwrap();
        let e = RunDir::open(&out, Mode::Force).unwrap_err();
        match &e {
            FolderError::Locked { pid, .. } => assert_eq!(pid, &std::process::id().to_string()),
            other => panic!("{other}"),
        }
        assert!(e.to_string().contains("another run"), "{e}");
        drop(first);
        // the lock is gone with the first run
        let second = RunDir::open(&out, Mode::Force).unwrap();
        drop(second);
        // a stale lock (no such process) is taken over
        if Path::new("/proc/self").exists() {
            std::fs::write(dir.path().join(".out.lock"), "4000000000\n").unwrap();
            RunDir::open(&out, Mode::Force).unwrap();
        }
    }

    #[test]
    fn resume_needs_a_checkpoint_and_links_a_finished_run() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        let e = RunDir::open(&out, Mode::Resume).unwrap_err();
        assert!(e.to_string().contains("no checkpoint"), "{e}");
        std::fs::create_dir_all(out.join("sub")).unwrap();
        std::fs::write(out.join(CHECKPOINT_FILE), b"ck").unwrap();
        std::fs::write(out.join("sub").join("x"), b"x").unwrap();
        let rd = RunDir::open(&out, Mode::Resume).unwrap();
        assert_eq!(rd.resume_from.as_deref(), Some(&*out.join(CHECKPOINT_FILE)));
        rd.materialise().unwrap();
        assert_eq!(std::fs::read(rd.work.join("sub").join("x")).unwrap(), b"x");
        crate::fsutil::write_atomic(&rd.work.join("sub").join("x"), b"y").unwrap();
        assert_eq!(std::fs::read(out.join("sub").join("x")).unwrap(), b"x");
        rd.commit().unwrap();
        assert_eq!(std::fs::read(out.join("sub").join("x")).unwrap(), b"y");
    }
}
