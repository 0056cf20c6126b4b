//! Particle file input and output: VTK for ParaView ([`vtk`]), LAMMPS/LIGGGHTS
//! `dump custom` import ([`dump`]) and data files (`write_data`, [`data`]).
//!
//! Every file is written atomically ([`write_atomic`]): the bytes go to a temporary file in
//! the same directory, are flushed, and the file is renamed over the target, so a reader sees
//! the old file or the complete new one.

pub mod data;
pub mod dump;
pub mod vtk;

/// The workspace's one atomic write (temporary sibling `.<name>.tmp-<pid>`, fsync, rename;
/// on failure the temporary file is removed and an existing `path` is untouched).
pub use fsio::write_atomic;
