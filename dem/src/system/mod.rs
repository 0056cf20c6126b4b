//! The simulation: [`SystemBuilder`] (set-up and validation), [`System`] (`step`, `run`,
//! energies, snapshots), one stage per file:
//!
//! | file | stage |
//! | --- | --- |
//! | `builder.rs` | [`SystemBuilder`], [`Parameters`]: validation and the initial state |
//! | `mod.rs` | [`System`]: the state, accessors, the step loop (`run`, `step`, guards) |
//! | `neighbours.rs` | wrapping, spatial reordering, neighbour-list rebuild |
//! | `remove.rs` | taking particles out of a running system ([`System::remove_particles`]) |
//! | `segment.rs` | a segment of steps between two list builds on the thread team (drift, passes A and B, barriers) |
//! | `forces.rs` | the force passes: the pair context, the contact kernel, planes, mesh walls, gravity, kick |
//! | `energy.rs` | energy bookkeeping and snapshots |
//!
//! The domain decomposition over ranks ([`crate::parallel`]) drives a rank's local system
//! step by step through `System::drift_only` and the force pass, with the rebuild decided
//! across ranks.
//!
//! The velocity-Verlet arithmetic itself is in [`crate::integrate`], the contact laws in
//! [`crate::contact`], the thread-team primitives (barrier, shared arrays) in `crate::team`.
//!
//! Parallel scheme (bitwise identical results for any thread count): the half neighbour list
//! is sorted by `(i, j)` and particles are split into contiguous ranges, one per thread,
//! balanced by pairs plus particles plus weighted pairs in contact (see
//! `detection::verlet::Partition`). Between two
//! neighbour-list builds the steps run on a fixed team of threads (`crate::team`) that meet
//! at three barriers per step: (1) half kick and drift of each range; (A) the pairs that
//! cross from one range into a later one are evaluated into per-pair buffer slots, split
//! evenly over the threads; (B) per range, forces start from the incoming buffered pairs,
//! then the range's own pairs are evaluated and accumulated directly in list order, plane
//! walls, mesh walls (per particle, see [`crate::mesh`]) and gravity are added and the second half kick applied. Every particle thus sums its
//! contributions in the order of a serial loop over the sorted list, whatever the number of
//! ranges. Reductions (maximum displacement, first offending particle) are order-independent
//! (max, min); the wall work is summed per fixed block of particles and then in block order.
//! Small systems (less than [`DEFAULT_PARALLEL_GRAIN`] pairs plus particles per thread) run on
//! fewer threads, down to the calling thread alone. The list build itself is parallel with
//! rayon (cell scan per chunk of particles, history look-up per new pair).

mod builder;
pub(crate) mod displacement;
mod energy;
mod forces;
mod memory;
mod neighbours;
mod remove;
mod segment;
mod stages;

pub use builder::{
    DEFAULT_CONTACT_WEIGHT, DEFAULT_PARALLEL_GRAIN, Parameters, SystemBuilder, WallMass,
};
pub use memory::MemoryUse;
pub(crate) use memory::cap as heap_bytes;
pub(crate) use remove::REMOVED as REMOVED_ID;
pub use stages::{StageTimes, ThreadTimes};

use crate::boundary::SimBox;
use crate::contact::{
    ContactForce, ContactLaw, NormalForce, NormalModel, PlasticMemory, RollingModel,
    RollingResistance,
};
use crate::detection::grid::Grid;
use crate::detection::verlet::{BLOCK, PairList, Partition};
use crate::error::{DemError, Result};
use crate::material::MaterialTable;
use crate::mesh::MeshWall;
use crate::mesh::contact::MeshContact;
use crate::observe::Observer;
use crate::particles::Particles;
use crate::walls::{Motion, Plane};
use forces::Report;
use nalgebra::Vector3;
use segment::SegmentEnd;

type V3 = Vector3<f64>;

/// A running DEM simulation, generic over the normal (`N`) and rolling (`R`) sub-models of
/// its contact law (defaults: the library's [`NormalModel`] and [`RollingModel`]; see
/// [`crate::contact`]). Checkpoints are written and read for the library's models.
#[derive(Debug, Clone)]
pub struct System<N = NormalModel, R = RollingModel> {
    pub(crate) p: Particles,
    pub(crate) materials: MaterialTable,
    pub(crate) law: ContactLaw<N, R>,
    pub(crate) sbox: SimBox,
    pub(crate) gravity: V3,
    pub(crate) planes: Vec<Plane>,
    pub(crate) motions: Vec<Motion>,
    pub(crate) params: Parameters,
    pub(crate) time: f64,
    pub(crate) step: u64,
    pub(crate) list: PairList,
    pub(crate) ref_pos: Vec<V3>,
    pub(crate) plane_spring: Vec<V3>,
    pub(crate) plane_plastic: Vec<PlasticMemory>,
    /// Triangle-mesh walls.
    pub(crate) meshes: Vec<MeshWall>,
    /// Per particle: its mesh contacts (histories), in acceptance order.
    pub(crate) mesh_contacts: Vec<Vec<MeshContact>>,
    pub(crate) index_of_id: Vec<u32>,
    pub(crate) n_builds: u64,
    pub(crate) wall_work: f64,
    pub(crate) initial_energy: f64,
    // derived state (not checkpointed)
    pub(crate) grid: Grid,
    pub(crate) partition: Partition,
    pub(crate) shifts: [V3; 27],
    pub(crate) cross_buf: Vec<Option<ContactForce>>,
    pub(crate) block_work: Vec<f64>,
    /// Number of free (integrated) particles.
    pub(crate) n_free: usize,
    /// Least work per thread of a step (see [`System::set_parallel_grain`]).
    pub(crate) grain: usize,
    /// Stop a segment after its drift, before the forces (the decomposed run of
    /// `crate::parallel` decides on the list rebuild across ranks; see `System::drift_only`).
    pub(crate) stop_after_drift: bool,
    /// Per particle: whether its wall work counts in `wall_work` (empty: all; the ghosts of
    /// a decomposed run's rank do not count).
    pub(crate) work_mask: Vec<bool>,
    /// Wall time per stage (profiling only; not checkpointed, never read by the arithmetic).
    pub(crate) stage_times: StageTimes,
    /// Weight of a pair in contact against a listed pair out of contact in the thread
    /// partition (see [`System::set_contact_weight`]).
    pub(crate) contact_weight: f64,
}

impl<N: NormalForce, R: RollingResistance> System<N, R> {
    /// Simulated time [s].
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Number of steps done.
    pub fn step_count(&self) -> u64 {
        self.step
    }

    /// Time step [s].
    pub fn dt(&self) -> f64 {
        self.params.dt
    }

    /// Numerical parameters.
    pub fn parameters(&self) -> &Parameters {
        &self.params
    }

    /// The particle state (internal order; see [`Particles`]).
    pub fn particles(&self) -> &Particles {
        &self.p
    }

    /// Current internal index of the particle with stable id `id`.
    ///
    /// Panics when `id` was never issued or its particle was removed
    /// ([`System::remove_particles`]; [`System::contains`] tells).
    pub fn index_of(&self, id: u64) -> usize {
        let k = self.index_of_id[id as usize];
        assert!(k != remove::REMOVED, "particle {id} was removed");
        k as usize
    }

    /// Sets the velocity and angular velocity of free particle `id`.
    pub fn set_velocity(&mut self, id: u64, v: [f64; 3], w: [f64; 3]) {
        let k = self.index_of(id);
        self.p.velocity[k] = V3::from(v);
        self.p.angular_velocity[k] = V3::from(w);
    }

    /// The box.
    pub fn sim_box(&self) -> &SimBox {
        &self.sbox
    }

    /// Gravity [m/s^2].
    pub fn gravity(&self) -> V3 {
        self.gravity
    }

    /// The materials.
    pub fn materials(&self) -> &MaterialTable {
        &self.materials
    }

    /// The contact law.
    pub fn contact_law(&self) -> &ContactLaw<N, R> {
        &self.law
    }

    /// The plane walls.
    pub fn planes(&self) -> &[Plane] {
        &self.planes
    }

    /// The triangle-mesh walls.
    pub fn meshes(&self) -> &[MeshWall] {
        &self.meshes
    }

    /// The mesh contacts of internal particle `k` (triangle, normal, overlap, history).
    pub fn mesh_contacts(&self, k: usize) -> &[MeshContact] {
        &self.mesh_contacts[k]
    }

    /// Number of neighbour-list builds so far (the initial one included).
    pub fn neighbour_builds(&self) -> u64 {
        self.n_builds
    }

    /// Number of pairs in the neighbour list.
    pub fn neighbour_pairs(&self) -> usize {
        self.list.len()
    }

    /// Number of sphere-sphere contacts (overlapping pairs) at the current positions.
    pub fn contact_count(&self) -> usize {
        (0..self.list.len())
            .filter(|&q| {
                let (i, j) = (self.list.i[q] as usize, self.list.j[q] as usize);
                let d = self.p.position[i]
                    - self.p.position[j]
                    - self.shifts[self.list.shift[q] as usize];
                let rs = self.p.radius[i] + self.p.radius[j];
                d.norm_squared() < rs * rs
            })
            .count()
    }

    /// Unwrapped position of internal particle `k` [m].
    pub fn unwrapped_position(&self, k: usize) -> V3 {
        let l = self.sbox.lengths();
        let im = self.p.image[k];
        self.p.position[k]
            + V3::new(
                im[0] as f64 * l[0],
                im[1] as f64 * l[1],
                im[2] as f64 * l[2],
            )
    }

    /// Runs `n` steps, calling each observer every `observer.interval()` steps.
    pub fn run(&mut self, n: u64, observers: &mut [&mut dyn Observer<N, R>]) -> Result<()> {
        let mut left = n;
        while left > 0 {
            // steps to the next observer call (or to the end)
            let chunk = observers
                .iter()
                .map(|o| {
                    let every = o.interval().max(1);
                    every - self.step % every
                })
                .min()
                .unwrap_or(left)
                .min(left);
            self.advance(chunk)?;
            left -= chunk;
            for o in observers.iter_mut() {
                let every = o.interval().max(1);
                if self.step.is_multiple_of(every) {
                    o.observe(self).map_err(|source| DemError::Observer {
                        step: self.step,
                        source,
                    })?;
                }
            }
        }
        Ok(())
    }

    /// Advances one time step (velocity Verlet, see [`crate::integrate`]).
    ///
    /// [`System::run`] is faster for many steps: it keeps its thread team across steps.
    pub fn step(&mut self) -> Result<()> {
        self.advance(1)
    }

    /// Wall time spent per stage of the step loop and the list build since the system was
    /// built or [`System::reset_stage_times`] (see [`StageTimes`]).
    pub fn stage_times(&self) -> &StageTimes {
        &self.stage_times
    }

    /// Sets the stage clocks of [`System::stage_times`] to zero.
    pub fn reset_stage_times(&mut self) {
        self.stage_times = StageTimes::default();
    }

    /// Sets the least work (neighbour pairs plus free particles) per thread below which a
    /// step runs on fewer threads than the rayon pool has (default
    /// [`DEFAULT_PARALLEL_GRAIN`]; 1 uses every thread whenever there are enough particle
    /// blocks). Results do not depend on it.
    pub fn set_parallel_grain(&mut self, grain: usize) {
        self.grain = grain.max(1);
    }

    /// Sets how much more a pair in contact weighs than a listed pair out of contact when the
    /// particles are split into thread ranges (default [`DEFAULT_CONTACT_WEIGHT`]; 0 balances
    /// pairs plus particles only). Results do not depend on it.
    pub fn set_contact_weight(&mut self, weight: f64) {
        self.contact_weight = if weight.is_finite() {
            weight.max(0.0)
        } else {
            0.0
        };
        self.partition = Partition::default();
    }

    /// The number of threads (= particle ranges) a step uses now: the current rayon pool's
    /// size, reduced so that each thread has at least the parallel grain of work.
    pub fn step_threads(&self) -> usize {
        let want = rayon::current_num_threads().max(1);
        let work = self.list.len() + self.n_free;
        let n_blocks = self.p.len().div_ceil(BLOCK).max(1);
        want.min((work / self.grain).max(1)).min(n_blocks)
    }

    /// Advances `k` steps, rebuilding the neighbour list when needed.
    fn advance(&mut self, k: u64) -> Result<()> {
        let mut left = k;
        let mut pending = false;
        while left > 0 || pending {
            let (done, end) = self.segment(left, pending, true);
            left -= done;
            pending = false;
            match end {
                SegmentEnd::Done => {}
                SegmentEnd::Rebuild => {
                    self.rebuild();
                    pending = true;
                }
                SegmentEnd::Drift { particle, axis } => {
                    return Err(self.drift_error(particle as usize, axis));
                }
                SegmentEnd::Forces(r) => return self.check(r),
            }
        }
        Ok(())
    }

    /// The error for particle `k` found by the drift pass (`axis` 3: not finite).
    fn drift_error(&self, k: usize, axis: usize) -> DemError {
        let x = self.p.position[k];
        if axis == 3 || !x.iter().all(|c| c.is_finite()) {
            DemError::NonFinite {
                id: self.p.id[k],
                quantity: "position",
                step: self.step,
                time: self.time,
            }
        } else {
            DemError::LeftBox {
                id: self.p.id[k],
                axis,
                coordinate: x[axis],
                lo: self.sbox.lo[axis],
                hi: self.sbox.hi[axis],
                step: self.step,
                time: self.time,
            }
        }
    }

    /// The error for the first guard a force pass tripped, if any.
    fn check(&self, r: Report) -> Result<()> {
        if r.non_finite != u64::MAX {
            let k = r.non_finite as usize;
            return Err(DemError::NonFinite {
                id: self.p.id[k],
                quantity: "force or velocity",
                step: self.step,
                time: self.time,
            });
        }
        if r.bad_pair != u64::MAX {
            let q = r.bad_pair as usize;
            let (i, j) = (self.list.i[q] as usize, self.list.j[q] as usize);
            let d =
                self.p.position[i] - self.p.position[j] - self.shifts[self.list.shift[q] as usize];
            let ratio = (self.p.radius[i] + self.p.radius[j] - d.norm())
                / self.p.radius[i].min(self.p.radius[j]);
            return Err(DemError::ExcessiveOverlap {
                id_a: self.p.id[i],
                id_b: self.p.id[j],
                ratio,
                limit: self.params.overlap_limit,
                step: self.step,
                time: self.time,
            });
        }
        // a sphere too deep in a wall (mesh or plane): no partner sphere
        let wall_overlap = |k: usize, ratio: f64| DemError::ExcessiveOverlap {
            id_a: self.p.id[k],
            id_b: u64::MAX,
            ratio,
            limit: self.params.overlap_limit,
            step: self.step,
            time: self.time,
        };
        if r.bad_mesh != u64::MAX {
            let k = r.bad_mesh as usize;
            let ratio = self.mesh_contacts[k]
                .iter()
                .map(|c| c.overlap / self.p.radius[k])
                .fold(f64::MIN, f64::max);
            return Err(wall_overlap(k, ratio));
        }
        if r.bad_plane != u64::MAX {
            let k = r.bad_plane as usize;
            let ratio = self
                .planes
                .iter()
                .map(|pl| {
                    let pt = pl.point_at(self.time);
                    (self.p.radius[k] - (self.p.position[k] - pt).dot(&pl.normal))
                        / self.p.radius[k]
                })
                .fold(f64::MIN, f64::max);
            return Err(wall_overlap(k, ratio));
        }
        Ok(())
    }
}
