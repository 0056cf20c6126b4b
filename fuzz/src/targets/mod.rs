//! The fuzz targets, by what they read.

pub mod files;
pub mod input;
pub mod state;
