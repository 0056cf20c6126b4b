//! Holder package for the workspace-level integration tests in `tests/`.
//!
//! The product lives in the crates `segflow-dem`, `segflow-continuum`, `segflow-fitting` and
//! `segflow-cases` (which builds the `segflow` binary).
