//! Set-up: [`SystemBuilder`] collects the box, materials, contact law, walls and spheres,
//! validates them and builds the initial [`System`] (neighbour list and first forces).

use super::System;
use crate::boundary::SimBox;
use crate::contact::{
    ContactLaw, NormalForce, NormalModel, PlasticMemory, RollingModel, RollingResistance,
};
use crate::detection::verlet::{self, PairList, Partition};
use crate::error::{DemError, Result, invalid};
use crate::integrate::{DEFAULT_RAYLEIGH_FRACTION, rayleigh_time};
use crate::material::{Material, MaterialId, MaterialTable};
use crate::mesh::MeshWall;
use crate::particles::{ParticleKind, Particles, Sphere};
use crate::walls::{Motion, MotionId, Plane};
use nalgebra::Vector3;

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
    /// when two particles may have approached each other by `skin` (the smaller of twice the
    /// largest displacement and the spread of the displacements, `system::displacement`).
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
///
/// A builder for a law with other sub-models than the library's enums starts from
/// [`SystemBuilder::with_contact_law`].
#[derive(Debug, Clone)]
pub struct SystemBuilder<N = NormalModel, R = RollingModel> {
    sbox: SimBox,
    materials: MaterialTable,
    law: ContactLaw<N, R>,
    gravity: V3,
    planes: Vec<Plane>,
    meshes: Vec<MeshWall>,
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
/// pairs saves. It was 8,192, set when the demo chute (8,000 pairs plus particles) ran 1 s of
/// flow in 5.4 s on one thread and 6.5 s on two, before the team's spin-then-park barriers
/// and the contact-weighted split. Measured again on a quiet 2-core host
/// (`segflow bench dem --system demo --threads 2 --grain G`): 3,000 steps took 0.99-1.00 s at
/// 8,192 (one thread), 0.59-0.62 s at 2,048 and 0.58 s at 1,024, with the same state digest;
/// the whole `segflow demo` fell from 110 to 95 s.
pub const DEFAULT_PARALLEL_GRAIN: usize = 2048;

/// Default weight of a pair in contact (against 1 for a listed pair out of contact and 1 per
/// particle) in the split into thread ranges ([`System::set_contact_weight`]). Measured on
/// the demo chute on two threads (thread CPU time of pass B): thread 0 did 55-57 % of the
/// work with weight 0, 52-53 % with 2, 51 % with 3 to 8; on the benchmark chute 50 % with any.
pub const DEFAULT_CONTACT_WEIGHT: f64 = 4.0;

impl SystemBuilder {
    /// A builder for a system in `sbox` with the seed's `elastic` law, no gravity, time step
    /// 1/4 of the Rayleigh time.
    pub fn new(sbox: SimBox) -> Self {
        Self::with_contact_law(sbox, ContactLaw::default())
    }
}

impl<N: NormalForce, R: RollingResistance> SystemBuilder<N, R> {
    /// A builder for a system in `sbox` with contact law `law` (any sub-models, e.g. a
    /// user-defined normal model: [`ContactLaw::with_normal`]), no gravity, time step 1/4 of
    /// the Rayleigh time.
    pub fn with_contact_law(sbox: SimBox, law: ContactLaw<N, R>) -> Self {
        Self {
            sbox,
            materials: MaterialTable::new(),
            law,
            gravity: V3::zeros(),
            planes: Vec::new(),
            meshes: Vec::new(),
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
    pub fn contact_law(&mut self, law: ContactLaw<N, R>) -> &mut Self {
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

    /// Adds a triangle-mesh wall (validated at `build`: material, motion).
    pub fn add_mesh(&mut self, m: MeshWall) -> &mut Self {
        self.meshes.push(m);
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
    pub fn build(self) -> Result<System<N, R>> {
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
        for (k, m) in self.meshes.iter().enumerate() {
            m.validate(k, self.materials.len())?;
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
        let grid = super::neighbours::checked_grid(&self.sbox, &p.radius, skin)?;
        let plastic = self.law.normal.keeps_memory();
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
            meshes: self.meshes,
            mesh_contacts: vec![Vec::new(); n],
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
            stop_after_drift: false,
            work_mask: Vec::new(),
            stage_times: Default::default(),
            contact_weight: crate::system::DEFAULT_CONTACT_WEIGHT,
        };
        sys.n_free = sys.p.free_count();
        sys.rebuild();
        sys.compute_forces(false)?;
        sys.initial_energy = sys.mechanical_energy();
        Ok(sys)
    }
}
