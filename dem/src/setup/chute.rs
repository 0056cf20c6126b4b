//! The periodic chute of the peer benchmark (LIGGGHTS `bench_chute.in`): the steady state of
//! a 20 d x 10 d x ~20 d chute cell after 6 s of flow (`data.t6s`, embedded), optionally tiled.
//!
//! Spheres d = 2 mm, rho = 2500 kg/m^3, E = 5 MPa, nu = 0.3, e = 0.5, mu = 0.5 for every
//! pair and the walls, `hertz_restitution` with LIGGGHTS defaults; type 1 flows, type 2 is the
//! frozen rough base (wall particles, nominal mass in m* as LIGGGHTS uses it); flat walls at
//! z = 0 and at the top of the box; gravity 9.81 m/s^2 tilted by the chute angle in x-z;
//! x and y periodic; dt = 1.3e-5 s; skin 1 mm.

use super::lammps_data::LammpsData;
use crate::SimBox;
use crate::contact::{ContactLaw, CoulombCap};
use crate::error::Result;
use crate::material::Material;
use crate::particles::Sphere;
use crate::system::{SystemBuilder, WallMass};
use crate::walls::Plane;

/// The LIGGGHTS steady chute state (4,374 spheres, 20 d x 10 d cell) as a data file.
pub const CHUTE_T6S: &str = include_str!("../../benches/data/data.t6s");

/// Parameters of the periodic chute set-up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChuteSetup {
    /// Inclination [degrees].
    pub angle_deg: f64,
    /// Time step [s].
    pub dt: f64,
    /// Verlet skin [m].
    pub skin: f64,
    /// Young's modulus [Pa].
    pub youngs_modulus: f64,
    /// Poisson ratio.
    pub poisson_ratio: f64,
    /// Coefficient of restitution.
    pub restitution: f64,
    /// Friction coefficient.
    pub friction: f64,
    /// What the Coulomb limit caps (LIGGGHTS: the spring only; our default: the total).
    pub coulomb_cap: CoulombCap,
}

impl Default for ChuteSetup {
    /// The benchmark values: 24 degrees, dt = 1.3e-5 s, skin 1 mm, E = 5 MPa, nu = 0.3,
    /// e = 0.5, mu = 0.5, Coulomb cap on the total tangential force.
    fn default() -> Self {
        Self {
            angle_deg: 24.0,
            dt: 1.3e-5,
            skin: 1e-3,
            youngs_modulus: 5e6,
            poisson_ratio: 0.3,
            restitution: 0.5,
            friction: 0.5,
            coulomb_cap: CoulombCap::Total,
        }
    }
}

/// The embedded chute state, tiled `nx` x `ny` (2 x 2 gives the 17,496-sphere benchmark).
pub fn chute_data(nx: usize, ny: usize) -> Result<LammpsData> {
    Ok(LammpsData::parse(CHUTE_T6S, "data.t6s")?.tile(nx, ny))
}

/// A builder for the periodic chute from a data file (type 1 free, type >= 2 frozen base).
pub fn chute_builder(data: &LammpsData, setup: &ChuteSetup) -> Result<SystemBuilder> {
    let mut b = SystemBuilder::new(SimBox::new(data.lo, data.hi, [true, true, false]));
    let rho = data.atoms.first().map_or(2500.0, |a| a.density);
    let mat = b.material(
        Material::new(setup.youngs_modulus, setup.poisson_ratio, rho)
            .with_restitution(setup.restitution)
            .with_friction(setup.friction),
    )?;
    let a = setup.angle_deg.to_radians();
    let mut law = ContactLaw::hertz_restitution();
    law.coulomb_cap = setup.coulomb_cap;
    b.contact_law(law)
        .gravity([9.81 * a.sin(), 0.0, -9.81 * a.cos()])
        .time_step(setup.dt)
        .skin(setup.skin)
        .wall_mass(WallMass::Nominal)
        .add_plane(Plane::fixed([0.0, 0.0, data.lo[2]], [0.0, 0.0, 1.0], mat))
        .add_plane(Plane::fixed([0.0, 0.0, data.hi[2]], [0.0, 0.0, -1.0], mat));
    for at in &data.atoms {
        let s = Sphere::new(at.position, 0.5 * at.diameter, mat)
            .with_velocity(at.velocity)
            .with_angular_velocity(at.angular_velocity)
            .with_species(at.atom_type - 1);
        if at.atom_type == 1 {
            b.add_sphere(s);
        } else {
            b.add_wall_sphere(s.with_velocity([0.0; 3]).with_angular_velocity([0.0; 3]), 0);
        }
    }
    Ok(b)
}
