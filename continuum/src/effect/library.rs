//! The library's effects: each a unit type that implements [`Effect`] with exact derivatives.
//! The physics, the parameters and the literature of each are in docs/models.md.

use super::*;

/// `fan_schlick`: the local-shear form of Fan et al. (2014) and Schlick et al. (2015),
/// `w = S gamma_f (1 - c)`, `D = C_D gamma_f d_mix^2`, with the shear rate floored at low
/// shear, `gamma_f = max(gamma_dot(y), f gbar)` (`f` = `floor`, dimensionless, in [0, 1]).
/// In this crate's normalisation: velocity factor `(1 - c) gamma_f / gbar`, diffusivity factor
/// `(d_mix / d_small)^2 gamma_f / gbar`, `d_mix = c d_small + (1 - c) d_large`; the
/// literature's constants follow from the fitted `beta` and `k_D`:
/// `S = k_D R1 (1 - dbar) beta` (m), `C_S = S / (d_small ln(d_large / d_small))`,
/// `C_D = k_D / 4`.
#[derive(Debug, Clone, Copy, Default)]
pub struct FanSchlick;

impl FanSchlick {
    fn shear(p: &[f64], s: &Site) -> f64 {
        s.gamma_dot.max(p[0] * s.gbar) / s.gbar
    }
}

impl Effect for FanSchlick {
    fn name(&self) -> &str {
        "fan_schlick"
    }
    fn explanation(&self) -> &str {
        "the local-shear form of Fan et al. 2014 and Schlick et al. 2015: w = S gamma_dot (1 - c), \
         D = C_D gamma_dot d_mix^2, with the shear rate floored at low shear"
    }
    fn params(&self) -> Vec<ParamSpec> {
        vec![ParamSpec::new(
            "floor",
            0.1,
            0.0,
            1.0,
            false,
            "floor of the local shear rate, as a fraction of gbar (dimensionless)",
        )]
    }
    fn diffusivity_factor(&self, p: &[f64], s: &Site, c: f64) -> f64 {
        let r = (c * s.d_small + (1.0 - c) * s.d_large) / s.d_small;
        r * r * Self::shear(p, s)
    }
    fn diffusivity_factor_dc(&self, p: &[f64], s: &Site, c: f64) -> f64 {
        let r = (c * s.d_small + (1.0 - c) * s.d_large) / s.d_small;
        2.0 * r * (s.d_small - s.d_large) / s.d_small * Self::shear(p, s)
    }
    fn velocity_factor(&self, p: &[f64], s: &Site, c: f64) -> f64 {
        (1.0 - c) * Self::shear(p, s)
    }
    fn velocity_factor_dc(&self, p: &[f64], s: &Site, _c: f64) -> f64 {
        -Self::shear(p, s)
    }
}

/// `pressure_scaling`: the pressure dependence of the segregation velocity found by Trewhela,
/// Ancey & Gray (2021), `w ~ gamma_dot dbar_m / (C + p / (rho g dbar_m))`: segregation is
/// faster where the pressure is low. With the overburden of a uniform layer,
/// `p = phi rho g cos(theta) (H - y)`, this is the velocity factor
/// `G_p = (lambda + H / (2 d_m)) / (lambda + (H - y) / d_m)` (1 at mid-depth),
/// `d_m = (d_small + d_large) / 2`, `lambda = C / (phi cos theta)` free (dimensionless,
/// log scale, [1e-2, 1e2]; large `lambda` is no pressure dependence).
#[derive(Debug, Clone, Copy, Default)]
pub struct PressureScaling;

impl PressureScaling {
    fn factor(p: &[f64], s: &Site) -> f64 {
        let dm = 0.5 * (s.d_small + s.d_large);
        let l = p[0];
        (l + 0.5 * s.height / dm) / (l + (s.height - s.y).max(0.0) / dm)
    }
}

impl Effect for PressureScaling {
    fn name(&self) -> &str {
        "pressure_scaling"
    }
    fn explanation(&self) -> &str {
        "the segregation velocity falls with the pressure, w ~ gamma_dot d / (C + p / (rho g d)) \
         (Trewhela, Ancey & Gray 2021): faster segregation near the free surface"
    }
    fn params(&self) -> Vec<ParamSpec> {
        vec![ParamSpec::new(
            "lambda",
            1.0,
            1e-2,
            1e2,
            true,
            "pressure regularisation C / (phi cos theta) in mean diameters (dimensionless)",
        )]
    }
    fn is_linear(&self) -> bool {
        true
    }
    fn velocity_factor(&self, p: &[f64], s: &Site, _c: f64) -> f64 {
        Self::factor(p, s)
    }
    fn velocity_factor_dc(&self, _p: &[f64], _s: &Site, _c: f64) -> f64 {
        0.0
    }
}

/// `asymmetric`: strength `beta + alpha (1 - c)`, the `K_S` term of eq. 4.4 of the source
/// (Hajra et al.): the segregation velocity depends on composition.
#[derive(Debug, Clone, Copy, Default)]
pub struct Asymmetric;

impl Effect for Asymmetric {
    fn name(&self) -> &str {
        "asymmetric"
    }
    fn explanation(&self) -> &str {
        "the segregation velocity depends on composition: w carries beta + alpha (1 - c), so small \
         particles segregate faster where they are rare (K_S term of eq. 4.4)"
    }
    fn params(&self) -> Vec<ParamSpec> {
        vec![ParamSpec::new(
            ALPHA,
            1.0,
            -1.0e4,
            1.0e4,
            false,
            "asymmetric segregation strength alpha = K_S R1 / D (dimensionless; w = (D0/R1)(1-dbar)[beta + alpha (1-c)])",
        )]
    }
    fn closed_form(&self, p: &[f64]) -> ClosedFormRole {
        ClosedFormRole::Alpha(p[0])
    }
    fn strength(&self, p: &[f64], _s: &Site, c: f64) -> f64 {
        p[0] * (1.0 - c)
    }
    fn strength_dc(&self, p: &[f64], _s: &Site, _c: f64) -> f64 {
        -p[0]
    }
    fn apply(&self, p: &[f64], _sites: &[Site], c: &[f64], _g: &[f64], acc: &mut FaceTerms) {
        let a = p[0];
        for ((s, sd), &cj) in acc.strength.iter_mut().zip(&mut acc.strength_dc).zip(c) {
            *s += a * (1.0 - cj);
            *sd -= a;
        }
    }
}

/// `saturation`: `S(c) = 1 - c` multiplies the segregation velocity, so the segregation flux
/// `w c` vanishes where only small particles are (Gray & Thornton 2005).
#[derive(Debug, Clone, Copy, Default)]
pub struct Saturation;

impl Effect for Saturation {
    fn name(&self) -> &str {
        "saturation"
    }
    fn explanation(&self) -> &str {
        "the segregation flux vanishes where only small particles are: w carries (1 - c), so c \
         saturates at 1 at the base (Gray & Thornton 2005)"
    }
    fn velocity_factor(&self, _p: &[f64], _s: &Site, c: f64) -> f64 {
        1.0 - c
    }
    fn velocity_factor_dc(&self, _p: &[f64], _s: &Site, _c: f64) -> f64 {
        -1.0
    }
    fn apply(&self, _p: &[f64], _sites: &[Site], c: &[f64], _g: &[f64], acc: &mut FaceTerms) {
        for ((v, vd), &cj) in acc.vfac.iter_mut().zip(&mut acc.vfac_dc).zip(c) {
            *vd = *vd * (1.0 - cj) - *v;
            *v *= 1.0 - cj;
        }
    }
}

/// `local_shear_diffusion`: `D = k_D R1^2 gamma_dot(y)`, the local instead of the
/// depth-averaged shear rate (Savage 1993 scaling applied locally).
#[derive(Debug, Clone, Copy, Default)]
pub struct LocalShearDiffusion;

impl Effect for LocalShearDiffusion {
    fn name(&self) -> &str {
        "local_shear_diffusion"
    }
    fn explanation(&self) -> &str {
        "diffusion follows the local shear rate, D = k_D R1^2 gamma_dot(y): mixing is weaker where \
         the flow shears less (near the free surface)"
    }
    fn is_linear(&self) -> bool {
        true
    }
    fn diffusivity_factor(&self, _p: &[f64], s: &Site, _c: f64) -> f64 {
        s.gamma_dot / s.gbar
    }
    fn diffusivity_factor_dc(&self, _p: &[f64], _s: &Site, _c: f64) -> f64 {
        0.0
    }
    fn apply(&self, _p: &[f64], sites: &[Site], _c: &[f64], _g: &[f64], acc: &mut FaceTerms) {
        acc.scale_diffusivity(sites, |s| s.gamma_dot / s.gbar);
    }
}

/// `local_shear_segregation`: `G(y) = gamma_dot(y) / gbar` multiplies the segregation velocity
/// (Fan et al. 2014: the segregation velocity scales with the local shear rate).
#[derive(Debug, Clone, Copy, Default)]
pub struct LocalShearSegregation;

impl Effect for LocalShearSegregation {
    fn name(&self) -> &str {
        "local_shear_segregation"
    }
    fn explanation(&self) -> &str {
        "the segregation velocity scales with the local shear rate, G = gamma_dot(y)/gbar (Fan et \
         al. 2014): slower segregation where the flow shears less"
    }
    fn is_linear(&self) -> bool {
        true
    }
    fn velocity_factor(&self, _p: &[f64], s: &Site, _c: f64) -> f64 {
        s.gamma_dot / s.gbar
    }
    fn velocity_factor_dc(&self, _p: &[f64], _s: &Site, _c: f64) -> f64 {
        0.0
    }
    fn apply(&self, _p: &[f64], sites: &[Site], _c: &[f64], _g: &[f64], acc: &mut FaceTerms) {
        acc.scale_velocity(sites, |s| s.gamma_dot / s.gbar);
    }
}

/// `mixture_diffusion`: `D` multiplied by `(d_mix / d_small)^2` with
/// `d_mix = c d_small + (1 - c) d_large` (diffusivity scales with the local mean size squared).
#[derive(Debug, Clone, Copy, Default)]
pub struct MixtureDiffusion;

impl Effect for MixtureDiffusion {
    fn name(&self) -> &str {
        "mixture_diffusion"
    }
    fn explanation(&self) -> &str {
        "the diffusivity scales with the local mean particle size, D ~ d_mix^2: mixing is stronger \
         where large particles dominate"
    }
    fn diffusivity_factor(&self, _p: &[f64], s: &Site, c: f64) -> f64 {
        let r = (c * s.d_small + (1.0 - c) * s.d_large) / s.d_small;
        r * r
    }
    fn diffusivity_factor_dc(&self, _p: &[f64], s: &Site, c: f64) -> f64 {
        let r = (c * s.d_small + (1.0 - c) * s.d_large) / s.d_small;
        2.0 * r * (s.d_small - s.d_large) / s.d_small
    }
    fn apply(&self, _p: &[f64], sites: &[Site], c: &[f64], _g: &[f64], acc: &mut FaceTerms) {
        for (((d, dd), s), &cj) in acc.dfac.iter_mut().zip(&mut acc.dfac_dc).zip(sites).zip(c) {
            let r = (cj * s.d_small + (1.0 - cj) * s.d_large) / s.d_small;
            let f = r * r;
            let fd = 2.0 * r * (s.d_small - s.d_large) / s.d_small;
            *dd = *dd * f + *d * fd;
            *d *= f;
        }
    }
}

/// `diffusion_scale`: `k_D` free; it scales `D0` wherever `D0` appears (in `D`, `w` and `F_T`).
#[derive(Debug, Clone, Copy, Default)]
pub struct DiffusionScale;

impl Effect for DiffusionScale {
    fn name(&self) -> &str {
        "diffusion_scale"
    }
    fn explanation(&self) -> &str {
        "diffusion (and with it the segregation velocity scale D0/R1) is stronger or weaker than \
         Savage's k_D = 0.01: k_D is free"
    }
    fn params(&self) -> Vec<ParamSpec> {
        vec![ParamSpec::new(
            K_D,
            crate::model::DEFAULT_K_D,
            1.0e-5,
            10.0,
            true,
            "diffusion coefficient k_D in D0 = k_D R1^2 gbar (dimensionless; Savage: 0.01)",
        )]
    }
    fn is_linear(&self) -> bool {
        true
    }
    fn k_d(&self, p: &[f64]) -> Option<f64> {
        Some(p[0])
    }
    fn closed_form(&self, _p: &[f64]) -> ClosedFormRole {
        ClosedFormRole::ThroughKd
    }
    fn apply(&self, _p: &[f64], _s: &[Site], _c: &[f64], _g: &[f64], _acc: &mut FaceTerms) {}
}

/// `thermal_diffusion`: `F_T = D0 tau c (1 - c) d(ln T)/dy`: small particles drift towards
/// higher granular temperature (needs a temperature profile).
#[derive(Debug, Clone, Copy, Default)]
pub struct ThermalDiffusion;

impl Effect for ThermalDiffusion {
    fn name(&self) -> &str {
        "thermal_diffusion"
    }
    fn explanation(&self) -> &str {
        "small particles drift up the granular-temperature gradient, F_T = D0 tau c (1 - c) dlnT/dy \
         (thermal diffusion of kinetic theory)"
    }
    fn params(&self) -> Vec<ParamSpec> {
        vec![ParamSpec::new(
            "tau",
            1.0,
            -1.0e3,
            1.0e3,
            false,
            "thermal-diffusion ratio tau (dimensionless; F_T = D0 tau c (1-c) dlnT/dy)",
        )]
    }
    fn needs_temperature(&self) -> bool {
        true
    }
    fn drift(&self, p: &[f64], s: &Site, c: f64) -> f64 {
        s.d0 * p[0] * (1.0 - c) * s.dlnt_dy
    }
    fn drift_dc(&self, p: &[f64], s: &Site, _c: f64) -> f64 {
        -s.d0 * p[0] * s.dlnt_dy
    }
    fn apply(&self, p: &[f64], sites: &[Site], c: &[f64], _g: &[f64], acc: &mut FaceTerms) {
        for (((v, vd), s), &cj) in acc
            .drift
            .iter_mut()
            .zip(&mut acc.drift_dc)
            .zip(sites)
            .zip(c)
        {
            let k = s.d0 * p[0] * s.dlnt_dy;
            *v += k * (1.0 - cj);
            *vd -= k;
        }
    }
}

/// Name of the `measured_diffusion` effect's parameter `k_M`.
pub const K_M: &str = "k_M";

/// `measured_diffusion`: the diffusivity is the particles' own, `D = k_M D_msd(y, t)`, with
/// `D_msd` the measured mean-square-displacement diffusivity normal to the base
/// ([`Site::diffusivity`], interpolated in `y` and, with a measured flow history, in `t`).
/// As a factor of the base diffusivity: `k_M D_msd / D0`, so the effect replaces the shape
/// and the scale of `D` (not the segregation velocity scale `w0 = (D0/R1)(1 - dbar)`).
/// `k_M` free (dimensionless, log scale, [1e-2, 1e2]); 1: the model diffuses exactly as the
/// particles do.
#[derive(Debug, Clone, Copy, Default)]
pub struct MeasuredDiffusion;

impl Effect for MeasuredDiffusion {
    fn name(&self) -> &str {
        "measured_diffusion"
    }
    fn explanation(&self) -> &str {
        "the diffusivity is the measured one of the particles, D = k_M D_msd(y, t) (mean-square \
         displacements, as Fan et al. 2014 measure it): its depth shape and time course as in \
         the DEM"
    }
    fn params(&self) -> Vec<ParamSpec> {
        vec![ParamSpec::new(
            K_M,
            1.0,
            1e-2,
            1e2,
            true,
            "scale of the measured diffusivity, D = k_M D_msd (dimensionless; 1: as measured)",
        )]
    }
    fn needs_diffusivity(&self) -> bool {
        true
    }
    fn is_linear(&self) -> bool {
        true
    }
    fn diffusivity_factor(&self, p: &[f64], s: &Site, _c: f64) -> f64 {
        p[0] * s.diffusivity / s.d0
    }
    fn diffusivity_factor_dc(&self, _p: &[f64], _s: &Site, _c: f64) -> f64 {
        0.0
    }
    fn apply(&self, p: &[f64], sites: &[Site], _c: &[f64], _g: &[f64], acc: &mut FaceTerms) {
        acc.scale_diffusivity(sites, |s| p[0] * s.diffusivity / s.d0);
    }
}

/// Name of the `measured_pressure` effect's parameter `p_0`.
pub const P_0: &str = "p_0";

/// `measured_pressure`: the segregation velocity of Trewhela, Ancey & Gray (2021),
/// `w ~ gamma_dot d / (C + p / (rho g d))`, with the measured pressure `p(y, t)`
/// ([`Site::pressure`], interpolated in `y` and, with a measured flow history, in `t`) and
/// written without density or gravity: the velocity factor
/// `G = (p_0 + p_ref) / (p_0 + p(y, t))`, `p_ref` the depth mean of the measured pressure at
/// that time ([`Site::pressure_mean`]), so `G = 1` where the pressure is its depth mean and
/// `beta` keeps its meaning as the segregation velocity there. `p_0 = C rho g d` free (Pa,
/// log scale, [1e-2, 1e6]); large `p_0` removes the pressure dependence (`G -> 1`).
#[derive(Debug, Clone, Copy, Default)]
pub struct MeasuredPressure;

impl MeasuredPressure {
    fn factor(p: &[f64], s: &Site) -> f64 {
        (p[0] + s.pressure_mean) / (p[0] + s.pressure.max(0.0))
    }
}

impl Effect for MeasuredPressure {
    fn name(&self) -> &str {
        "measured_pressure"
    }
    fn explanation(&self) -> &str {
        "the segregation velocity falls with the measured pressure, w ~ gamma_dot d / (C + p / \
         (rho g d)) (Trewhela, Ancey & Gray 2021), G = (p_0 + p_ref) / (p_0 + p(y, t)): faster \
         segregation where the bed is less loaded"
    }
    fn params(&self) -> Vec<ParamSpec> {
        vec![ParamSpec::new(
            P_0,
            100.0,
            1e-2,
            1e6,
            true,
            "pressure regularisation p_0 = C rho g d of w ~ 1 / (p_0 + p) (Pa; large: no pressure \
             dependence)",
        )]
    }
    fn needs_pressure(&self) -> bool {
        true
    }
    fn is_linear(&self) -> bool {
        true
    }
    fn velocity_factor(&self, p: &[f64], s: &Site, _c: f64) -> f64 {
        Self::factor(p, s)
    }
    fn velocity_factor_dc(&self, _p: &[f64], _s: &Site, _c: f64) -> f64 {
        0.0
    }
    fn apply(&self, p: &[f64], sites: &[Site], _c: &[f64], _g: &[f64], acc: &mut FaceTerms) {
        acc.scale_velocity(sites, |s| Self::factor(p, s));
    }
}

/// Name of the `kinetic_diffusion` effect's parameter `k_K`.
pub const K_K: &str = "k_K";

/// `kinetic_diffusion`: the self-diffusivity of kinetic theory, `D = k_K d_m sqrt(T)`
/// (Savage 1993; Hsiau & Hunt 1993), `T` the measured granular temperature
/// ([`Site::temperature`], m^2/s^2), `d_m = (d_small + d_large) / 2`. As a factor of the base
/// diffusivity: `k_K d_m sqrt(T) / D0`, so the effect replaces the shape and the scale of
/// `D` (not the segregation velocity scale `w0`). `k_K` free (dimensionless, log scale,
/// [1e-4, 1e2]).
#[derive(Debug, Clone, Copy, Default)]
pub struct KineticDiffusion;

impl KineticDiffusion {
    fn factor(p: &[f64], s: &Site) -> f64 {
        p[0] * 0.5 * (s.d_small + s.d_large) * s.temperature.max(0.0).sqrt() / s.d0
    }
}

impl Effect for KineticDiffusion {
    fn name(&self) -> &str {
        "kinetic_diffusion"
    }
    fn explanation(&self) -> &str {
        "the diffusivity of kinetic theory, D = k_K d_m sqrt(T) with the measured granular \
         temperature (Savage 1993, Hsiau & Hunt 1993): its depth shape follows the velocity \
         fluctuations"
    }
    fn params(&self) -> Vec<ParamSpec> {
        vec![ParamSpec::new(
            K_K,
            0.05,
            1e-4,
            1e2,
            true,
            "kinetic-theory diffusivity coefficient, D = k_K d_m sqrt(T) (dimensionless)",
        )]
    }
    fn needs_temperature(&self) -> bool {
        true
    }
    fn is_linear(&self) -> bool {
        true
    }
    fn diffusivity_factor(&self, p: &[f64], s: &Site, _c: f64) -> f64 {
        Self::factor(p, s)
    }
    fn diffusivity_factor_dc(&self, _p: &[f64], _s: &Site, _c: f64) -> f64 {
        0.0
    }
    fn apply(&self, p: &[f64], sites: &[Site], _c: &[f64], _g: &[f64], acc: &mut FaceTerms) {
        acc.scale_diffusivity(sites, |s| Self::factor(p, s));
    }
}
