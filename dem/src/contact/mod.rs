//! Contact laws, composed of a normal, a tangential and a rolling sub-model.
//!
//! The geometry of a contact ([`ContactGeometry`]) is computed once per pair and passed as
//! an immutable value to each sub-model; per-contact memory lives in [`history`]. The normal
//! and rolling sub-models are traits ([`NormalForce`], [`RollingResistance`]) and the law is
//! generic over them, so the pair loop is compiled for the chosen models (static dispatch;
//! the library's models are the enums [`NormalModel`] and [`RollingModel`], the defaults of
//! [`ContactLaw`]). The tangential law is the seed's history spring with the Coulomb cap
//! chosen by [`CoulombCap`]. Incompatible combinations are rejected by
//! [`ContactLaw::validate`] at set-up, never in the loop.

pub mod geometry;
pub mod history;
pub mod normal;
pub mod rolling;
pub mod tangential;

pub use geometry::ContactGeometry;
pub use history::{PlasticMemory, TangentialHistory};
pub use normal::{NormalForce, NormalModel, NormalOut};
pub use rolling::{RollingModel, RollingResistance};
pub use tangential::CoulombCap;

use crate::error::{DemError, Result};
use crate::material::PairMaterial;
use nalgebra::Vector3;

/// A complete contact law: a normal sub-model `N`, the history-spring tangential law and a
/// rolling sub-model `R` (defaults: the library's enums).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ContactLaw<N = NormalModel, R = RollingModel> {
    /// Normal force model.
    pub normal: N,
    /// Viscous tangential damping while sticking (LIGGGHTS `tangential_damping on`); only
    /// with `hertz_restitution` and `linear` (the models that define a damping ratio).
    pub tangential_damping: bool,
    /// Rolling resistance (default none).
    pub rolling: R,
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
}

impl<N: NormalForce> ContactLaw<N> {
    /// A law with the normal sub-model `normal` (e.g. a user-defined one), no tangential
    /// damping, no rolling resistance, the normal force clamped at zero and the Coulomb limit
    /// on the total tangential force (the settings of the seed's `elastic` law).
    pub fn with_normal(normal: N) -> Self {
        Self {
            normal,
            tangential_damping: false,
            rolling: RollingModel::None,
            limit_force: true,
            coulomb_cap: CoulombCap::Total,
        }
    }
}

impl<N: NormalForce, R: RollingResistance> ContactLaw<N, R> {
    /// Rejects out-of-range parameters and incompatible combinations.
    pub fn validate(&self) -> Result<()> {
        self.normal.validate()?;
        if self.tangential_damping && !self.normal.damps_tangentially() {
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

/// The per-contact memory handed to the contact law: the tangential spring and, for a
/// normal model that keeps memory, its record.
#[derive(Debug)]
pub struct ContactHistory<'a> {
    /// Stored tangential spring force on i [N] (updated in place).
    pub spring: &'a mut Vector3<f64>,
    /// The normal model's memory (`Some` exactly when [`NormalForce::keeps_memory`]).
    pub plastic: Option<&'a mut PlasticMemory>,
}

/// Evaluates the full contact law on one contact, updating its history; `dt` is the time
/// increment of the tangential spring (0 at set-up).
///
/// This is the pair kernel; it is used for sphere-sphere and (with `arm_j = 0`) sphere-plane
/// contacts.
#[inline(always)]
pub fn evaluate<N: NormalForce, R: RollingResistance>(
    law: &ContactLaw<N, R>,
    pm: &PairMaterial,
    g: &ContactGeometry,
    history: ContactHistory<'_>,
    dt: f64,
) -> ContactForce {
    let nout = law.normal.force(pm, g, history.plastic);
    let mut fnorm = nout.force;
    if law.limit_force && fnorm < 0.0 {
        fnorm = 0.0;
    }
    let kt = law.normal.tangential_stiffness(pm, nout.contact_radius);
    let gamma_t = if law.tangential_damping {
        law.normal.tangential_damping(pm, g, &nout, kt)
    } else {
        0.0
    };
    let t = tangential::tangential_force(
        g,
        history.spring,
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
    if let Some(mr) = law.rolling.torque(g, pm.rolling_friction, fnorm) {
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
pub(crate) fn contact_elastic_energy<N: NormalForce, R>(
    law: &ContactLaw<N, R>,
    pm: &PairMaterial,
    r_eff: f64,
    alpha: f64,
    spring: &Vector3<f64>,
    plastic: Option<&PlasticMemory>,
) -> f64 {
    let en = law.normal.elastic_energy(pm, r_eff, alpha, plastic);
    let kt = law.normal.tangential_stiffness(pm, (r_eff * alpha).sqrt());
    let et = if kt > 0.0 {
        spring.norm_squared() / (2.0 * kt)
    } else {
        0.0
    };
    en + et
}
