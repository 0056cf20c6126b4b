//! Contact detection: multi-level cell grids ([`grid`]) feeding a Verlet list with skin
//! ([`verlet`]), periodic images included.

pub(crate) mod grid;
pub(crate) mod verlet;
