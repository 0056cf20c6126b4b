//! # segflow-dem: soft-sphere discrete element engine
//!
//! The particle side of segflow. Particles are stored as struct-of-arrays; contact laws are
//! composed from normal, tangential and rolling sub-models; detection uses cell lists with a
//! Verlet skin; walls are particles with prescribed motion or analytic planes.
//!
//! [`fields`] turns particle snapshots (ours or imported) into depth profiles and fields,
//! [`io`] reads and writes particle files (VTK for ParaView, LAMMPS/LIGGGHTS dumps).

pub mod fields;
pub mod io;
