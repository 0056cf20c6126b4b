//! Checkpoint and restart of the full state, contact histories included.
//!
//! Format (version 1, little endian): the 16-byte magic `SEGFLOW-DEM-CKP1`, a `u32` version,
//! the payload (box, gravity, parameters, contact law, materials and pair table, motions,
//! planes, clock, particles, neighbour list with histories, plane histories, energy
//! accumulators; after a removal of particles, the tail of the stable-id table) and an
//! FNV-1a 64-bit checksum of the payload. Files are written to a
//! temporary file in the same directory, synced and renamed over the target, so an
//! interrupted write never leaves a damaged checkpoint. A run resumed from a checkpoint is
//! bitwise identical to an uninterrupted one (the derived state, cell grids and the parallel
//! partition, is recomputed deterministically).
//!
//! Systems with triangle-mesh walls write version [`CHECKPOINT_VERSION_MESH`], which adds the
//! meshes and their contact histories after the plane histories (see `mesh`); both versions
//! are read.
//!
//! Files: `codec` holds the little-endian byte writer and reader, `save` the layout
//! written by [`System::checkpoint_bytes`], `restore` its reader and the checks of a restored
//! state. The layout is read in the order it is written; a change to one side must be made
//! to the other and bump [`CHECKPOINT_VERSION`] (the layout-fingerprint test fails otherwise).

mod codec;
mod mesh;
mod restore;
mod save;

pub use mesh::CHECKPOINT_VERSION_MESH;

use crate::error::{DemError, Result};
use crate::system::System;
use std::path::Path;

const MAGIC: &[u8; 16] = b"SEGFLOW-DEM-CKP1";
/// Current checkpoint format version.
pub const CHECKPOINT_VERSION: u32 = 1;

/// FNV-1a (64 bit) of `data`: the checksum of the engine's checkpoints, and of the case
/// framework's.
pub fn fnv1a(data: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in data {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

impl System {
    /// Writes a checkpoint atomically ([`crate::io::write_atomic`]: temporary sibling, fsync,
    /// rename), so an interrupted write never leaves a damaged checkpoint.
    pub fn write_checkpoint(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        crate::io::write_atomic(path, &self.checkpoint_bytes()).map_err(|source| DemError::Io {
            action: "writing checkpoint",
            path: path.to_path_buf(),
            source,
        })
    }

    /// Reads a checkpoint written by [`System::write_checkpoint`].
    pub fn read_checkpoint(path: impl AsRef<Path>) -> Result<System> {
        let path = path.as_ref();
        let data = std::fs::read(path).map_err(|source| DemError::Io {
            action: "reading checkpoint",
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_checkpoint_bytes(&data, path)
    }
}
