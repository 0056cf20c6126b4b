//! What a system holds in memory, by part: the measured figure behind "bytes per sphere"
//! (docs/performance.md).
//!
//! Counted are the heap buffers the system owns, at their allocated capacity (what the
//! allocator gave, not what is in use), so the sum is what the engine itself keeps resident;
//! the allocator's own overhead, the thread stacks and the program are not counted (the peak
//! resident set of the process, printed beside it by `segflow bench dem`, includes them).

use super::System;
use crate::contact::{NormalForce, RollingResistance};
use serde::Serialize;

/// Heap bytes of a [`System`], by part.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct MemoryUse {
    /// Particle state (positions, velocities, spins, forces, torques, radii, masses, ids,
    /// materials, species, kinds, reference positions, image counters).
    pub particles: usize,
    /// The Verlet pair list (`i`, `j`, image shift, row starts) and the displacement
    /// reference positions that decide its rebuild.
    pub neighbour_list: usize,
    /// Contact histories: the tangential spring and plastic memory of every listed pair,
    /// of the plane contacts and of the mesh contacts.
    pub histories: usize,
    /// The cell grids (cell starts, items, non-empty cells, level of each particle).
    pub grid: usize,
    /// The thread team's partition and buffers (cross pairs, incoming entries, per-block
    /// work), the id index and the meshes.
    pub other: usize,
}

impl MemoryUse {
    /// All parts together [bytes].
    pub fn total(&self) -> usize {
        self.particles + self.neighbour_list + self.histories + self.grid + self.other
    }

    /// [`Self::total`] per particle; `n` is the particle count (0 gives 0).
    pub fn per_particle(&self, n: usize) -> f64 {
        if n == 0 {
            0.0
        } else {
            self.total() as f64 / n as f64
        }
    }
}

/// Allocated bytes of a vector (its capacity, not its length).
pub(crate) fn cap<T>(v: &Vec<T>) -> usize {
    v.capacity() * std::mem::size_of::<T>()
}

impl<N: NormalForce, R: RollingResistance> System<N, R> {
    /// The heap memory this system holds, by part (see [`MemoryUse`]).
    pub fn memory(&self) -> MemoryUse {
        let p = &self.p;
        let particles = cap(&p.id)
            + cap(&p.position)
            + cap(&p.velocity)
            + cap(&p.angular_velocity)
            + cap(&p.force)
            + cap(&p.torque)
            + cap(&p.radius)
            + cap(&p.mass)
            + cap(&p.inertia)
            + cap(&p.inv_contact_mass)
            + cap(&p.material)
            + cap(&p.species)
            + cap(&p.kind)
            + cap(&p.reference_position)
            + cap(&p.image);
        let l = &self.list;
        let neighbour_list =
            cap(&l.i) + cap(&l.j) + cap(&l.shift) + cap(&l.row_start) + cap(&self.ref_pos);
        let histories = cap(&l.spring)
            + cap(&l.plastic)
            + cap(&self.plane_spring)
            + cap(&self.plane_plastic)
            + cap(&self.mesh_contacts)
            + self.mesh_contacts.iter().map(cap).sum::<usize>();
        let grid = cap(&self.grid.levels)
            + cap(&self.grid.level_of)
            + self
                .grid
                .levels
                .iter()
                .map(|lv| cap(&lv.start) + cap(&lv.items) + cap(&lv.nonempty))
                .sum::<usize>();
        let t = &self.partition;
        let other = cap(&t.ranges)
            + cap(&t.cross)
            + cap(&t.cross_start)
            + cap(&t.incoming)
            + cap(&t.incoming_start)
            + cap(&self.cross_buf)
            + cap(&self.block_work)
            + cap(&self.index_of_id)
            + cap(&self.planes)
            + cap(&self.motions)
            + self
                .meshes
                .iter()
                .map(|m| m.mesh.heap_bytes())
                .sum::<usize>();
        MemoryUse {
            particles,
            neighbour_list,
            histories,
            grid,
            other,
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::{ContactLaw, Material, SimBox, Sphere, SystemBuilder};

    /// A cubic lattice of `n^3` touching 1 mm spheres in a periodic box.
    fn lattice(n: usize) -> crate::System {
        let d = 2e-3;
        let l = n as f64 * d;
        let mut b = SystemBuilder::new(SimBox::new([0.0; 3], [l, l, l], [true, true, true]));
        let m = b.material(Material::new(5e6, 0.3, 2500.0)).unwrap();
        b.contact_law(ContactLaw::hertz_restitution());
        for i in 0..n {
            for j in 0..n {
                for k in 0..n {
                    let c = |v: usize| (v as f64 + 0.5) * d;
                    b.add_sphere(Sphere::new([c(i), c(j), c(k)], 0.5 * d * 1.001, m));
                }
            }
        }
        b.build().unwrap()
    }

    #[test]
    fn parts_count_the_particles_the_pairs_and_their_histories() {
        let sys = lattice(6);
        let n = sys.particles().len();
        let m = sys.memory();
        // at least the 8-byte id, five 3-vectors, four scalars, the reference position and
        // the image counters of every particle
        assert!(m.particles >= n * (8 + 5 * 24 + 4 * 8 + 24 + 12), "{m:?}");
        let pairs = sys.list.len();
        // every sphere touches 6 neighbours: 3 listed pairs per sphere at least
        assert!(pairs >= 3 * n, "{pairs} pairs");
        // i, j and the shift of each pair; the tangential spring of each pair
        assert!(m.neighbour_list >= pairs * 9, "{m:?}");
        assert!(m.histories >= pairs * 24, "{m:?}");
        assert!(m.grid > 0 && m.other > 0, "{m:?}");
        assert_eq!(
            m.total(),
            m.particles + m.neighbour_list + m.histories + m.grid + m.other
        );
        // the figure per sphere does not grow with the system
        let big = lattice(12);
        let (a, b) = (
            m.per_particle(n),
            big.memory().per_particle(big.particles().len()),
        );
        assert!(b < 1.2 * a && b > 0.5 * a, "{a} vs {b} bytes per sphere");
    }

    /// Spheres of two sizes in a random order (so the first list build reorders them) on a
    /// floor and under a lid, under the law `law`.
    fn shuffled_between_planes(law: ContactLaw) -> crate::System {
        use crate::Plane;
        let d = 2e-3;
        let (n, l) = (6usize, 6.0 * 2e-3);
        let mut b = SystemBuilder::new(SimBox::new([0.0; 3], [l, l, l], [true, true, false]));
        let m = b.material(Material::new(5e6, 0.3, 2500.0)).unwrap();
        b.contact_law(law).reorder_interval(1);
        b.add_plane(Plane::fixed([0.0; 3], [0.0, 0.0, 1.0], m));
        b.add_plane(Plane::fixed([0.0, 0.0, l], [0.0, 0.0, -1.0], m));
        // a fixed permutation of the lattice sites (multiplicative, coprime with n^3)
        let sites = n * n * n;
        for s in 0..sites {
            let q = (s * 97) % sites;
            let (i, j, k) = (q / (n * n), (q / n) % n, q % n);
            let c = |v: usize| (v as f64 + 0.5) * d;
            let r = if q % 3 == 0 {
                0.45 * d
            } else {
                0.5 * d * 1.001
            };
            b.add_sphere(Sphere::new([c(i), c(j), c(k)], r, m));
        }
        b.build().unwrap()
    }

    #[test]
    fn histories_hold_no_plastic_memory_without_the_plastic_law_and_no_slack() {
        for (law, plastic) in [
            (ContactLaw::hertz_restitution(), false),
            (ContactLaw::elastic(), false),
            (ContactLaw::plastic(), true),
        ] {
            let mut sys = shuffled_between_planes(law);
            sys.run(50, &mut []).unwrap();
            assert!(sys.neighbour_builds() >= 1);
            let n = sys.particles().len();
            let want = if plastic { sys.list.len() } else { 0 };
            assert_eq!(sys.list.plastic.len(), want);
            assert_eq!(sys.plane_plastic.len(), if plastic { 2 * n } else { 0 });
            // the rows of the plane histories are rebuilt at their exact size on reordering
            assert_eq!(sys.plane_spring.len(), 2 * n);
            assert_eq!(sys.plane_spring.capacity(), 2 * n);
            assert_eq!(sys.plane_plastic.capacity(), sys.plane_plastic.len());
            let m = sys.memory();
            let springs = sys.list.len() * 24 + 2 * n * 24;
            let plastic_bytes = if plastic {
                (sys.list.len() + 2 * n) * 32
            } else {
                0
            };
            // springs, plastic memory (if any) and the empty mesh-contact rows: nothing else
            assert_eq!(
                m.histories,
                springs + plastic_bytes + n * std::mem::size_of::<Vec<u8>>(),
                "{m:?}"
            );
        }
    }
}
