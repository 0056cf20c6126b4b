//! Set-up helpers: reading LAMMPS/LIGGGHTS data files and the periodic-chute benchmark state.

pub mod chute;
pub mod lammps_data;
