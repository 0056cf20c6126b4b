//! Walls: prescribed motions of wall particles, and analytic plane walls.
//!
//! Wall particles (seed sec. 2.2.1.3) are spheres that interact with free particles through
//! the same contact law but never with each other, and follow a prescribed [`Motion`]
//! evaluated analytically from their reference position (no drift over long runs).

use crate::error::{Result, invalid};
use crate::material::MaterialId;
use nalgebra::{Rotation3, Unit, Vector3};

/// Index of a motion registered with [`crate::SystemBuilder::add_motion`].
pub type MotionId = u32;

/// A prescribed rigid motion.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum Motion {
    /// At rest.
    Fixed,
    /// Rotation about the axis through `origin` along unit `axis`, at `angular_speed` [rad/s]
    /// (right-handed): `x(t) = origin + R(axis, w t) (x_0 - origin)` (rotating drum).
    Rotation {
        /// A point on the axis [m].
        origin: Vector3<f64>,
        /// Unit axis direction.
        axis: Vector3<f64>,
        /// Angular speed w [rad/s].
        angular_speed: f64,
    },
    /// Sinusoidal translation `x(t) = x_0 + A sin(2 pi f t + phi) u` (vibrated ratchet).
    Sinusoidal {
        /// Unit direction u.
        direction: Vector3<f64>,
        /// Amplitude A [m].
        amplitude: f64,
        /// Frequency f [Hz].
        frequency: f64,
        /// Phase phi [rad].
        phase: f64,
    },
}

impl Motion {
    /// Checks the parameters.
    pub fn validate(&self, index: usize) -> Result<()> {
        match *self {
            Motion::Fixed => Ok(()),
            Motion::Rotation {
                origin,
                axis,
                angular_speed,
            } => {
                if !(origin.iter().all(|v| v.is_finite()) && angular_speed.is_finite()) {
                    return Err(invalid(
                        format!("motion[{index}]"),
                        "non-finite",
                        "finite origin and speed",
                    ));
                }
                if (axis.norm() - 1.0).abs() > 1e-9 {
                    return Err(invalid(
                        format!("motion[{index}].axis"),
                        axis.norm(),
                        "a unit vector (norm 1)",
                    ));
                }
                Ok(())
            }
            Motion::Sinusoidal {
                direction,
                amplitude,
                frequency,
                phase,
            } => {
                if (direction.norm() - 1.0).abs() > 1e-9 {
                    return Err(invalid(
                        format!("motion[{index}].direction"),
                        direction.norm(),
                        "a unit vector",
                    ));
                }
                if !(amplitude.is_finite()
                    && frequency.is_finite()
                    && frequency >= 0.0
                    && phase.is_finite())
                {
                    return Err(invalid(
                        format!("motion[{index}]"),
                        format!("A={amplitude}, f={frequency}"),
                        "finite amplitude, frequency >= 0 Hz",
                    ));
                }
                Ok(())
            }
        }
    }

    /// The motion at time `t` ([`MotionAt`]): its rotation or translation evaluated once, for
    /// the positions and velocities of many points at that time.
    #[inline]
    pub fn at(&self, t: f64) -> MotionAt {
        match *self {
            Motion::Fixed => MotionAt::Fixed,
            Motion::Rotation {
                origin,
                axis,
                angular_speed,
            } => {
                let axis_u = Unit::new_unchecked(axis);
                MotionAt::Rotation {
                    origin,
                    rotation: Rotation3::from_axis_angle(&axis_u, angular_speed * t),
                    inverse: Rotation3::from_axis_angle(&axis_u, -angular_speed * t),
                    omega: axis * angular_speed,
                }
            }
            Motion::Sinusoidal {
                direction,
                amplitude,
                frequency,
                phase,
            } => {
                let w = 2.0 * std::f64::consts::PI * frequency;
                MotionAt::Translation {
                    shift: direction * (amplitude * (w * t + phase).sin()),
                    velocity: direction * (amplitude * w * (w * t + phase).cos()),
                }
            }
        }
    }

    /// Position at time `t` of the point that was at `x0` at t = 0.
    #[inline]
    pub fn position(&self, x0: Vector3<f64>, t: f64) -> Vector3<f64> {
        self.at(t).position(x0)
    }

    /// Velocity at time `t` of the point at position `x` (which must be `position(x0, t)`).
    #[inline]
    pub fn velocity(&self, x: Vector3<f64>, t: f64) -> Vector3<f64> {
        self.at(t).velocity(x)
    }

    /// The reference position (at t = 0) of the point that is at `x` at time `t`: the
    /// inverse of [`Motion::position`].
    #[inline]
    pub fn reference_position(&self, x: Vector3<f64>, t: f64) -> Vector3<f64> {
        self.at(t).reference_position(x)
    }

    /// A direction fixed in the moving body (`v0` at t = 0) at time `t`.
    #[inline]
    pub fn rotate(&self, v0: Vector3<f64>, t: f64) -> Vector3<f64> {
        self.at(t).rotate(v0)
    }

    /// Angular velocity of the rigid motion [rad/s].
    #[inline]
    pub fn angular_velocity(&self) -> Vector3<f64> {
        match *self {
            Motion::Rotation {
                axis,
                angular_speed,
                ..
            } => axis * angular_speed,
            _ => Vector3::zeros(),
        }
    }
}

/// A [`Motion`] at one time: the rotation (and its inverse) or the translation of that
/// instant, evaluated once per step so that the many wall points moved with it cost no
/// trigonometry each.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MotionAt {
    /// At rest.
    Fixed,
    /// A rotation about the axis through `origin`.
    Rotation {
        /// A point on the axis [m].
        origin: Vector3<f64>,
        /// The rotation from t = 0.
        rotation: Rotation3<f64>,
        /// Its inverse.
        inverse: Rotation3<f64>,
        /// Angular velocity [rad/s].
        omega: Vector3<f64>,
    },
    /// A translation.
    Translation {
        /// Displacement from t = 0 [m].
        shift: Vector3<f64>,
        /// Velocity [m/s].
        velocity: Vector3<f64>,
    },
}

impl MotionAt {
    /// Position of the point that was at `x0` at t = 0.
    #[inline]
    pub fn position(&self, x0: Vector3<f64>) -> Vector3<f64> {
        match self {
            MotionAt::Fixed => x0,
            MotionAt::Rotation {
                origin, rotation, ..
            } => origin + rotation * (x0 - origin),
            MotionAt::Translation { shift, .. } => x0 + shift,
        }
    }

    /// Velocity of the point at position `x`.
    #[inline]
    pub fn velocity(&self, x: Vector3<f64>) -> Vector3<f64> {
        match self {
            MotionAt::Fixed => Vector3::zeros(),
            MotionAt::Rotation { origin, omega, .. } => omega.cross(&(x - origin)),
            MotionAt::Translation { velocity, .. } => *velocity,
        }
    }

    /// The reference position (at t = 0) of the point now at `x`.
    #[inline]
    pub fn reference_position(&self, x: Vector3<f64>) -> Vector3<f64> {
        match self {
            MotionAt::Fixed => x,
            MotionAt::Rotation {
                origin, inverse, ..
            } => origin + inverse * (x - origin),
            MotionAt::Translation { shift, .. } => x - shift,
        }
    }

    /// A direction fixed in the moving body (`v0` at t = 0).
    #[inline]
    pub fn rotate(&self, v0: Vector3<f64>) -> Vector3<f64> {
        match self {
            MotionAt::Rotation { rotation, .. } => rotation * v0,
            _ => v0,
        }
    }

    /// Angular velocity [rad/s].
    #[inline]
    pub fn angular_velocity(&self) -> Vector3<f64> {
        match self {
            MotionAt::Rotation { omega, .. } => *omega,
            _ => Vector3::zeros(),
        }
    }
}

/// An infinite plane wall. Particles on the side its normal points to are kept out.
///
/// Contact with a sphere uses the pair law with `R* = R`, `m* = m` and the mixed materials;
/// the plane may translate with a [`Motion::Fixed`] or [`Motion::Sinusoidal`] motion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    /// A point on the plane at t = 0 [m].
    pub point: Vector3<f64>,
    /// Unit normal pointing into the domain.
    pub normal: Vector3<f64>,
    /// Material of the wall.
    pub material: MaterialId,
    /// Prescribed motion: a translation ([`Motion::Sinusoidal`]), or a rotation about an
    /// axis along the plane's own normal ([`Motion::Rotation`]: a drum's end plate turning
    /// with the drum), under which the plane stays where it is and its surface moves at
    /// `omega x (c - origin)` at the contact point `c`.
    pub motion: Motion,
}

impl Plane {
    /// A fixed plane through `point` with unit `normal` (pointing into the domain).
    pub fn fixed(point: [f64; 3], normal: [f64; 3], material: MaterialId) -> Self {
        Self {
            point: Vector3::from(point),
            normal: Vector3::from(normal),
            material,
            motion: Motion::Fixed,
        }
    }

    /// Checks the parameters.
    pub fn validate(&self, index: usize, n_materials: usize) -> Result<()> {
        if (self.normal.norm() - 1.0).abs() > 1e-9 {
            return Err(invalid(
                format!("plane[{index}].normal"),
                self.normal.norm(),
                "a unit vector",
            ));
        }
        if self.material as usize >= n_materials {
            return Err(invalid(
                format!("plane[{index}].material"),
                self.material,
                "an existing material id",
            ));
        }
        self.motion.validate(index)?;
        if let Motion::Rotation { axis, .. } = self.motion {
            // `Motion::validate` has checked that the axis is a unit vector
            if axis.cross(&self.normal).norm() > 1e-9 {
                return Err(invalid(
                    format!("plane[{index}].motion"),
                    "a rotation about an axis across the normal",
                    "fixed, sinusoidal, or a rotation about the plane's own normal",
                ));
            }
        }
        Ok(())
    }

    /// Point on the plane at time t (for a rotation about the normal: the point itself).
    #[inline]
    pub(crate) fn point_at(&self, t: f64) -> Vector3<f64> {
        match self.motion {
            Motion::Rotation { .. } => self.point,
            _ => self.motion.position(self.point, t),
        }
    }
}
