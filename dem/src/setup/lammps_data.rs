//! LAMMPS/LIGGGHTS data files of `atom_style granular`: the reader is [`crate::io::data`]
//! (re-exported here, where the benchmark set-up has always found it); this module adds the
//! tiling of the benchmark.

pub use crate::io::data::{DataAtom, LammpsData};

impl LammpsData {
    /// Tiles the state `nx` x `ny` times along x and y (positions wrapped into the cell first,
    /// ids renumbered 1..N), as the peer benchmark's `tile.py` does.
    pub fn tile(&self, nx: usize, ny: usize) -> Self {
        let lx = self.hi[0] - self.lo[0];
        let ly = self.hi[1] - self.lo[1];
        let mut atoms = Vec::with_capacity(self.atoms.len() * nx * ny);
        let mut id = 0u64;
        for i in 0..nx {
            for j in 0..ny {
                for a in &self.atoms {
                    id += 1;
                    let mut b = *a;
                    b.id = id;
                    b.position[0] =
                        self.lo[0] + (a.position[0] - self.lo[0]).rem_euclid(lx) + i as f64 * lx;
                    b.position[1] =
                        self.lo[1] + (a.position[1] - self.lo[1]).rem_euclid(ly) + j as f64 * ly;
                    atoms.push(b);
                }
            }
        }
        Self {
            n_types: self.n_types,
            lo: self.lo,
            hi: [
                self.lo[0] + nx as f64 * lx,
                self.lo[1] + ny as f64 * ly,
                self.hi[2],
            ],
            atoms,
        }
    }
}
