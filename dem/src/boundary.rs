//! The simulation box: bounds and periodic axes. Gravity may point in any direction (a
//! periodic chute tilts it instead of the box), see [`crate::SystemBuilder::gravity`].

use crate::error::{Result, invalid};
use nalgebra::Vector3;

/// An axis-aligned box with per-axis periodicity.
///
/// Along a periodic axis a particle leaving one face re-enters through the opposite one and
/// pairs interact through the nearest image. Along a non-periodic axis the box is the domain:
/// a free particle outside it is an error ([`crate::DemError::LeftBox`]); confine particles
/// there with plane walls or wall particles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimBox {
    /// Lower corner [m].
    pub lo: Vector3<f64>,
    /// Upper corner [m].
    pub hi: Vector3<f64>,
    /// Periodicity of x, y, z.
    pub periodic: [bool; 3],
}

impl SimBox {
    /// A box from its corners and periodic axes.
    pub fn new(lo: [f64; 3], hi: [f64; 3], periodic: [bool; 3]) -> Self {
        Self {
            lo: Vector3::from(lo),
            hi: Vector3::from(hi),
            periodic,
        }
    }

    /// Edge lengths [m].
    pub fn lengths(&self) -> Vector3<f64> {
        self.hi - self.lo
    }

    /// Checks that the box is non-degenerate.
    pub fn validate(&self) -> Result<()> {
        for k in 0..3 {
            let l = self.hi[k] - self.lo[k];
            if !(l.is_finite() && l > 0.0) {
                return Err(invalid(
                    format!("box.hi[{k}] - box.lo[{k}]"),
                    l,
                    "finite, > 0 m",
                ));
            }
        }
        Ok(())
    }

    /// Maps `x` into the box along periodic axes; returns the wrapped position and the image
    /// shift (how many box lengths were subtracted per axis).
    #[inline]
    pub fn wrap(&self, x: Vector3<f64>) -> (Vector3<f64>, [i32; 3]) {
        let mut y = x;
        let mut img = [0i32; 3];
        for k in 0..3 {
            if self.periodic[k] {
                let l = self.hi[k] - self.lo[k];
                let s = ((x[k] - self.lo[k]) / l).floor();
                if s != 0.0 {
                    y[k] = x[k] - s * l;
                    // guard against round-off putting the point exactly on `hi`
                    if y[k] >= self.hi[k] {
                        y[k] -= l;
                        img[k] = s as i32 + 1;
                    } else {
                        img[k] = s as i32;
                    }
                }
            }
        }
        (y, img)
    }
}
