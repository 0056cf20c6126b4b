//! Contact laws, composed of a normal, a tangential and a rolling sub-model.
//!
//! The geometry of a contact ([`ContactGeometry`]) is computed once per pair and passed by
//! value to each sub-model; per-contact memory lives in [`history`]. Model selection is an
//! enum (static dispatch in the pair loop); incompatible combinations are rejected by
//! [`ContactLaw::validate`] at set-up, never in the loop.

pub mod geometry;
pub mod history;
pub mod normal;
pub mod rolling;
pub mod tangential;

pub use geometry::ContactGeometry;
pub use history::{PlasticMemory, TangentialHistory};
pub use normal::NormalModel;
pub use rolling::RollingModel;
pub use tangential::CoulombCap;

use crate::error::{DemError, Result, invalid};
use crate::material::PairMaterial;
use nalgebra::Vector3;

/// A complete contact law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactLaw {
    /// Normal force model.
    pub normal: NormalModel,
    /// Viscous tangential damping while sticking (LIGGGHTS `tangential_damping on`); only
    /// with `hertz_restitution` and `linear` (the models that define a damping ratio).
    pub tangential_damping: bool,
    /// Rolling resistance (default none).
    pub rolling: RollingModel,
    /// Clamp the normal force at zero (no tension at the end of a damped contact;
    /// LIGGGHTS `limitForce`). Default off for `hertz_restitution` and `linear` (as in
    /// LIGGGHTS, whose target restitution includes the small tensile force), on for the
    /// seed's `elastic` model.
    pub limit_force: bool,
    /// What the Coulomb limit caps (default: the total tangential force).
    pub coulomb_cap: CoulombCap,
}

impl ContactLaw {
    /// The seed's `elastic` model with history friction, no tangential damping.
    pub fn elastic() -> Self {
        Self {
            normal: NormalModel::Elastic,
            tangential_damping: false,
            rolling: RollingModel::None,
            limit_force: true,
            coulomb_cap: CoulombCap::Total,
        }
    }

    /// The seed's `plastic` model with history friction.
    pub fn plastic() -> Self {
        Self {
            normal: NormalModel::Plastic,
            tangential_damping: false,
            rolling: RollingModel::None,
            limit_force: true,
            coulomb_cap: CoulombCap::Total,
        }
    }

    /// LIGGGHTS' `model hertz tangential history` with its defaults (tangential damping on,
    /// limitForce off), except that the Coulomb limit caps the total tangential force; set
    /// `coulomb_cap = CoulombCap::Spring` for LIGGGHTS' exact tangential law.
    pub fn hertz_restitution() -> Self {
        Self {
            normal: NormalModel::HertzRestitution,
            tangential_damping: true,
            rolling: RollingModel::None,
            limit_force: false,
            coulomb_cap: CoulombCap::Total,
        }
    }

    /// Linear spring-dashpot with stiffness `k` [N/m] and `k_t = 2/7 k`.
    pub fn linear(stiffness: f64) -> Self {
        Self {
            normal: NormalModel::Linear {
                stiffness,
                tangential_ratio: 2.0 / 7.0,
            },
            tangential_damping: false,
            rolling: RollingModel::None,
            limit_force: false,
            coulomb_cap: CoulombCap::Total,
        }
    }

    /// Rejects out-of-range parameters and incompatible combinations.
    pub fn validate(&self) -> Result<()> {
        if let NormalModel::Linear {
            stiffness,
            tangential_ratio,
        } = self.normal
        {
            if !(stiffness.is_finite() && stiffness > 0.0) {
                return Err(invalid(
                    "contact.normal.stiffness",
                    stiffness,
                    "finite, > 0 N/m",
                ));
            }
            if !(tangential_ratio.is_finite() && tangential_ratio > 0.0) {
                return Err(invalid(
                    "contact.normal.tangential_ratio",
                    tangential_ratio,
                    "finite, > 0",
                ));
            }
        }
        if self.tangential_damping
            && matches!(self.normal, NormalModel::Elastic | NormalModel::Plastic)
        {
            return Err(DemError::IncompatibleModel(format!(
                "tangential damping needs a restitution-based normal model (hertz_restitution or linear), not `{}`",
                self.normal.name()
            )));
        }
        Ok(())
    }
}

impl Default for ContactLaw {
    /// The seed's `elastic` law.
    fn default() -> Self {
        Self::elastic()
    }
}

/// Force and torques of one contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactForce {
    /// Force on i [N] (the force on j is its negative).
    pub force: Vector3<f64>,
    /// Torque on i [N m].
    pub torque_i: Vector3<f64>,
    /// Torque on j [N m].
    pub torque_j: Vector3<f64>,
}

/// Evaluates the full contact law on one contact, updating its history.
///
/// This is the pair kernel; it is used for sphere-sphere and (with `arm_j = 0`) sphere-plane
/// contacts.
#[inline(always)]
pub fn evaluate(
    law: &ContactLaw,
    pm: &PairMaterial,
    g: &ContactGeometry,
    spring: &mut Vector3<f64>,
    plastic: Option<&mut PlasticMemory>,
    dt: f64,
) -> ContactForce {
    let nout = normal::normal_force(&law.normal, pm, g, plastic);
    let mut fnorm = nout.force;
    if law.limit_force && fnorm < 0.0 {
        fnorm = 0.0;
    }
    let (kt, gamma_t) = match law.normal {
        NormalModel::Linear {
            stiffness,
            tangential_ratio,
        } => {
            let kt = tangential_ratio * stiffness;
            let gt = if law.tangential_damping {
                -2.0 * pm.beta * (g.m_eff * kt).sqrt()
            } else {
                0.0
            };
            (kt, gt)
        }
        _ => {
            let kt = 8.0 * pm.g_star * nout.contact_radius;
            // gamma_t = -2 sqrt(5/6) beta sqrt(S_t m*) = gamma_n sqrt(S_t/S_n) for Hertz
            let gt = if law.tangential_damping {
                nout.gamma * pm.tangential_damping_ratio
            } else {
                0.0
            };
            (kt, gt)
        }
    };
    let t = tangential::tangential_force(
        g,
        spring,
        kt,
        gamma_t,
        pm.friction * fnorm.abs(),
        dt,
        law.coulomb_cap,
    );
    let ft = t.force;
    let nxf = g.normal.cross(&ft);
    let mut torque_i = nxf * (-g.arm_i);
    let mut torque_j = nxf * (-g.arm_j);
    if law.rolling != RollingModel::None {
        let mr = rolling::rolling_torque(g, pm.rolling_friction, fnorm);
        torque_i += mr;
        torque_j -= mr;
    }
    ContactForce {
        force: g.normal * fnorm + ft,
        torque_i,
        torque_j,
    }
}

/// Elastic energy stored in one contact (normal spring plus tangential spring
/// `|F_t|^2 / (2 k_t)`) [J].
pub(crate) fn contact_elastic_energy(
    law: &ContactLaw,
    pm: &PairMaterial,
    r_eff: f64,
    alpha: f64,
    spring: &Vector3<f64>,
    plastic: Option<&PlasticMemory>,
) -> f64 {
    let en = normal::normal_elastic_energy(&law.normal, pm, r_eff, alpha, plastic);
    let kt = match law.normal {
        NormalModel::Linear {
            stiffness,
            tangential_ratio,
        } => tangential_ratio * stiffness,
        _ => 8.0 * pm.g_star * (r_eff * alpha).sqrt(),
    };
    let et = if kt > 0.0 {
        spring.norm_squared() / (2.0 * kt)
    } else {
        0.0
    };
    en + et
}
