//! Time integration: velocity Verlet for translation and rotation (seed eqs. 2.3-2.4) and the
//! Rayleigh time-step criterion (seed eq. 2.5).
//!
//! One step of length `dt`:
//! 1. half kick and drift: `v += dt/2 F/m`, `w += dt/2 T/I`, `x += dt v` (free particles);
//!    wall particles are placed at their prescribed position and velocity at `t + dt`;
//! 2. the neighbour list is rebuilt if two particles may have approached by the skin
//!    (`crate::system::displacement`);
//! 3. forces and torques at `t + dt` (contacts with the half-step velocities, as in LIGGGHTS
//!    `nve/sphere`), gravity;
//! 4. second half kick `v += dt/2 F/m`, `w += dt/2 T/I`.
//!
//! Spheres need no orientation; the torque-free rotation of a sphere is `I dw/dt = T`.
//!
//! The step loop (`crate::system`) calls [`half_kick`] and [`drift`] for the free particles and
//! [`prescribed`] for the wall particles; every floating-point operation of the update is
//! here, in the order the results depend on.

use crate::material::Material;
use crate::walls::MotionAt;
use nalgebra::Vector3;

type V3 = Vector3<f64>;

/// Half kick of velocity Verlet: `v += (dt/2) F/m`, `w += (dt/2) T/I`; `half = dt/2` [s],
/// `mass` [kg], `inertia` [kg m^2].
#[inline(always)]
pub(crate) fn half_kick(
    v: &mut V3,
    w: &mut V3,
    force: &V3,
    torque: &V3,
    mass: f64,
    inertia: f64,
    half: f64,
) {
    *v += *force * (half / mass);
    *w += *torque * (half / inertia);
}

/// Drift of velocity Verlet: `x += dt v` with the half-kicked velocity.
#[inline(always)]
pub(crate) fn drift(x: &mut V3, v: &V3, dt: f64) {
    *x += *v * dt;
}

/// Position, velocity and angular velocity of a wall particle that follows a motion (`at`,
/// evaluated at the new time) from its reference position `x0` (unwrapped); `shift` is its
/// periodic image offset, subtracted from the position (not from the velocity, which is
/// computed at the unwrapped position).
#[inline]
pub(crate) fn prescribed(at: &MotionAt, x0: V3, shift: V3) -> (V3, V3, V3) {
    let xu = at.position(x0);
    (xu - shift, at.velocity(xu), at.angular_velocity())
}

/// Rayleigh time `t_R = pi R / (0.1631 nu + 0.8766) sqrt(rho / G)` [s] of a sphere of radius
/// `r` (Thornton & Randall 1988; seed eq. 2.5).
pub fn rayleigh_time(m: &Material, r: f64) -> f64 {
    let alpha0 = 0.1631 * m.poisson_ratio + 0.8766;
    std::f64::consts::PI * r / alpha0 * (m.density / m.shear_modulus()).sqrt()
}

/// The seed's default fraction of the Rayleigh time used as time step (1/4).
pub const DEFAULT_RAYLEIGH_FRACTION: f64 = 0.25;
