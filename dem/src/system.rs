//! The simulation: [`SystemBuilder`] (set-up and validation), [`System`] (`step`, `run`,
//! energies, snapshots).
//!
//! Parallel scheme (bitwise identical results for any thread count): the half neighbour list
//! is sorted by `(i, j)` and particles are split into contiguous ranges, one per thread,
//! balanced by pairs plus particles (see `detection::verlet::Partition`). Between two
//! neighbour-list builds the steps run on a fixed team of threads (`crate::team`) that meet
//! at three barriers per step: (1) half kick and drift of each range; (A) the pairs that
//! cross from one range into a later one are evaluated into per-pair buffer slots, split
//! evenly over the threads; (B) per range, forces start from the incoming buffered pairs,
//! then the range's own pairs are evaluated and accumulated directly in list order, plane
//! walls and gravity are added and the second half kick applied. Every particle thus sums its
//! contributions in the order of a serial loop over the sorted list, whatever the number of
//! ranges. Reductions (maximum displacement, first offending particle) are order-independent
//! (max, min); the wall work is summed per fixed block of particles and then in block order.
//! Small systems (less than [`DEFAULT_PARALLEL_GRAIN`] pairs plus particles per thread) run on
//! fewer threads, down to the calling thread alone. The list build itself is parallel with
//! rayon (cell scan per chunk of particles, history look-up per new pair).

use crate::boundary::SimBox;
use crate::contact::{self, ContactForce, ContactGeometry, ContactLaw, PlasticMemory};
use crate::detection::grid::Grid;
use crate::detection::verlet::{self, BLOCK, PairList, Partition};
use crate::error::{DemError, Result, invalid};
use crate::integrate::{DEFAULT_RAYLEIGH_FRACTION, rayleigh_time};
use crate::material::{Material, MaterialId, MaterialTable};
use crate::observe::{Energy, Observer};
use crate::particles::{ParticleKind, Particles, Sphere};
use crate::team::{Barrier, PoisonOnPanic, Shared};
use crate::walls::{Motion, MotionId, Plane};
use nalgebra::Vector3;
use std::sync::Mutex;

type V3 = Vector3<f64>;

/// How wall particles enter the effective mass `m*` of their contacts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum WallMass {
    /// Infinitely heavy (`m* = m` of the free particle): right for prescribed motion.
    #[default]
    Infinite,
    /// Their nominal mass from density and radius (`m* = m_1 m_2/(m_1 + m_2)`), as LIGGGHTS
    /// does for spheres that are simply not integrated (a frozen rough base).
    Nominal,
}

/// Numerical parameters of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Parameters {
    /// Time step [s].
    pub dt: f64,
    /// Verlet skin [m]: pairs closer than `R_i + R_j + skin` are listed; the list is rebuilt
    /// when a particle moved more than `skin / 2`.
    pub skin: f64,
    /// Largest allowed overlap as a fraction of the smaller radius (guard), default 0.5.
    pub overlap_limit: f64,
    /// Reorder particles spatially every this many list builds (0: never), default 10.
    pub reorder_interval: u64,
    /// How wall particles enter `m*`.
    pub wall_mass: WallMass,
}

/// Builder of a [`System`].
///
/// ```
/// use dem::{ContactLaw, Material, SimBox, Sphere, SystemBuilder};
/// let mut b = SystemBuilder::new(SimBox::new([0.0; 3], [0.1, 0.1, 0.1], [true, true, false]));
/// let glass = b.material(Material::new(5e6, 0.3, 2500.0)).unwrap();
/// b.contact_law(ContactLaw::hertz_restitution()).gravity([0.0, 0.0, -9.81]);
/// b.add_sphere(Sphere::new([0.05, 0.05, 0.05], 1e-3, glass));
/// let mut sys = b.build().unwrap();
/// sys.run(10, &mut []).unwrap();
/// assert!(sys.time() > 0.0);
/// ```
#[derive(Debug, Clone)]
pub struct SystemBuilder {
    sbox: SimBox,
    materials: MaterialTable,
    law: ContactLaw,
    gravity: V3,
    planes: Vec<Plane>,
    motions: Vec<Motion>,
    spheres: Vec<(Sphere, ParticleKind)>,
    dt: Option<f64>,
    rayleigh_fraction: f64,
    force_time_step: bool,
    skin: Option<f64>,
    overlap_limit: f64,
    reorder_interval: u64,
    wall_mass: WallMass,
    parallel_grain: usize,
}

/// Default least work (neighbour pairs plus free particles) per thread of a step: below it,
/// the synchronisation and the cache traffic of a thread cost more than its share of the
/// pairs saves. Measured on 2 cores: the demo chute (8,000 pairs plus particles) ran 1 s of
/// flow in 5.4 s on one thread and 6.5 s on two; the peer chute tiled once (33,000) ran 1.6x
/// faster on two threads.
pub const DEFAULT_PARALLEL_GRAIN: usize = 8192;

impl SystemBuilder {
    /// A builder for a system in `sbox` with the seed's `elastic` law, no gravity, time step
    /// 1/4 of the Rayleigh time.
    pub fn new(sbox: SimBox) -> Self {
        Self {
            sbox,
            materials: MaterialTable::new(),
            law: ContactLaw::default(),
            gravity: V3::zeros(),
            planes: Vec::new(),
            motions: vec![Motion::Fixed],
            spheres: Vec::new(),
            dt: None,
            rayleigh_fraction: DEFAULT_RAYLEIGH_FRACTION,
            force_time_step: false,
            skin: None,
            overlap_limit: 0.5,
            reorder_interval: 10,
            wall_mass: WallMass::Infinite,
            parallel_grain: DEFAULT_PARALLEL_GRAIN,
        }
    }

    /// Adds a material (validated) and returns its id.
    pub fn material(&mut self, m: Material) -> Result<MaterialId> {
        self.materials.add(m)
    }

    /// The material table (e.g. to override a pair with [`MaterialTable::set_pair`]).
    pub fn materials_mut(&mut self) -> &mut MaterialTable {
        &mut self.materials
    }

    /// Sets the contact law.
    pub fn contact_law(&mut self, law: ContactLaw) -> &mut Self {
        self.law = law;
        self
    }

    /// Sets gravity [m/s^2], any direction.
    pub fn gravity(&mut self, g: [f64; 3]) -> &mut Self {
        self.gravity = V3::from(g);
        self
    }

    /// Sets the time step [s]; refused at `build` if larger than the Rayleigh fraction times
    /// the Rayleigh time unless [`Self::force_time_step`] is set.
    pub fn time_step(&mut self, dt: f64) -> &mut Self {
        self.dt = Some(dt);
        self
    }

    /// Sets the fraction of the Rayleigh time used as default time step and as the limit
    /// (default 1/4, the seed's choice).
    pub fn rayleigh_fraction(&mut self, f: f64) -> &mut Self {
        self.rayleigh_fraction = f;
        self
    }

    /// Accepts a time step above the Rayleigh limit.
    pub fn force_time_step(&mut self, force: bool) -> &mut Self {
        self.force_time_step = force;
        self
    }

    /// Sets the Verlet skin [m] (default half the smallest radius).
    pub fn skin(&mut self, skin: f64) -> &mut Self {
        self.skin = Some(skin);
        self
    }

    /// Sets the overlap guard: the largest overlap as a fraction of the smaller radius.
    pub fn overlap_limit(&mut self, f: f64) -> &mut Self {
        self.overlap_limit = f;
        self
    }

    /// Spatial reordering every `n` list builds (0: never).
    pub fn reorder_interval(&mut self, n: u64) -> &mut Self {
        self.reorder_interval = n;
        self
    }

    /// How wall particles enter the effective mass of their contacts.
    pub fn wall_mass(&mut self, w: WallMass) -> &mut Self {
        self.wall_mass = w;
        self
    }

    /// Least work (neighbour pairs plus free particles) per thread of a step, see
    /// [`System::set_parallel_grain`] (default [`DEFAULT_PARALLEL_GRAIN`]).
    pub fn parallel_grain(&mut self, grain: usize) -> &mut Self {
        self.parallel_grain = grain.max(1);
        self
    }

    /// Registers a prescribed motion for wall particles; id 0 is [`Motion::Fixed`].
    pub fn add_motion(&mut self, m: Motion) -> MotionId {
        self.motions.push(m);
        (self.motions.len() - 1) as MotionId
    }

    /// Adds an analytic plane wall.
    pub fn add_plane(&mut self, p: Plane) -> &mut Self {
        self.planes.push(p);
        self
    }

    /// Adds a free sphere; returns its stable id.
    pub fn add_sphere(&mut self, s: Sphere) -> u64 {
        self.spheres.push((s, ParticleKind::Free));
        (self.spheres.len() - 1) as u64
    }

    /// Adds a wall sphere following motion `motion` (0 = fixed); returns its stable id.
    pub fn add_wall_sphere(&mut self, s: Sphere, motion: MotionId) -> u64 {
        self.spheres.push((s, ParticleKind::Wall { motion }));
        (self.spheres.len() - 1) as u64
    }

    /// Number of spheres added so far.
    pub fn len(&self) -> usize {
        self.spheres.len()
    }

    /// Whether no sphere was added.
    pub fn is_empty(&self) -> bool {
        self.spheres.is_empty()
    }

    /// Validates everything and builds the system (neighbour list and initial forces).
    pub fn build(self) -> Result<System> {
        self.sbox.validate()?;
        self.law.validate()?;
        if self.materials.is_empty() {
            return Err(invalid("materials", 0, "at least one material"));
        }
        if self.spheres.is_empty() {
            return Err(invalid("particles", 0, "at least one sphere"));
        }
        if self.spheres.len() >= u32::MAX as usize / 2 {
            return Err(invalid("particles", self.spheres.len(), "fewer than 2^31"));
        }
        if !self.gravity.iter().all(|g| g.is_finite()) {
            return Err(invalid("gravity", format!("{:?}", self.gravity), "finite"));
        }
        if !(self.rayleigh_fraction > 0.0 && self.rayleigh_fraction <= 1.0) {
            return Err(invalid(
                "rayleigh_fraction",
                self.rayleigh_fraction,
                "(0, 1]",
            ));
        }
        if !(self.overlap_limit > 0.0 && self.overlap_limit.is_finite()) {
            return Err(invalid("overlap_limit", self.overlap_limit, "finite, > 0"));
        }
        for (k, m) in self.motions.iter().enumerate() {
            m.validate(k)?;
        }
        for (k, p) in self.planes.iter().enumerate() {
            p.validate(k, self.materials.len())?;
        }
        let n = self.spheres.len();
        let mut p = Particles::default();
        let mut t_r = f64::INFINITY;
        let mut r_min = f64::INFINITY;
        for (k, (s, kind)) in self.spheres.iter().enumerate() {
            if !(s.radius.is_finite() && s.radius > 0.0) {
                return Err(invalid(
                    format!("particle[{k}].radius"),
                    s.radius,
                    "finite, > 0 m",
                ));
            }
            if s.material as usize >= self.materials.len() {
                return Err(invalid(
                    format!("particle[{k}].material"),
                    s.material,
                    "an existing material id",
                ));
            }
            if let ParticleKind::Wall { motion } = kind
                && *motion as usize >= self.motions.len()
            {
                return Err(invalid(
                    format!("particle[{k}].motion"),
                    motion,
                    "a registered motion id",
                ));
            }
            let all = s
                .position
                .iter()
                .chain(&s.velocity)
                .chain(&s.angular_velocity);
            if !all.clone().all(|v| v.is_finite()) {
                return Err(invalid(
                    format!("particle[{k}]"),
                    "non-finite",
                    "finite position and velocities",
                ));
            }
            let mat = self.materials.get(s.material);
            let mass = mat.density * 4.0 / 3.0 * std::f64::consts::PI * s.radius.powi(3);
            let free = matches!(kind, ParticleKind::Free);
            p.id.push(k as u64);
            p.position.push(V3::from(s.position));
            p.velocity.push(V3::from(s.velocity));
            p.angular_velocity.push(V3::from(s.angular_velocity));
            p.force.push(V3::zeros());
            p.torque.push(V3::zeros());
            p.radius.push(s.radius);
            p.mass.push(mass);
            p.inertia.push(0.4 * mass * s.radius * s.radius);
            p.inv_contact_mass
                .push(if free || self.wall_mass == WallMass::Nominal {
                    1.0 / mass
                } else {
                    0.0
                });
            p.material.push(s.material);
            p.species.push(s.species);
            p.kind.push(*kind);
            p.reference_position.push(V3::from(s.position));
            p.image.push([0; 3]);
            t_r = t_r.min(rayleigh_time(mat, s.radius));
            r_min = r_min.min(s.radius);
        }
        // free particles must start inside the box along non-periodic axes
        for k in 0..n {
            if !p.is_wall(k) {
                for ax in 0..3 {
                    let x = p.position[k][ax];
                    if !self.sbox.periodic[ax] && (x < self.sbox.lo[ax] || x > self.sbox.hi[ax]) {
                        return Err(invalid(
                            format!("particle[{k}].position[{ax}]"),
                            x,
                            &format!(
                                "inside the box [{}, {}]",
                                self.sbox.lo[ax], self.sbox.hi[ax]
                            ),
                        ));
                    }
                }
            }
        }
        let limit = self.rayleigh_fraction * t_r;
        let dt = match self.dt {
            None => limit,
            Some(dt) => {
                if !(dt.is_finite() && dt > 0.0) {
                    return Err(invalid("time_step", dt, "finite, > 0 s"));
                }
                if dt > limit && !self.force_time_step {
                    return Err(DemError::TimeStepTooLarge {
                        requested: dt,
                        limit,
                        rayleigh: t_r,
                        fraction: self.rayleigh_fraction,
                    });
                }
                dt
            }
        };
        let skin = self.skin.unwrap_or(0.5 * r_min);
        if !(skin.is_finite() && skin > 0.0) {
            return Err(invalid("skin", skin, "finite, > 0 m"));
        }
        let grid = Grid::new(&self.sbox, &p.radius, skin);
        let cutoff = grid.max_cutoff(skin);
        for ax in 0..3 {
            let l = self.sbox.hi[ax] - self.sbox.lo[ax];
            if self.sbox.periodic[ax] && l < 2.0 * cutoff {
                return Err(DemError::BoxTooSmall {
                    axis: ax,
                    length: l,
                    cutoff,
                });
            }
        }
        let plastic = self.law.normal.needs_plastic_memory();
        let np = self.planes.len();
        let mut sys = System {
            index_of_id: (0..n as u32).collect(),
            ref_pos: p.position.clone(),
            p,
            materials: self.materials,
            law: self.law,
            sbox: self.sbox,
            gravity: self.gravity,
            planes: self.planes,
            motions: self.motions,
            params: Parameters {
                dt,
                skin,
                overlap_limit: self.overlap_limit,
                reorder_interval: self.reorder_interval,
                wall_mass: self.wall_mass,
            },
            time: 0.0,
            step: 0,
            list: PairList::default(),
            plane_spring: vec![V3::zeros(); n * np],
            plane_plastic: if plastic {
                vec![PlasticMemory::default(); n * np]
            } else {
                Vec::new()
            },
            n_builds: 0,
            wall_work: 0.0,
            initial_energy: 0.0,
            grid,
            partition: Partition::default(),
            shifts: verlet::shift_table(&self.sbox),
            cross_buf: Vec::new(),
            block_work: Vec::new(),
            n_free: 0,
            grain: self.parallel_grain,
        };
        sys.n_free = sys.p.free_count();
        sys.rebuild();
        sys.compute_forces(false)?;
        sys.initial_energy = sys.mechanical_energy();
        Ok(sys)
    }
}

/// A running DEM simulation.
#[derive(Debug, Clone)]
pub struct System {
    pub(crate) p: Particles,
    pub(crate) materials: MaterialTable,
    pub(crate) law: ContactLaw,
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
}

/// What the per-range passes report (all order-independent: minima).
#[derive(Debug, Clone, Copy)]
struct Report {
    bad_pair: u64,
    bad_plane: u64,
    non_finite: u64,
}

impl Report {
    const NONE: Report = Report {
        bad_pair: u64::MAX,
        bad_plane: u64::MAX,
        non_finite: u64::MAX,
    };
    fn any(&self) -> bool {
        self.bad_pair != u64::MAX || self.bad_plane != u64::MAX || self.non_finite != u64::MAX
    }
    fn merge(a: Report, b: Report) -> Report {
        Report {
            bad_pair: a.bad_pair.min(b.bad_pair),
            bad_plane: a.bad_plane.min(b.bad_plane),
            non_finite: a.non_finite.min(b.non_finite),
        }
    }
}

/// Read-only data of the force passes that is fixed for a whole segment of steps.
struct Fixed<'a> {
    radius: &'a [f64],
    icm: &'a [f64],
    mat: &'a [MaterialId],
    kind: &'a [ParticleKind],
    mass: &'a [f64],
    inertia: &'a [f64],
    lj: &'a [u32],
    lshift: &'a [u8],
    row_start: &'a [u32],
    shifts: &'a [V3; 27],
    materials: &'a MaterialTable,
    law: &'a ContactLaw,
    gravity: V3,
    dt: f64,
    hist_dt: f64,
    overlap_limit: f64,
    plastic: bool,
}

/// Read-only data of one force pass: the segment's fixed data, the positions and the plane
/// states of this step.
struct Ctx<'a> {
    pos: &'a [V3],
    plane_state: &'a [(Plane, V3, V3)],
    fixed: &'a Fixed<'a>,
}

impl<'a> std::ops::Deref for Ctx<'a> {
    type Target = Fixed<'a>;
    fn deref(&self) -> &Fixed<'a> {
        self.fixed
    }
}

impl Ctx<'_> {
    /// Evaluates pair `p` = (i, j); `None` when not in contact (history reset).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn pair(
        &self,
        p: usize,
        i: usize,
        j: usize,
        vel: &[V3],
        omega: &[V3],
        spring: &mut V3,
        plastic: Option<&mut PlasticMemory>,
        bad: &mut u64,
    ) -> Option<ContactForce> {
        let d = self.pos[i] - self.pos[j] - self.shifts[self.lshift[p] as usize];
        let (ri, rj) = (self.radius[i], self.radius[j]);
        let rs = ri + rj;
        let d2 = d.norm_squared();
        if d2 >= rs * rs {
            reset(spring, plastic);
            return None;
        }
        let m_eff = 1.0 / (self.icm[i] + self.icm[j]);
        let pm = self.materials.pair(self.mat[i], self.mat[j]);
        Some(self.contact(
            p, d, d2, ri, rj, m_eff, pm, vel[i], vel[j], omega[i], omega[j], spring, plastic, bad,
        ))
    }

    /// The contact law on a pair known to overlap.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn contact(
        &self,
        p: usize,
        d: V3,
        d2: f64,
        ri: f64,
        rj: f64,
        m_eff: f64,
        pm: &crate::material::PairMaterial,
        vi: V3,
        vj: V3,
        wi: V3,
        wj: V3,
        spring: &mut V3,
        plastic: Option<&mut PlasticMemory>,
        bad: &mut u64,
    ) -> ContactForce {
        let dist = d2.sqrt();
        let g = ContactGeometry::new(d, dist, ri, rj, m_eff, vi, vj, wi, wj);
        if g.overlap > self.overlap_limit * ri.min(rj) && (p as u64) < *bad {
            *bad = p as u64;
        }
        contact::evaluate(self.law, pm, &g, spring, plastic, self.hist_dt)
    }
}

/// Clears the history of a pair that is not in contact (writes only if needed).
#[inline(always)]
fn reset(spring: &mut V3, plastic: Option<&mut PlasticMemory>) {
    if spring.x != 0.0 || spring.y != 0.0 || spring.z != 0.0 {
        *spring = V3::zeros();
    }
    if let Some(m) = plastic
        && m.f_max != 0.0
    {
        *m = PlasticMemory::default();
    }
}

/// Mutable per-range data of pass B.
struct RangeMut<'a> {
    start: usize,
    end: usize,
    pair0: usize,
    force: &'a mut [V3],
    torque: &'a mut [V3],
    vel: &'a mut [V3],
    omega: &'a mut [V3],
    spring: &'a mut [V3],
    plastic: &'a mut [PlasticMemory],
    plane_spring: &'a mut [V3],
    plane_plastic: &'a mut [PlasticMemory],
    work: &'a mut [f64],
    cross: &'a [u32],
    cross0: usize,
    incoming: &'a [(u32, u32)],
}

impl System {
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
    pub fn index_of(&self, id: u64) -> usize {
        self.index_of_id[id as usize] as usize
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
    pub fn contact_law(&self) -> &ContactLaw {
        &self.law
    }

    /// The plane walls.
    pub fn planes(&self) -> &[Plane] {
        &self.planes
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
    pub fn run(&mut self, n: u64, observers: &mut [&mut dyn Observer]) -> Result<()> {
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

    /// Sets the least work (neighbour pairs plus free particles) per thread below which a
    /// step runs on fewer threads than the rayon pool has (default
    /// [`DEFAULT_PARALLEL_GRAIN`]; 1 uses every thread whenever there are enough particle
    /// blocks). Results do not depend on it.
    pub fn set_parallel_grain(&mut self, grain: usize) {
        self.grain = grain.max(1);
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

    /// Runs up to `steps` steps on a team of [`System::step_threads`] threads, one per
    /// particle range, until a neighbour-list rebuild is due or a guard trips; with
    /// `forces_first` it first computes the forces of the current (already drifted) state.
    /// Returns the number of drifts done and why it stopped.
    fn segment(&mut self, steps: u64, forces_first: bool, kick: bool) -> (u64, SegmentEnd) {
        let n = self.p.len();
        let want = self.step_threads();
        if self.partition.ranges.is_empty() || self.partition.want != want {
            self.partition = Partition::new(n, &self.list, want);
        }
        self.cross_buf.resize(self.partition.cross.len(), None);
        self.block_work.resize(n.div_ceil(BLOCK), 0.0);
        let nt = self.partition.ranges.len();
        let plastic = self.law.normal.needs_plastic_memory();
        let p = &mut self.p;
        let team = Team {
            part: &self.partition,
            pos: Shared::new(&mut p.position),
            vel: Shared::new(&mut p.velocity),
            omega: Shared::new(&mut p.angular_velocity),
            force: Shared::new(&mut p.force),
            torque: Shared::new(&mut p.torque),
            spring: Shared::new(&mut self.list.spring),
            plastic_mem: Shared::new(&mut self.list.plastic),
            plane_spring: Shared::new(&mut self.plane_spring),
            plane_plastic: Shared::new(&mut self.plane_plastic),
            cross_buf: Shared::new(&mut self.cross_buf),
            block_work: Shared::new(&mut self.block_work),
            fixed: Fixed {
                radius: &p.radius,
                icm: &p.inv_contact_mass,
                mat: &p.material,
                kind: &p.kind,
                mass: &p.mass,
                inertia: &p.inertia,
                lj: &self.list.j,
                lshift: &self.list.shift,
                row_start: &self.list.row_start,
                shifts: &self.shifts,
                materials: &self.materials,
                law: &self.law,
                gravity: self.gravity,
                dt: self.params.dt,
                hist_dt: if kick { self.params.dt } else { 0.0 },
                overlap_limit: self.params.overlap_limit,
                plastic,
            },
            refp: &p.reference_position,
            image: &p.image,
            ref_pos: &self.ref_pos,
            li: &self.list.i,
            planes: &self.planes,
            motions: &self.motions,
            sbox: self.sbox,
            half_skin: 0.5 * self.params.skin,
            kick,
            barrier: Barrier::new(nt),
            slots: (0..nt).map(|_| Mutex::new(Slot::default())).collect(),
        };
        let start = (self.time, self.step, self.wall_work);
        let out = if nt == 1 {
            team.body(0, start, steps, forces_first)
        } else {
            std::thread::scope(|s| {
                let team = &team;
                for t in 1..nt {
                    s.spawn(move || team.body(t, start, steps, forces_first));
                }
                team.body(0, start, steps, forces_first)
            })
        };
        let (done, end, (time, step, wall_work)) = out;
        self.time = time;
        self.step = step;
        self.wall_work = wall_work;
        (done, end)
    }

    /// Wraps positions, reorders particles if due, rebuilds grid and neighbour list
    /// (carrying histories over) and the parallel partition.
    pub(crate) fn rebuild(&mut self) {
        let n = self.p.len();
        for k in 0..n {
            let (y, img) = self.sbox.wrap(self.p.position[k]);
            if img != [0, 0, 0] {
                self.p.position[k] = y;
                let im = &mut self.p.image[k];
                for ax in 0..3 {
                    im[ax] += img[ax];
                }
            }
        }
        let reorder = self.params.reorder_interval > 0
            && self.n_builds.is_multiple_of(self.params.reorder_interval);
        self.n_builds += 1;
        // the reordering applied (new index -> old index), if any
        let mut moved: Option<Vec<u32>> = None;
        if reorder {
            let level = &self.grid.levels[0];
            let mut keys: Vec<(u64, u32)> = (0..n)
                .map(|k| {
                    (
                        level.linear(level.coords(&self.sbox, &self.p.position[k])) as u64,
                        k as u32,
                    )
                })
                .collect();
            keys.sort_unstable();
            let perm: Vec<u32> = keys.iter().map(|e| e.1).collect();
            if perm.iter().enumerate().any(|(a, &b)| a as u32 != b) {
                self.p.permute(&perm);
                let np = self.planes.len();
                if np > 0 {
                    self.plane_spring = perm
                        .iter()
                        .flat_map(|&o| {
                            self.plane_spring[o as usize * np..(o as usize + 1) * np]
                                .iter()
                                .copied()
                        })
                        .collect();
                    if !self.plane_plastic.is_empty() {
                        self.plane_plastic = perm
                            .iter()
                            .flat_map(|&o| {
                                self.plane_plastic[o as usize * np..(o as usize + 1) * np]
                                    .iter()
                                    .copied()
                            })
                            .collect();
                    }
                }
                for k in 0..n {
                    self.index_of_id[self.p.id[k] as usize] = k as u32;
                }
                self.grid = Grid::new(&self.sbox, &self.p.radius, self.params.skin);
                moved = Some(perm);
            }
        }
        self.grid.fill(&self.sbox, &self.p.position);
        let pairs = verlet::find_pairs(
            &self.grid,
            &self.sbox,
            &self.p.position,
            &self.p.radius,
            &self.p.kind,
            self.params.skin,
        );
        let old = std::mem::take(&mut self.list);
        self.list = verlet::build_list(
            n,
            &pairs,
            &old,
            moved.as_deref(),
            self.law.normal.needs_plastic_memory(),
        );
        self.ref_pos.clone_from(&self.p.position);
        self.partition = Partition::default();
    }

    /// Computes forces and torques at the current positions; with `kick`, applies the second
    /// half kick. Without it (set-up), histories are evaluated with a zero increment.
    pub(crate) fn compute_forces(&mut self, kick: bool) -> Result<()> {
        match self.segment(0, true, kick).1 {
            SegmentEnd::Forces(r) => self.check(r),
            _ => Ok(()),
        }
    }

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
        if r.bad_plane != u64::MAX {
            let k = r.bad_plane as usize;
            let ratio = self
                .planes
                .iter()
                .map(|pl| {
                    let (pt, _) = pl.state(self.time);
                    (self.p.radius[k] - (self.p.position[k] - pt).dot(&pl.normal))
                        / self.p.radius[k]
                })
                .fold(f64::MIN, f64::max);
            return Err(DemError::ExcessiveOverlap {
                id_a: self.p.id[k],
                id_b: u64::MAX,
                ratio,
                limit: self.params.overlap_limit,
                step: self.step,
                time: self.time,
            });
        }
        Ok(())
    }

    /// Total mechanical energy: kinetic + rotational + elastic + gravitational [J].
    pub(crate) fn mechanical_energy(&self) -> f64 {
        let e = self.energy_parts();
        e.kinetic + e.rotational + e.elastic + e.potential
    }

    /// Energy bookkeeping (see [`Energy`]).
    pub fn energy(&self) -> Energy {
        let mut e = self.energy_parts();
        e.wall_work = self.wall_work;
        e.dissipated = self.initial_energy + self.wall_work
            - (e.kinetic + e.rotational + e.elastic + e.potential);
        e
    }

    fn energy_parts(&self) -> Energy {
        let p = &self.p;
        let mut e = Energy::default();
        for k in 0..p.len() {
            if p.is_wall(k) {
                continue;
            }
            e.kinetic += 0.5 * p.mass[k] * p.velocity[k].norm_squared();
            e.rotational += 0.5 * p.inertia[k] * p.angular_velocity[k].norm_squared();
            e.potential -= p.mass[k] * self.gravity.dot(&self.unwrapped_position(k));
        }
        for q in 0..self.list.len() {
            let (i, j) = (self.list.i[q] as usize, self.list.j[q] as usize);
            let d = p.position[i] - p.position[j] - self.shifts[self.list.shift[q] as usize];
            let alpha = p.radius[i] + p.radius[j] - d.norm();
            if alpha > 0.0 {
                let pm = self.materials.pair(p.material[i], p.material[j]);
                let r_eff = p.radius[i] * p.radius[j] / (p.radius[i] + p.radius[j]);
                e.elastic += contact::contact_elastic_energy(
                    &self.law,
                    pm,
                    r_eff,
                    alpha,
                    &self.list.spring[q],
                    self.list.plastic.get(q),
                );
            }
        }
        let np = self.planes.len();
        for (ip, pl) in self.planes.iter().enumerate() {
            let (pt, _) = pl.state(self.time);
            for k in 0..p.len() {
                if p.is_wall(k) {
                    continue;
                }
                let alpha = p.radius[k] - (p.position[k] - pt).dot(&pl.normal);
                if alpha > 0.0 {
                    let pm = self.materials.pair(p.material[k], pl.material);
                    e.elastic += contact::contact_elastic_energy(
                        &self.law,
                        pm,
                        p.radius[k],
                        alpha,
                        &self.plane_spring[k * np + ip],
                        self.plane_plastic.get(k * np + ip),
                    );
                }
            }
        }
        e
    }

    /// A copy of the state for output and coarse-graining, in stable-id order.
    pub fn snapshot(&self) -> crate::fields::Snapshot {
        let n = self.p.len();
        let mut s = crate::fields::Snapshot {
            time: self.time,
            id: Vec::with_capacity(n),
            position: Vec::with_capacity(n),
            velocity: Vec::with_capacity(n),
            angular_velocity: Vec::with_capacity(n),
            radius: Vec::with_capacity(n),
            species: Vec::with_capacity(n),
            is_wall: Vec::with_capacity(n),
            box_lo: self.sbox.lo.into(),
            box_hi: self.sbox.hi.into(),
            periodic: self.sbox.periodic,
        };
        for id in 0..n {
            let k = self.index_of_id[id] as usize;
            let (y, _) = self.sbox.wrap(self.p.position[k]);
            s.id.push(id as u64);
            s.position.push(y.into());
            s.velocity.push(self.p.velocity[k].into());
            s.angular_velocity.push(self.p.angular_velocity[k].into());
            s.radius.push(self.p.radius[k]);
            s.species.push(self.p.species[k]);
            s.is_wall.push(self.p.is_wall(k));
        }
        s
    }
}

/// Pass B on one range: incoming cross pairs, own pairs in list order, planes, gravity, kick.
fn pass_b(
    ctx: &Ctx<'_>,
    rg: &mut RangeMut<'_>,
    buf: &[Option<ContactForce>],
    kick: bool,
    np: usize,
) -> Report {
    let s = rg.start;
    let mut rep = Report::NONE;
    rg.force.iter_mut().for_each(|f| *f = V3::zeros());
    rg.torque.iter_mut().for_each(|t| *t = V3::zeros());
    for &(k, slot) in rg.incoming {
        if let Some(cf) = &buf[slot as usize] {
            let l = k as usize - s;
            rg.force[l] -= cf.force;
            rg.torque[l] += cf.torque_j;
        }
    }
    let mut cursor = 0usize;
    let half = 0.5 * ctx.dt;
    let end = rg.end;
    for i in s..end {
        let li = i - s;
        let vi = rg.vel[li];
        let wi = rg.omega[li];
        let xi = ctx.pos[i];
        let ri = ctx.radius[i];
        let icm_i = ctx.icm[i];
        let mat_i = ctx.mat[i];
        // contributions of earlier rows and incoming pairs are already in force[li]; adding
        // the own row in list order keeps the serial summation order
        let mut fi = rg.force[li];
        let mut ti = rg.torque[li];
        let p0 = ctx.row_start[i] as usize;
        let p1 = ctx.row_start[i + 1] as usize;
        let js = &ctx.lj[p0..p1];
        let shs = &ctx.lshift[p0..p1];
        let springs = &mut rg.spring[p0 - rg.pair0..p1 - rg.pair0];
        for (k, ((&ju, &sh), spring)) in js.iter().zip(shs).zip(springs.iter_mut()).enumerate() {
            let j = ju as usize;
            let q = p0 + k;
            if j < end {
                let d = xi - ctx.pos[j] - ctx.shifts[sh as usize];
                let rj = ctx.radius[j];
                let rs = ri + rj;
                let d2 = d.norm_squared();
                let pm_hist = if ctx.plastic {
                    Some(&mut rg.plastic[q - rg.pair0])
                } else {
                    None
                };
                if d2 >= rs * rs {
                    reset(spring, pm_hist);
                    continue;
                }
                let lj = j - s;
                let m_eff = 1.0 / (icm_i + ctx.icm[j]);
                let pm = ctx.materials.pair(mat_i, ctx.mat[j]);
                let cf = ctx.contact(
                    q,
                    d,
                    d2,
                    ri,
                    rj,
                    m_eff,
                    pm,
                    vi,
                    rg.vel[lj],
                    wi,
                    rg.omega[lj],
                    spring,
                    pm_hist,
                    &mut rep.bad_pair,
                );
                fi += cf.force;
                ti += cf.torque_i;
                rg.force[lj] -= cf.force;
                rg.torque[lj] += cf.torque_j;
            } else {
                debug_assert_eq!(rg.cross[cursor] as usize, q);
                if let Some(cf) = &buf[rg.cross0 + cursor] {
                    fi += cf.force;
                    ti += cf.torque_i;
                }
                cursor += 1;
            }
        }
        rg.force[li] = fi;
        rg.torque[li] = ti;
        // particle i is complete apart from planes and gravity
        let free = matches!(ctx.kind[i], ParticleKind::Free);
        if free {
            for (ip, (pl, pt, pv)) in ctx.plane_state.iter().enumerate() {
                let h = (ctx.pos[i] - pt).dot(&pl.normal);
                let hidx = li * np + ip;
                let ri = ctx.radius[i];
                if h >= ri {
                    rg.plane_spring[hidx] = V3::zeros();
                    if ctx.plastic {
                        rg.plane_plastic[hidx] = PlasticMemory::default();
                    }
                    continue;
                }
                let m = 1.0 / ctx.icm[i];
                let g = ContactGeometry::sphere_plane(pl.normal, h, ri, m, vi, wi, *pv);
                if g.overlap > ctx.overlap_limit * ri && (i as u64) < rep.bad_plane {
                    rep.bad_plane = i as u64;
                }
                let pm = ctx.materials.pair(ctx.mat[i], pl.material);
                let plm = if ctx.plastic {
                    Some(&mut rg.plane_plastic[hidx])
                } else {
                    None
                };
                let cf = contact::evaluate(
                    ctx.law,
                    pm,
                    &g,
                    &mut rg.plane_spring[hidx],
                    plm,
                    ctx.hist_dt,
                );
                rg.force[li] += cf.force;
                rg.torque[li] += cf.torque_i;
                // power delivered by a moving plane
                rg.work[i / BLOCK - s / BLOCK] += cf.force.dot(pv);
            }
            rg.force[li] += ctx.gravity * ctx.mass[i];
            if kick {
                rg.vel[li] += rg.force[li] * (half / ctx.mass[i]);
                rg.omega[li] += rg.torque[li] * (half / ctx.inertia[i]);
            }
            let ok = rg.force[li]
                .iter()
                .chain(rg.vel[li].iter())
                .all(|c| c.is_finite());
            if !ok && (i as u64) < rep.non_finite {
                rep.non_finite = i as u64;
            }
        } else {
            // power delivered by a moving wall particle: minus (force on it) . (its velocity)
            rg.work[i / BLOCK - s / BLOCK] -= rg.force[li].dot(&rg.vel[li]);
        }
    }
    rep
}

/// Why a segment of steps stopped.
#[derive(Debug, Clone, Copy)]
enum SegmentEnd {
    /// All requested steps are done.
    Done,
    /// The last step's drift moved a particle more than half the skin: the list must be
    /// rebuilt before its forces are computed.
    Rebuild,
    /// The drift put `particle` outside a non-periodic `axis` (3: not finite).
    Drift { particle: u64, axis: usize },
    /// A force pass tripped a guard.
    Forces(Report),
}

/// What each thread publishes at a barrier.
#[derive(Debug, Clone, Copy)]
struct Slot {
    /// Largest squared displacement since the list build [m^2].
    md2: f64,
    /// First particle out of bounds and the axis (3: not finite), `u64::MAX` if none.
    bad: (u64, usize),
    /// Guards of the force passes.
    report: Report,
}

impl Default for Slot {
    fn default() -> Self {
        Self {
            md2: 0.0,
            bad: (u64::MAX, 0),
            report: Report::NONE,
        }
    }
}

/// Everything a segment's threads share. Arrays wrapped in [`Shared`] are written by the
/// thread that owns a particle range; the pass discipline is:
///
/// | pass | writes (own range only) | reads |
/// | --- | --- | --- |
/// | drift | position, velocity, angular velocity | own force, torque |
/// | A (cross pairs) | springs and cross slots of an equal share of the cross pairs | all positions and velocities |
/// | B (own pairs) | force, torque, velocity, angular velocity, springs, plane springs, block work | own positions, all cross slots |
///
/// with a barrier after each pass, so no element is written in a pass in which another
/// thread reads it. After the barrier that ends pass B, thread 0 reads all block work, which
/// only pass B (after two more barriers) writes again.
struct Team<'a> {
    part: &'a Partition,
    pos: Shared<'a, V3>,
    vel: Shared<'a, V3>,
    omega: Shared<'a, V3>,
    force: Shared<'a, V3>,
    torque: Shared<'a, V3>,
    spring: Shared<'a, V3>,
    plastic_mem: Shared<'a, PlasticMemory>,
    plane_spring: Shared<'a, V3>,
    plane_plastic: Shared<'a, PlasticMemory>,
    cross_buf: Shared<'a, Option<ContactForce>>,
    block_work: Shared<'a, f64>,
    fixed: Fixed<'a>,
    refp: &'a [V3],
    image: &'a [[i32; 3]],
    ref_pos: &'a [V3],
    li: &'a [u32],
    planes: &'a [Plane],
    motions: &'a [Motion],
    sbox: SimBox,
    half_skin: f64,
    kick: bool,
    barrier: Barrier,
    slots: Vec<Mutex<Slot>>,
}

/// Time, step count and wall work carried through a segment.
type Clock = (f64, u64, f64);

// The passes hand out references into `Shared` arrays under the discipline documented on
// `Team`; every unsafe block names the pass it belongs to.
#[allow(unsafe_code)]
impl Team<'_> {
    fn slot(&self, t: usize) -> std::sync::MutexGuard<'_, Slot> {
        self.slots[t].lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The step loop of thread `t` (range `t`). All threads return the same step count and
    /// end; only thread 0 accumulates the wall work, so its return is the segment's result.
    fn body(
        &self,
        t: usize,
        (mut time, mut step, mut wall_work): Clock,
        steps: u64,
        forces_first: bool,
    ) -> (u64, SegmentEnd, Clock) {
        // a panic here must not leave the other threads waiting at a barrier
        let _guard = PoisonOnPanic(&self.barrier);
        let nt = self.slots.len();
        let mut done = 0u64;
        let mut pending = forces_first;
        let mut plane_state: Vec<(Plane, V3, V3)> = Vec::with_capacity(self.planes.len());
        loop {
            if !pending {
                if done == steps {
                    return (done, SegmentEnd::Done, (time, step, wall_work));
                }
                let t_new = time + self.fixed.dt;
                // SAFETY: drift pass, own range only (see `Team`); barrier below.
                let (md2, bad) = unsafe { self.drift(t, t_new) };
                {
                    let mut s = self.slot(t);
                    s.md2 = md2;
                    s.bad = bad;
                }
                time = t_new;
                step += 1;
                done += 1;
                self.barrier.wait();
                let (mut gmd2, mut gbad) = (0.0f64, (u64::MAX, 0usize));
                for u in 0..nt {
                    let s = self.slot(u);
                    gmd2 = gmd2.max(s.md2);
                    gbad = gbad.min(s.bad);
                }
                if gbad.0 != u64::MAX {
                    return (
                        done,
                        SegmentEnd::Drift {
                            particle: gbad.0,
                            axis: gbad.1,
                        },
                        (time, step, wall_work),
                    );
                }
                if gmd2 > self.half_skin * self.half_skin {
                    return (done, SegmentEnd::Rebuild, (time, step, wall_work));
                }
            }
            pending = false;
            plane_state.clear();
            plane_state.extend(self.planes.iter().map(|pl| {
                let (pt, v) = pl.state(time);
                (*pl, pt, v)
            }));
            // SAFETY: pass A, see `Team`; barrier below.
            let rep_a = unsafe { self.pass_a(t, &plane_state) };
            self.barrier.wait();
            // SAFETY: pass B, see `Team`; barrier below.
            let rep_b = unsafe { self.pass_b(t, &plane_state) };
            self.slot(t).report = Report::merge(rep_a, rep_b);
            self.barrier.wait();
            let mut report = Report::NONE;
            for u in 0..nt {
                report = Report::merge(report, self.slot(u).report);
            }
            if self.kick && t == 0 {
                // SAFETY: only pass B writes block work, two barriers from here.
                let w = unsafe { self.block_work.all() };
                wall_work += w.iter().sum::<f64>() * self.fixed.dt;
            }
            if report.any() {
                return (done, SegmentEnd::Forces(report), (time, step, wall_work));
            }
        }
    }

    /// Read-only context of the force passes.
    ///
    /// # Safety
    /// No thread writes positions until the caller's next barrier.
    unsafe fn ctx<'b>(&'b self, plane_state: &'b [(Plane, V3, V3)]) -> Ctx<'b> {
        Ctx {
            // SAFETY: the caller's promise.
            pos: unsafe { self.pos.all() },
            plane_state,
            fixed: &self.fixed,
        }
    }

    /// Half kick and drift of range `t`; walls to their prescribed state at `t_new`.
    /// Returns the largest squared displacement since the list build and the first particle
    /// out of bounds.
    ///
    /// # Safety
    /// Drift pass of the discipline of [`Team`].
    unsafe fn drift(&self, t: usize, t_new: f64) -> (f64, (u64, usize)) {
        let (a, b) = self.part.ranges[t];
        let (dt, half) = (self.fixed.dt, 0.5 * self.fixed.dt);
        let sbox = &self.sbox;
        let lengths = sbox.lengths();
        // SAFETY: own range, written only by this thread in this pass.
        let (xs, vs, ws) = unsafe {
            (
                self.pos.range_mut(a, b),
                self.vel.range_mut(a, b),
                self.omega.range_mut(a, b),
            )
        };
        // SAFETY: forces and torques are written only in pass B.
        let (force, torque) = unsafe { (self.force.all(), self.torque.all()) };
        let mut md2 = 0.0f64;
        let mut bad = (u64::MAX, 0usize);
        for (o, ((x, v), w)) in xs
            .iter_mut()
            .zip(vs.iter_mut())
            .zip(ws.iter_mut())
            .enumerate()
        {
            let k = a + o;
            match self.fixed.kind[k] {
                ParticleKind::Free => {
                    *v += force[k] * (half / self.fixed.mass[k]);
                    *w += torque[k] * (half / self.fixed.inertia[k]);
                    *x += *v * dt;
                    if !(x[0].is_finite() && x[1].is_finite() && x[2].is_finite()) {
                        bad = bad.min((k as u64, 3));
                    }
                    for ax in 0..3 {
                        if !sbox.periodic[ax] && (x[ax] < sbox.lo[ax] || x[ax] > sbox.hi[ax]) {
                            bad = bad.min((k as u64, ax));
                        }
                    }
                }
                ParticleKind::Wall { motion } => {
                    let m = &self.motions[motion as usize];
                    let im = self.image[k];
                    let shift = V3::new(
                        im[0] as f64 * lengths[0],
                        im[1] as f64 * lengths[1],
                        im[2] as f64 * lengths[2],
                    );
                    let xu = m.position(self.refp[k], t_new);
                    *x = xu - shift;
                    *v = m.velocity(xu, t_new);
                    *w = m.angular_velocity();
                }
            }
            md2 = md2.max((*x - self.ref_pos[k]).norm_squared());
        }
        (md2, bad)
    }

    /// Pass A, share `t` of `nt`: an equal share of all cross pairs (second particle in a
    /// later range) into their buffer slots, whichever range they belong to.
    ///
    /// # Safety
    /// Pass A of the discipline of [`Team`].
    unsafe fn pass_a(&self, t: usize, plane_state: &[(Plane, V3, V3)]) -> Report {
        let part = self.part;
        let (nc, nt) = (part.cross.len(), self.slots.len());
        let (c0, c1) = (nc * t / nt, nc * (t + 1) / nt);
        let mut rep = Report::NONE;
        if c0 == c1 {
            return rep;
        }
        // SAFETY: positions and velocities are read-only in pass A; the springs of this
        // share's pairs and its cross slots are written only by this thread.
        let (ctx, vel, omega, buf) = unsafe {
            (
                self.ctx(plane_state),
                self.vel.all(),
                self.omega.all(),
                self.cross_buf.range_mut(c0, c1),
            )
        };
        for (slot, &pq) in buf.iter_mut().zip(&part.cross[c0..c1]) {
            let q = pq as usize;
            let (i, j) = (self.li[q] as usize, self.fixed.lj[q] as usize);
            // SAFETY: pair `q` is in this share only (see above).
            let (spring, pm) = unsafe {
                (
                    self.spring.get_mut(q),
                    if self.fixed.plastic {
                        Some(self.plastic_mem.get_mut(q))
                    } else {
                        None
                    },
                )
            };
            *slot = ctx.pair(q, i, j, vel, omega, spring, pm, &mut rep.bad_pair);
        }
        rep
    }

    /// Pass B of range `t` (see [`pass_b`]).
    ///
    /// # Safety
    /// Pass B of the discipline of [`Team`].
    unsafe fn pass_b(&self, t: usize, plane_state: &[(Plane, V3, V3)]) -> Report {
        let part = self.part;
        let (a, b) = part.ranges[t];
        let (p0, p1) = (
            self.fixed.row_start[a] as usize,
            self.fixed.row_start[b] as usize,
        );
        let np = self.planes.len();
        // SAFETY: everything mutable here belongs to range `t`; positions and cross slots
        // are read-only in pass B.
        let (ctx, buf, mut rg) = unsafe {
            (
                self.ctx(plane_state),
                self.cross_buf.all(),
                RangeMut {
                    start: a,
                    end: b,
                    pair0: p0,
                    force: self.force.range_mut(a, b),
                    torque: self.torque.range_mut(a, b),
                    vel: self.vel.range_mut(a, b),
                    omega: self.omega.range_mut(a, b),
                    spring: self.spring.range_mut(p0, p1),
                    plastic: if self.fixed.plastic {
                        self.plastic_mem.range_mut(p0, p1)
                    } else {
                        self.plastic_mem.range_mut(0, 0)
                    },
                    plane_spring: self.plane_spring.range_mut(a * np, b * np),
                    plane_plastic: if self.fixed.plastic {
                        self.plane_plastic.range_mut(a * np, b * np)
                    } else {
                        self.plane_plastic.range_mut(0, 0)
                    },
                    work: self.block_work.range_mut(a / BLOCK, b.div_ceil(BLOCK)),
                    cross: &part.cross[part.cross_start[t]..part.cross_start[t + 1]],
                    cross0: part.cross_start[t],
                    incoming: &part.incoming[part.incoming_start[t]..part.incoming_start[t + 1]],
                },
            )
        };
        rg.work.iter_mut().for_each(|w| *w = 0.0);
        pass_b(&ctx, &mut rg, buf, self.kick, np)
    }
}
