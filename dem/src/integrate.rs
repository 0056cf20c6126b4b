//! Time integration: velocity Verlet for translation and rotation (seed eqs. 2.3-2.4) and the
//! Rayleigh time-step criterion (seed eq. 2.5).
//!
//! One step of length `dt`:
//! 1. half kick and drift: `v += dt/2 F/m`, `w += dt/2 T/I`, `x += dt v` (free particles);
//!    wall particles are placed at their prescribed position and velocity at `t + dt`;
//! 2. the neighbour list is rebuilt if some particle moved more than skin/2;
//! 3. forces and torques at `t + dt` (contacts with the half-step velocities, as in LIGGGHTS
//!    `nve/sphere`), gravity;
//! 4. second half kick `v += dt/2 F/m`, `w += dt/2 T/I`.
//!
//! Spheres need no orientation; the torque-free rotation of a sphere is `I dw/dt = T`.

use crate::material::Material;

/// Rayleigh time `t_R = pi R / (0.1631 nu + 0.8766) sqrt(rho / G)` [s] of a sphere of radius
/// `r` (Thornton & Randall 1988; seed eq. 2.5).
pub fn rayleigh_time(m: &Material, r: f64) -> f64 {
    let alpha0 = 0.1631 * m.poisson_ratio + 0.8766;
    std::f64::consts::PI * r / alpha0 * (m.density / m.shear_modulus()).sqrt()
}

/// The seed's default fraction of the Rayleigh time used as time step (1/4).
pub const DEFAULT_RAYLEIGH_FRACTION: f64 = 0.25;
