//! Effects: the physical terms that extend the base model, and the trait users implement to
//! add their own.
//!
//! The flux is assembled from the contributions of all effects at each interior cell face:
//!
//! ```text
//! F = -D dc/dy + V c + F_x
//! D = D0 * prod_e Dfac_e(c, y)                                       diffusivity (m^2/s)
//! V = -w0 * [beta + sum_e s_e(c, y)] * prod_e Vfac_e(c, y) + sum_e v_e(c, y)   drift (m/s)
//! F_x = sum_e flux_e(c, dc/dy, y)                                    extra flux (m/s)
//! w0 = (D0/R1)(1 - dbar),   D0 = k_D R1^2 gbar
//! ```
//!
//! An effect overrides the hooks it needs (each has a neutral default): a diffusivity factor
//! ([`Effect::diffusivity_factor`]), an additive segregation strength ([`Effect::strength`],
//! added to `beta`), a segregation-velocity factor ([`Effect::velocity_factor`]), an upward
//! drift velocity ([`Effect::drift`]), a free-form flux term ([`Effect::flux`]), and the value
//! of `k_D` ([`Effect::k_d`]). Each hook has a derivative companion (`*_dc`, and
//! [`Effect::flux_dgrad`] for the gradient) used by the Newton Jacobian; its default is a
//! central finite difference, so a user effect may give values only, while the library
//! effects give exact derivatives.
//!
//! Dispatch: the solver calls [`Effect::apply`] once per effect per residual evaluation over
//! all faces (one virtual call per effect, never one per cell); its default body loops over
//! the faces calling the hooks, statically dispatched and inlined for the implementing type.

use crate::model::{ClosedFormRole, ParamSpec};

/// Name of the `asymmetric` effect's parameter `alpha = K_S R1 / D`.
pub const ALPHA: &str = "alpha";

/// Name of the `diffusion_scale` effect's parameter `k_D`.
pub const K_D: &str = "k_D";

/// Local state at one cell face, where the effects are evaluated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Site {
    /// Height of the face above the base (m).
    pub y: f64,
    /// Depth of the flowing layer `H` (m).
    pub height: f64,
    /// Local shear rate, interpolated from the profile (1/s).
    pub gamma_dot: f64,
    /// Depth-averaged shear rate `gbar` (1/s).
    pub gbar: f64,
    /// Local granular temperature (m^2/s^2); NaN when the profile has none.
    pub temperature: f64,
    /// `d(ln T)/dy` at the face (1/m), the difference of `ln T` between the neighbouring cell
    /// centres over their distance; 0 when the profile has no temperature.
    pub dlnt_dy: f64,
    /// Measured diffusivity at the face (m^2/s), interpolated from the profile's
    /// [`crate::FlowProfile::diffusivity`]; NaN when the profile has none.
    pub diffusivity: f64,
    /// Measured pressure at the face (Pa), interpolated from the profile's
    /// [`crate::FlowProfile::pressure`]; NaN when the profile has none.
    pub pressure: f64,
    /// Depth mean of the measured pressure at this time (Pa, the mean of the bin values,
    /// [`crate::FlowProfile::pressure_mean`]); NaN when the profile has none.
    pub pressure_mean: f64,
    /// Small-species diameter (m).
    pub d_small: f64,
    /// Large-species diameter (m).
    pub d_large: f64,
    /// `R1 = d_small / 2` (m).
    pub r1: f64,
    /// `dbar = d_small / d_large`.
    pub dbar: f64,
    /// `D0 = k_D R1^2 gbar` (m^2/s), with the model's `k_D`.
    pub d0: f64,
    /// `w0 = (D0 / R1)(1 - dbar)` (m/s): the segregation velocity per unit strength.
    pub w0: f64,
}

/// Per-face accumulators that [`Effect::apply`] updates (one entry per interior face).
///
/// Factors start at 1, additive terms at 0 (the strength at `beta`); derivatives are with
/// respect to the face value of `c` (and, for the flux, the face gradient `dc/dy`).
#[derive(Debug, Clone, Default)]
pub struct FaceTerms {
    /// Product of diffusivity factors.
    pub dfac: Vec<f64>,
    /// Its derivative with respect to `c`.
    pub dfac_dc: Vec<f64>,
    /// Segregation strength `beta + sum s_e`.
    pub strength: Vec<f64>,
    /// Its derivative with respect to `c`.
    pub strength_dc: Vec<f64>,
    /// Product of segregation-velocity factors.
    pub vfac: Vec<f64>,
    /// Its derivative with respect to `c`.
    pub vfac_dc: Vec<f64>,
    /// Sum of upward drift velocities (m/s).
    pub drift: Vec<f64>,
    /// Its derivative with respect to `c`.
    pub drift_dc: Vec<f64>,
    /// Sum of extra flux terms (m/s).
    pub flux: Vec<f64>,
    /// Its derivative with respect to `c`.
    pub flux_dc: Vec<f64>,
    /// Its derivative with respect to `dc/dy` (m^2/s).
    pub flux_dgrad: Vec<f64>,
}

impl FaceTerms {
    /// Accumulators for `n` faces.
    pub fn new(n: usize) -> FaceTerms {
        let mut t = FaceTerms {
            dfac: vec![0.0; n],
            dfac_dc: vec![0.0; n],
            strength: vec![0.0; n],
            strength_dc: vec![0.0; n],
            vfac: vec![0.0; n],
            vfac_dc: vec![0.0; n],
            drift: vec![0.0; n],
            drift_dc: vec![0.0; n],
            flux: vec![0.0; n],
            flux_dc: vec![0.0; n],
            flux_dgrad: vec![0.0; n],
        };
        t.reset(0.0);
        t
    }

    /// Number of faces.
    pub fn len(&self) -> usize {
        self.dfac.len()
    }

    /// Whether there are no faces.
    pub fn is_empty(&self) -> bool {
        self.dfac.is_empty()
    }

    /// Multiplies the diffusivity factor (and its `c`-derivative) at every face by
    /// `f(site)`, a factor that does not depend on `c`: the vectorised form of an effect's
    /// `diffusivity_factor` with a zero `diffusivity_factor_dc`.
    pub fn scale_diffusivity(&mut self, sites: &[Site], f: impl Fn(&Site) -> f64) {
        for ((d, dd), s) in self.dfac.iter_mut().zip(&mut self.dfac_dc).zip(sites) {
            let k = f(s);
            *d *= k;
            *dd *= k;
        }
    }

    /// Multiplies the velocity factor (and its `c`-derivative) at every face by `f(site)`,
    /// a factor that does not depend on `c` (see [`FaceTerms::scale_diffusivity`]).
    pub fn scale_velocity(&mut self, sites: &[Site], f: impl Fn(&Site) -> f64) {
        for ((v, vd), s) in self.vfac.iter_mut().zip(&mut self.vfac_dc).zip(sites) {
            let k = f(s);
            *v *= k;
            *vd *= k;
        }
    }

    /// Neutral values: factors 1, sums 0, strength `beta`.
    pub fn reset(&mut self, beta: f64) {
        self.dfac.fill(1.0);
        self.dfac_dc.fill(0.0);
        self.strength.fill(beta);
        self.strength_dc.fill(0.0);
        self.vfac.fill(1.0);
        self.vfac_dc.fill(0.0);
        self.drift.fill(0.0);
        self.drift_dc.fill(0.0);
        self.flux.fill(0.0);
        self.flux_dc.fill(0.0);
        self.flux_dgrad.fill(0.0);
    }
}

/// Central finite-difference derivative of `f` at `c` (the fallback for user effects).
pub fn fd_derivative(f: impl Fn(f64) -> f64, c: f64) -> f64 {
    let h = 1e-6 * c.abs().max(1.0);
    (f(c + h) - f(c - h)) / (2.0 * h)
}

/// A physical effect: a set of terms added to the base model, with named parameters.
///
/// `p` is always this effect's own parameter slice, in the order of [`Effect::params`].
/// Implement the hooks the effect needs; the others keep their neutral defaults. A runnable
/// example is `continuum/examples/custom_effect.rs`.
pub trait Effect: Send + Sync + std::fmt::Debug {
    /// The effect's name (unique within a model).
    fn name(&self) -> &str;

    /// One-line physical explanation, used by the diagnosis.
    fn explanation(&self) -> &str;

    /// Free parameters, with bounds and units.
    fn params(&self) -> Vec<ParamSpec> {
        Vec::new()
    }

    /// Whether the effect needs a granular-temperature profile.
    fn needs_temperature(&self) -> bool {
        false
    }

    /// Whether the effect needs a measured diffusivity profile
    /// ([`crate::FlowProfile::diffusivity`], the dataset column `D_msd`).
    fn needs_diffusivity(&self) -> bool {
        false
    }

    /// Whether the effect needs a measured pressure profile
    /// ([`crate::FlowProfile::pressure`], the dataset column `p`).
    fn needs_pressure(&self) -> bool {
        false
    }

    /// Whether every term of the effect is independent of `c` (then the whole flux may be
    /// linear and the solver takes one Newton iteration per stage). Default: `false` (safe).
    fn is_linear(&self) -> bool {
        false
    }

    /// The value of `k_D` this effect imposes (dimensionless), if any.
    fn k_d(&self, _p: &[f64]) -> Option<f64> {
        None
    }

    /// How the effect enters the source's closed forms of `t_S`, `f_crit`, `L_crit`
    /// (eqs. 4.8, 4.9). Default: [`ClosedFormRole::Outside`] (the closed forms are then not
    /// reported beside the model's own prediction).
    fn closed_form(&self, _p: &[f64]) -> ClosedFormRole {
        ClosedFormRole::Outside
    }

    /// Factor multiplying the diffusivity `D` (dimensionless).
    fn diffusivity_factor(&self, _p: &[f64], _s: &Site, _c: f64) -> f64 {
        1.0
    }

    /// `d/dc` of [`Effect::diffusivity_factor`].
    fn diffusivity_factor_dc(&self, p: &[f64], s: &Site, c: f64) -> f64 {
        fd_derivative(|c| self.diffusivity_factor(p, s, c), c)
    }

    /// Term added to the segregation strength `beta` (dimensionless).
    fn strength(&self, _p: &[f64], _s: &Site, _c: f64) -> f64 {
        0.0
    }

    /// `d/dc` of [`Effect::strength`].
    fn strength_dc(&self, p: &[f64], s: &Site, c: f64) -> f64 {
        fd_derivative(|c| self.strength(p, s, c), c)
    }

    /// Factor multiplying the segregation velocity `w` (dimensionless).
    fn velocity_factor(&self, _p: &[f64], _s: &Site, _c: f64) -> f64 {
        1.0
    }

    /// `d/dc` of [`Effect::velocity_factor`].
    fn velocity_factor_dc(&self, p: &[f64], s: &Site, c: f64) -> f64 {
        fd_derivative(|c| self.velocity_factor(p, s, c), c)
    }

    /// Upward drift velocity `v` (m/s): adds `v c` to the flux (discretised with the
    /// segregation term, exponentially fitted).
    fn drift(&self, _p: &[f64], _s: &Site, _c: f64) -> f64 {
        0.0
    }

    /// `d/dc` of [`Effect::drift`].
    fn drift_dc(&self, p: &[f64], s: &Site, c: f64) -> f64 {
        fd_derivative(|c| self.drift(p, s, c), c)
    }

    /// A free-form flux term `F_x(c, dc/dy)` (m/s, positive upward), discretised centrally.
    fn flux(&self, _p: &[f64], _s: &Site, _c: f64, _dcdy: f64) -> f64 {
        0.0
    }

    /// `d/dc` of [`Effect::flux`].
    fn flux_dc(&self, p: &[f64], s: &Site, c: f64, dcdy: f64) -> f64 {
        fd_derivative(|c| self.flux(p, s, c, dcdy), c)
    }

    /// `d/d(dc/dy)` of [`Effect::flux`] (m^2/s).
    fn flux_dgrad(&self, p: &[f64], s: &Site, c: f64, dcdy: f64) -> f64 {
        fd_derivative(|g| self.flux(p, s, c, g), dcdy)
    }

    /// Adds this effect's terms at every face to `acc`: `c[j]` and `dcdy[j]` are the face
    /// value and gradient at `sites[j]`. The default calls the hooks face by face; override it
    /// only for a faster vectorised form.
    fn apply(&self, p: &[f64], sites: &[Site], c: &[f64], dcdy: &[f64], acc: &mut FaceTerms) {
        for (j, s) in sites.iter().enumerate() {
            let cj = c[j];
            let gj = dcdy[j];
            let f = self.diffusivity_factor(p, s, cj);
            let fd = self.diffusivity_factor_dc(p, s, cj);
            acc.dfac_dc[j] = acc.dfac_dc[j] * f + acc.dfac[j] * fd;
            acc.dfac[j] *= f;
            acc.strength[j] += self.strength(p, s, cj);
            acc.strength_dc[j] += self.strength_dc(p, s, cj);
            let v = self.velocity_factor(p, s, cj);
            let vd = self.velocity_factor_dc(p, s, cj);
            acc.vfac_dc[j] = acc.vfac_dc[j] * v + acc.vfac[j] * vd;
            acc.vfac[j] *= v;
            acc.drift[j] += self.drift(p, s, cj);
            acc.drift_dc[j] += self.drift_dc(p, s, cj);
            acc.flux[j] += self.flux(p, s, cj, gj);
            acc.flux_dc[j] += self.flux_dc(p, s, cj, gj);
            acc.flux_dgrad[j] += self.flux_dgrad(p, s, cj, gj);
        }
    }

    /// [`Effect::apply`] at the time `t` (s since the start of the solve; 0 in the steady and
    /// chute solvers). The solver calls this one; the default ignores `t` and calls
    /// [`Effect::apply`]. A time-dependent effect overrides it (and keeps
    /// [`Effect::is_linear`] `false`, so that no coefficient is frozen over time).
    fn apply_at(
        &self,
        p: &[f64],
        _t: f64,
        sites: &[Site],
        c: &[f64],
        dcdy: &[f64],
        acc: &mut FaceTerms,
    ) {
        self.apply(p, sites, c, dcdy, acc);
    }
}

mod library;
pub use library::{
    Asymmetric, DiffusionScale, FanSchlick, KineticDiffusion, LocalShearDiffusion,
    LocalShearSegregation, MeasuredDiffusion, MeasuredPressure, MixtureDiffusion, PressureScaling,
    Saturation, ThermalDiffusion,
};

#[cfg(test)]
pub(crate) mod tests;
