//! Per-contact memory: the tangential spring force and the plastic loading memory.
//!
//! History is created (zero) on first contact, reset on separation, carried onto the current
//! tangent plane every step and carried across neighbour-list rebuilds by merging the old and
//! new sorted pair lists (see `detection::verlet`).

use nalgebra::Vector3;

/// Memory of the elasto-plastic normal model (seed eqs. 2.12-2.14) for one contact.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PlasticMemory {
    /// Largest overlap reached so far, alpha_max [m].
    pub alpha_max: f64,
    /// Largest normal force reached so far, F_max [N].
    pub f_max: f64,
    /// Residual (plastic) overlap alpha_p [m] of the unloading curve; valid once yielded.
    pub alpha_p: f64,
    /// Unloading stiffness `4/3 E* sqrt(R_p)` [N/m^1.5]; 0 while the contact is elastic.
    pub k_p: f64,
}

impl PlasticMemory {
    /// Whether the contact has yielded.
    pub fn yielded(&self) -> bool {
        self.k_p > 0.0
    }
}

/// The tangential history of a contact: the stored tangential spring force on `i` [N]
/// (zero means no contact).
pub type TangentialHistory = Vector3<f64>;
