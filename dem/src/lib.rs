//! # segflow-dem: soft-sphere discrete element engine
//!
//! The particle side of segflow. Particles are stored as struct-of-arrays ([`Particles`]);
//! contact laws ([`ContactLaw`]) are composed from normal ([`NormalForce`]; the library's
//! [`NormalModel`]: the seed's `elastic` and `plastic` models, LIGGGHTS'
//! `hertz_restitution`, `linear`), tangential (history spring with Coulomb cap) and rolling
//! ([`RollingResistance`]) sub-models, resolved at compile time (a user-defined normal model:
//! `examples/custom_normal_model.rs`); detection uses multi-level cell
//! lists with a Verlet skin and periodic images; walls are particles with prescribed
//! [`Motion`] or analytic [`Plane`]s. A [`System`] is set up with a [`SystemBuilder`], then
//! advanced with [`System::step`] / [`System::run`] (velocity Verlet, Rayleigh time step).
//! Results are bitwise identical for any number of rayon threads, and a run resumed from a
//! checkpoint ([`System::write_checkpoint`], [`System::read_checkpoint`]) is bitwise
//! identical to an uninterrupted one.
//!
//! ```
//! use dem::{ContactLaw, Material, Plane, SimBox, Sphere, SystemBuilder};
//!
//! // a 2 mm glass bead dropped on a floor
//! let mut b = SystemBuilder::new(SimBox::new([0.0; 3], [0.01, 0.01, 0.01], [true, true, false]));
//! let glass = b.material(Material::new(5e6, 0.3, 2500.0).with_restitution(0.5)).unwrap();
//! b.contact_law(ContactLaw::hertz_restitution())
//!     .gravity([0.0, 0.0, -9.81])
//!     .add_plane(Plane::fixed([0.0; 3], [0.0, 0.0, 1.0], glass));
//! b.add_sphere(Sphere::new([0.005, 0.005, 0.002], 1e-3, glass));
//! let mut sys = b.build().unwrap();
//! sys.run(20_000, &mut []).unwrap(); // ~0.5 s: the bead has come to rest on the floor
//! let z = sys.particles().position[0].z;
//! assert!((z - 1e-3).abs() < 5e-5, "resting height {z}");
//! ```
//!
//! [`fields`] turns particle snapshots (ours, via [`System::snapshot`], or imported) into depth
//! profiles and fields, [`io`] reads and writes particle files (VTK for ParaView,
//! LAMMPS/LIGGGHTS dumps).

pub mod boundary;
pub mod checkpoint;
pub mod contact;
pub(crate) mod detection;
pub mod dpd;
pub mod error;
pub mod fields;
pub mod integrate;
pub mod io;
pub mod material;
pub mod mesh;
pub mod observe;
pub mod parallel;
pub mod particles;
pub mod setup;
pub mod system;
pub(crate) mod team;
pub mod walls;

pub use boundary::SimBox;
pub use contact::{
    ContactLaw, CoulombCap, NormalForce, NormalModel, RollingModel, RollingResistance,
};
pub use error::{DemError, Result};
pub use material::{Material, MaterialId, MaterialTable};
pub use mesh::{MeshWall, TriMesh};
pub use observe::{CheckpointWriter, Energy, EnergyRecorder, Observer};
pub use particles::{ParticleKind, Particles, Sphere};
pub use system::{
    DEFAULT_CONTACT_WEIGHT, DEFAULT_PARALLEL_GRAIN, MemoryUse, Parameters, StageTimes, System,
    SystemBuilder, ThreadTimes, WallMass,
};
pub use walls::{Motion, MotionId, Plane};
