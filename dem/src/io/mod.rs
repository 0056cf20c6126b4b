//! Particle file input and output: VTK for ParaView, LAMMPS/LIGGGHTS `dump custom` import.
