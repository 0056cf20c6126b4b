//! The immutable geometry and kinematics of one contact, computed once per pair and read by
//! every sub-model.

use nalgebra::Vector3;

/// Geometry and relative motion of one contact.
///
/// Sign conventions: `normal` points from particle `j` to particle `i` (from the wall to the
/// particle for plane walls); the relative velocity is that of `i` with respect to `j` at the
/// contact point, so `normal_velocity < 0` while the particles approach.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactGeometry {
    /// Unit normal from j to i.
    pub normal: Vector3<f64>,
    /// Overlap alpha = R_i + R_j - |x_i - x_j| [m], > 0 in contact.
    pub overlap: f64,
    /// Effective radius R* [m].
    pub r_eff: f64,
    /// Effective mass m* [kg].
    pub m_eff: f64,
    /// Lever arm of i: distance from the centre of i to the contact point [m].
    pub arm_i: f64,
    /// Lever arm of j [m].
    pub arm_j: f64,
    /// Normal relative velocity v_n = (v_i - v_j) . n [m/s] (negative when approaching).
    pub normal_velocity: f64,
    /// Tangential relative velocity at the contact point [m/s].
    pub tangential_velocity: Vector3<f64>,
    /// Relative angular velocity omega_i - omega_j [rad/s].
    pub relative_spin: Vector3<f64>,
}

impl ContactGeometry {
    /// Builds the geometry from the centre separation `d = x_i - x_j` (periodic image applied),
    /// its length, the radii, masses, velocities and angular velocities of both bodies.
    ///
    /// The contact point lies half the overlap inside each sphere: arm = R - alpha/2.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub fn new(
        d: Vector3<f64>,
        dist: f64,
        r_i: f64,
        r_j: f64,
        m_eff: f64,
        v_i: Vector3<f64>,
        v_j: Vector3<f64>,
        w_i: Vector3<f64>,
        w_j: Vector3<f64>,
    ) -> Self {
        let overlap = r_i + r_j - dist;
        let inv = 1.0 / dist;
        let normal = d * inv;
        let arm_i = r_i - 0.5 * overlap;
        let arm_j = r_j - 0.5 * overlap;
        let dv = v_i - v_j;
        let vn = dv.dot(&normal);
        // velocity of the contact point on i minus that on j:
        // v_i + w_i x (-arm_i n) - (v_j + w_j x (arm_j n))
        let spin = w_i * arm_i + w_j * arm_j;
        let vc = dv - spin.cross(&normal);
        let vt = vc - normal * vn;
        Self {
            normal,
            overlap,
            r_eff: r_i * r_j / (r_i + r_j),
            m_eff,
            arm_i,
            arm_j,
            normal_velocity: vn,
            tangential_velocity: vt,
            relative_spin: w_i - w_j,
        }
    }

    /// Geometry of a sphere (centre height `h` above a plane with unit normal `n` pointing
    /// into the domain) against a rigid plane moving with velocity `v_wall`.
    #[inline(always)]
    pub fn sphere_plane(
        n: Vector3<f64>,
        h: f64,
        r: f64,
        m: f64,
        v: Vector3<f64>,
        w: Vector3<f64>,
        v_wall: Vector3<f64>,
    ) -> Self {
        let overlap = r - h;
        let arm_i = r - 0.5 * overlap;
        let dv = v - v_wall;
        let vn = dv.dot(&n);
        let vc = dv - (w * arm_i).cross(&n);
        let vt = vc - n * vn;
        Self {
            normal: n,
            overlap,
            r_eff: r,
            m_eff: m,
            arm_i,
            arm_j: 0.0,
            normal_velocity: vn,
            tangential_velocity: vt,
            relative_spin: w,
        }
    }
}
