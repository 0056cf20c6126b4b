//! From particles to fields: coarse-graining of particle snapshots into profiles and maps,
//! and mixing/segregation measures.

mod snapshot;

pub use snapshot::Snapshot;
