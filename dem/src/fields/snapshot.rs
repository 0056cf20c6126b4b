//! A plain, engine-independent copy of the particle state at one instant.

/// The particle state at one instant, as the field and I/O code sees it.
///
/// It is independent of the engine's internal layout so that imported data (LAMMPS/LIGGGHTS
/// dumps) and our own runs go through the same coarse-graining and output code. All vectors
/// have one entry per particle. Units are SI (m, m/s, rad/s, s).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Snapshot {
    /// Simulated time of the snapshot [s].
    pub time: f64,
    /// Particle identifiers (stable over a run or a dump series).
    pub id: Vec<u64>,
    /// Centre positions [m].
    pub position: Vec<[f64; 3]>,
    /// Translational velocities [m/s].
    pub velocity: Vec<[f64; 3]>,
    /// Angular velocities [rad/s]; zero where unknown.
    pub angular_velocity: Vec<[f64; 3]>,
    /// Radii [m].
    pub radius: Vec<f64>,
    /// Species (particle type) index, starting at 0.
    pub species: Vec<u32>,
    /// Whether the particle belongs to a wall (prescribed motion, not a free particle).
    pub is_wall: Vec<bool>,
    /// Lower corner of the simulation box [m].
    pub box_lo: [f64; 3],
    /// Upper corner of the simulation box [m].
    pub box_hi: [f64; 3],
    /// Periodicity of each axis.
    pub periodic: [bool; 3],
}

impl Snapshot {
    /// Number of particles (free and wall).
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// Whether the snapshot holds no particle.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }
}
