//! The segregation model: mixture, measured flow profile, parameters and effects.
//!
//! The model is the convective-diffusion equation for the small-species fraction `c(y, t)` on
//! `y in [0, H]` (height above the base, m):
//!
//! ```text
//! dc/dt = -dF/dy,   F = 0 at y = 0 and y = H,
//! F = -D dc/dy - w c + F_T                                  (m/s, positive upward)
//! D  = D0 = k_D R1^2 gbar                                   (m^2/s)
//! w  = (D0/R1) (1 - dbar) [beta + alpha (1 - c)] S(c) G(y)  (m/s, > 0: small particles sink)
//! ```
//!
//! with `R1 = d_small/2`, `dbar = d_small/d_large`, `gbar` the depth average of the shear rate
//! and `k_D = 0.01` (Savage 1993, as used in section 4.2 of the source dissertation, eq. 4.8).
//! The base model `linear` has only `beta` free (`S = G = 1`, `alpha = 0`, `F_T = 0`); each
//! [`Effect`] switches on one term (see [`library_effect_names`]).

use crate::effect::{
    Asymmetric, DiffusionScale, Effect, FanSchlick, KineticDiffusion, LocalShearDiffusion,
    LocalShearSegregation, MeasuredDiffusion, MeasuredPressure, MixtureDiffusion, PressureScaling,
    Saturation, ThermalDiffusion,
};
use std::sync::Arc;

/// Default diffusion coefficient `k_D` in `D0 = k_D R1^2 gbar` (dimensionless).
///
/// Savage's scaling `D = 0.01 R1^2 gamma_dot` quoted in section 4.2 of the source (before
/// eq. 4.8).
pub const DEFAULT_K_D: f64 = 0.01;

/// Name of the base model's segregation strength `beta` ([`beta_spec`]).
pub const BETA: &str = "beta";

/// The parameters of the source's closed forms (eqs. 4.8, 4.9) of a model whose every effect
/// lies inside them ([`ClosedFormRole`]): `w = (D0/R1)(1 - dbar)[beta + (1 - c) alpha]`,
/// `D0 = k_D R1^2 gbar`, uniform over the depth.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ClosedFormParams {
    /// `beta` (dimensionless).
    pub beta: f64,
    /// `alpha` (dimensionless; 0 without an effect that gives it).
    pub alpha: f64,
    /// `k_D` (dimensionless), resolved by [`Model::k_d`].
    #[serde(rename = "k_D")]
    pub k_d: f64,
}

/// How an effect enters the source's closed forms of `t_S`, `f_crit` and `L_crit`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ClosedFormRole {
    /// The effect changes the physics the closed forms assume (a depth- or
    /// composition-dependent flux beyond `beta + (1 - c) alpha`): they do not apply.
    Outside,
    /// The effect enters only through `k_D` ([`crate::Effect::k_d`]).
    ThroughKd,
    /// The effect is the composition term `alpha (1 - c)` with this `alpha`.
    Alpha(f64),
}

/// A bidisperse mixture.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Mixture {
    /// Diameter of the small species (m).
    pub d_small: f64,
    /// Diameter of the large species (m).
    pub d_large: f64,
}

impl Mixture {
    /// Radius of the small species `R1 = d_small / 2` (m).
    pub fn r1(&self) -> f64 {
        0.5 * self.d_small
    }

    /// Size ratio `dbar = d_small / d_large` (dimensionless, < 1 for a proper small species).
    pub fn dbar(&self) -> f64 {
        self.d_small / self.d_large
    }

    /// Checks that both diameters are finite and positive.
    pub fn validate(&self) -> Result<(), ModelError> {
        for (field, v) in [("d_small", self.d_small), ("d_large", self.d_large)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(ModelError::InvalidInput {
                    field: field.to_string(),
                    value: v,
                    allowed: "finite and > 0 (m)".to_string(),
                });
            }
        }
        Ok(())
    }
}

/// Measured (or prescribed) depth profiles of the flow.
///
/// Values are given at the centres of `n` equal bins that tile `[0, H]`. Between bin centres
/// `gamma_dot(y)` and `T(y)` are interpolated linearly; beyond the outermost centres they are
/// held constant (the model definition of the fitting issue).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FlowProfile {
    /// Depth of the flowing layer `H` (m).
    pub height: f64,
    /// Bin centres (m), ascending, equal bins tiling `[0, H]`.
    pub y: Vec<f64>,
    /// Shear rate at the bin centres (1/s).
    pub gamma_dot: Vec<f64>,
    /// Granular temperature `T` at the bin centres (m^2/s^2), if measured.
    pub temperature: Option<Vec<f64>>,
    /// Measured diffusivity normal to the base at the bin centres (m^2/s), if measured (the
    /// mean-square-displacement diffusivity `D_msd` of a particle dataset); the
    /// `measured_diffusion` effect uses it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diffusivity: Option<Vec<f64>>,
    /// Measured pressure at the bin centres (Pa, `>= 0`), if measured (the dataset column
    /// `p`: from the contact stress or the overburden of the measured bed); the
    /// `measured_pressure` effect uses it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pressure: Option<Vec<f64>>,
}

impl FlowProfile {
    /// A flow of uniform shear rate `gamma_dot` (1/s) on `nbins` equal bins of `[0, height]`.
    pub fn uniform(height: f64, nbins: usize, gamma_dot: f64) -> FlowProfile {
        let dy = height / nbins as f64;
        FlowProfile {
            height,
            y: (0..nbins).map(|j| (j as f64 + 0.5) * dy).collect(),
            gamma_dot: vec![gamma_dot; nbins],
            temperature: None,
            diffusivity: None,
            pressure: None,
        }
    }

    /// Depth average of the shear rate `gbar` (1/s): the mean of the `gamma_dot` column.
    pub fn gbar(&self) -> f64 {
        if self.gamma_dot.is_empty() {
            return f64::NAN;
        }
        // Fixed summation order: reproducible whatever the caller's threading.
        self.gamma_dot.iter().sum::<f64>() / self.gamma_dot.len() as f64
    }

    /// Number of bins.
    pub fn nbins(&self) -> usize {
        self.y.len()
    }

    /// Bin width `H / n` (m).
    pub fn bin_width(&self) -> f64 {
        self.height / self.y.len() as f64
    }

    /// The shear rate at height `y` (1/s): linear between bin centres, constant beyond.
    pub fn gamma_dot_at(&self, y: f64) -> f64 {
        interp_clamped(&self.y, &self.gamma_dot, y)
    }

    /// The granular temperature at height `y` (m^2/s^2), if the profile has one.
    pub fn temperature_at(&self, y: f64) -> Option<f64> {
        self.temperature
            .as_ref()
            .map(|t| interp_clamped(&self.y, t, y))
    }

    /// The measured diffusivity at height `y` (m^2/s), if the profile has one: linear between
    /// bin centres, constant beyond.
    pub fn diffusivity_at(&self, y: f64) -> Option<f64> {
        self.diffusivity
            .as_ref()
            .map(|d| interp_clamped(&self.y, d, y))
    }

    /// The measured pressure at height `y` (Pa), if the profile has one: linear between bin
    /// centres, constant beyond.
    pub fn pressure_at(&self, y: f64) -> Option<f64> {
        self.pressure
            .as_ref()
            .map(|p| interp_clamped(&self.y, p, y))
    }

    /// The depth mean of the measured pressure (Pa): the mean of the bin values (equal bins),
    /// if the profile has one.
    pub fn pressure_mean(&self) -> Option<f64> {
        self.pressure
            .as_ref()
            .filter(|p| !p.is_empty())
            .map(|p| p.iter().sum::<f64>() / p.len() as f64)
    }

    /// The profile seen upside down (`y -> H - y`): the flow after an inversion.
    pub fn flipped(&self) -> FlowProfile {
        let h = self.height;
        FlowProfile {
            height: h,
            y: self.y.iter().rev().map(|y| h - y).collect(),
            gamma_dot: self.gamma_dot.iter().rev().copied().collect(),
            temperature: self
                .temperature
                .as_ref()
                .map(|t| t.iter().rev().copied().collect()),
            diffusivity: self
                .diffusivity
                .as_ref()
                .map(|d| d.iter().rev().copied().collect()),
            pressure: self
                .pressure
                .as_ref()
                .map(|d| d.iter().rev().copied().collect()),
        }
    }

    /// Checks the profile: `H > 0`, at least one bin, bin centres at `(j + 1/2) H / n` (to
    /// `1e-6 H`), `gamma_dot > 0` and finite, `T` and the diffusivity `> 0` and finite where
    /// present, the pressure `>= 0` and finite where present, equal lengths.
    pub fn validate(&self) -> Result<(), ModelError> {
        if !(self.height.is_finite() && self.height > 0.0) {
            return Err(ModelError::InvalidInput {
                field: "height".into(),
                value: self.height,
                allowed: "finite and > 0 (m)".into(),
            });
        }
        let n = self.y.len();
        if n == 0 {
            return Err(ModelError::InvalidInput {
                field: "y".into(),
                value: 0.0,
                allowed: "at least one bin".into(),
            });
        }
        if self.gamma_dot.len() != n {
            return Err(ModelError::LengthMismatch {
                field: "gamma_dot".into(),
                expected: n,
                got: self.gamma_dot.len(),
            });
        }
        let dy = self.height / n as f64;
        for (j, &y) in self.y.iter().enumerate() {
            let want = (j as f64 + 0.5) * dy;
            if (y - want).abs() > 1e-6 * self.height || !y.is_finite() {
                return Err(ModelError::InvalidInput {
                    field: format!("y[{j}]"),
                    value: y,
                    allowed: format!(
                        "the centre {want:.9e} m of bin {j} of {n} equal bins tiling [0, {}] m",
                        self.height
                    ),
                });
            }
        }
        for (j, &g) in self.gamma_dot.iter().enumerate() {
            if !(g.is_finite() && g > 0.0) {
                return Err(ModelError::InvalidInput {
                    field: format!("gamma_dot[{j}]"),
                    value: g,
                    allowed: "finite and > 0 (1/s)".into(),
                });
            }
        }
        for (name, col, unit, zero_ok) in [
            ("temperature", &self.temperature, "m^2/s^2", false),
            ("diffusivity", &self.diffusivity, "m^2/s", false),
            ("pressure", &self.pressure, "Pa", true),
        ] {
            let Some(t) = col else { continue };
            if t.len() != n {
                return Err(ModelError::LengthMismatch {
                    field: name.into(),
                    expected: n,
                    got: t.len(),
                });
            }
            for (j, &v) in t.iter().enumerate() {
                if !(v.is_finite() && (v > 0.0 || (zero_ok && v == 0.0))) {
                    let bound = if zero_ok { ">=" } else { ">" };
                    return Err(ModelError::InvalidInput {
                        field: format!("{name}[{j}]"),
                        value: v,
                        allowed: format!("finite and {bound} 0 ({unit})"),
                    });
                }
            }
        }
        Ok(())
    }
}

/// Piecewise-linear interpolation through `(xs, vs)` (ascending `xs`), constant beyond the ends.
pub fn interp_clamped(xs: &[f64], vs: &[f64], x: f64) -> f64 {
    let n = xs.len();
    if x <= xs[0] {
        return vs[0];
    }
    if x >= xs[n - 1] {
        return vs[n - 1];
    }
    // First index with xs[i] > x; x lies in [xs[i-1], xs[i]).
    let i = xs.partition_point(|&v| v <= x);
    let (x0, x1) = (xs[i - 1], xs[i]);
    let s = (x - x0) / (x1 - x0);
    vs[i - 1] + s * (vs[i] - vs[i - 1])
}

/// One free parameter of a model.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ParamSpec {
    /// Name: `beta`, `alpha`, `k_D`, `tau`, or a user effect's names.
    pub name: String,
    /// Sensible starting value.
    pub default: f64,
    /// Hard lower bound (the solver rejects values below it).
    pub lower: f64,
    /// Hard upper bound (the solver rejects values above it).
    pub upper: f64,
    /// A positive parameter best fitted on a log scale.
    pub log_scale: bool,
    /// What it is, with units.
    pub description: String,
}

impl ParamSpec {
    /// A parameter with the given fields.
    pub fn new(
        name: &str,
        default: f64,
        lower: f64,
        upper: f64,
        log_scale: bool,
        description: &str,
    ) -> ParamSpec {
        ParamSpec {
            name: name.to_string(),
            default,
            lower,
            upper,
            log_scale,
            description: description.to_string(),
        }
    }

    /// Whether `value` is finite and within `[lower, upper]`.
    pub fn admits(&self, value: f64) -> bool {
        value.is_finite() && value >= self.lower && value <= self.upper
    }
}

/// The segregation strength `beta = K_T R1 / D` (dimensionless, eq. 4.8 of the source):
/// the base model's only free parameter. Negative values (large particles sink) are allowed.
pub fn beta_spec() -> ParamSpec {
    ParamSpec::new(
        BETA,
        1.0,
        -1.0e4,
        1.0e4,
        false,
        "segregation strength beta = K_T R1 / D (dimensionless; w = (D0/R1)(1-dbar) beta)",
    )
}

/// Errors in building a model or in its inputs.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    /// An effect name that is not in the library.
    #[error("unknown effect `{name}`; valid names: linear, {}", valid.join(", "))]
    UnknownEffect {
        /// The name asked for.
        name: String,
        /// The library's effect names.
        valid: Vec<String>,
    },
    /// The same effect given twice.
    #[error("effect `{name}` given more than once")]
    DuplicateEffect {
        /// The repeated name.
        name: String,
    },
    /// Two effects declare the same parameter name.
    #[error("parameter `{name}` is declared by more than one effect")]
    DuplicateParameter {
        /// The repeated parameter name.
        name: String,
    },
    /// A value out of its allowed range.
    #[error("invalid {field} = {value}: allowed {allowed}")]
    InvalidInput {
        /// The field (with index where it is a column).
        field: String,
        /// The offending value.
        value: f64,
        /// The allowed range, with units.
        allowed: String,
    },
    /// More than one effect sets `k_D`.
    #[error("effects `{first}` and `{second}` both set k_D")]
    ConflictingKd {
        /// First effect.
        first: String,
        /// Second effect.
        second: String,
    },
    /// A column of the wrong length.
    #[error("{field} has {got} values, expected {expected} (one per bin)")]
    LengthMismatch {
        /// The column.
        field: String,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
}

/// The base model `linear` plus a list of effects (in the order given).
///
/// Cloning is cheap: effects are shared, immutable values.
#[derive(Debug, Clone)]
pub struct Model {
    effects: Vec<Arc<dyn Effect>>,
}

impl Model {
    /// The base model: `F = -D0 dc/dy - (D0/R1)(1-dbar) beta c`, only `beta` free.
    pub fn linear() -> Model {
        Model {
            effects: Vec::new(),
        }
    }

    /// A model from library effect names. `"linear"` is the base and may be given (it adds
    /// nothing). Unknown names are an error listing the valid ones; duplicates are rejected.
    pub fn from_names(names: &[&str]) -> Result<Model, ModelError> {
        let mut model = Model::linear();
        for &name in names {
            if name == "linear" {
                continue;
            }
            let effect = library_effect(name).ok_or_else(|| ModelError::UnknownEffect {
                name: name.to_string(),
                valid: library_effect_names()
                    .iter()
                    .map(|s| s.to_string())
                    .collect(),
            })?;
            model = model.with_effect(effect)?;
        }
        Ok(model)
    }

    /// Adds an effect (a library one or the user's own). Rejects an effect whose name is
    /// already present, or one that declares a parameter name already in use.
    pub fn with_effect(mut self, effect: Box<dyn Effect>) -> Result<Model, ModelError> {
        let name = effect.name().to_string();
        if name == "linear" || self.effects.iter().any(|e| e.name() == name) {
            return Err(ModelError::DuplicateEffect { name });
        }
        let existing: Vec<String> = self.param_specs().into_iter().map(|p| p.name).collect();
        for p in effect.params() {
            if existing.contains(&p.name) {
                return Err(ModelError::DuplicateParameter { name: p.name });
            }
        }
        self.effects.push(Arc::from(effect));
        Ok(self)
    }

    /// The effect names in order, without `linear`.
    pub fn effect_names(&self) -> Vec<String> {
        self.effects.iter().map(|e| e.name().to_string()).collect()
    }

    /// The effects in order.
    pub fn effects(&self) -> &[Arc<dyn Effect>] {
        &self.effects
    }

    /// The free parameters: `beta` first, then each effect's parameters in order.
    pub fn param_specs(&self) -> Vec<ParamSpec> {
        let mut specs = vec![beta_spec()];
        for e in &self.effects {
            specs.extend(e.params());
        }
        specs
    }

    /// The default value of every parameter, in the order of [`Model::param_specs`].
    pub fn default_params(&self) -> Vec<f64> {
        self.param_specs().iter().map(|p| p.default).collect()
    }

    /// Whether any effect needs a granular-temperature profile.
    pub fn needs_temperature(&self) -> bool {
        self.effects.iter().any(|e| e.needs_temperature())
    }

    /// Whether any effect needs a measured diffusivity profile ([`FlowProfile::diffusivity`]).
    pub fn needs_diffusivity(&self) -> bool {
        self.effects.iter().any(|e| e.needs_diffusivity())
    }

    /// Whether any effect needs a measured pressure profile ([`FlowProfile::pressure`]).
    pub fn needs_pressure(&self) -> bool {
        self.effects.iter().any(|e| e.needs_pressure())
    }

    /// Whether the flux is linear in `c` (no effect depends on `c`): one Newton iteration
    /// per implicit stage is then exact.
    pub fn is_linear(&self) -> bool {
        self.effects.iter().all(|e| e.is_linear())
    }

    /// The position of the parameter `name` in the parameter vector ([`Model::param_specs`]).
    pub fn param_index(&self, name: &str) -> Option<usize> {
        self.param_specs().iter().position(|s| s.name == name)
    }

    /// `k_D` of the model with these parameters: `base` (the problem's, [`DEFAULT_K_D`] unless
    /// set) unless one effect imposes its own ([`Effect::k_d`]). This is the one rule every
    /// solver, prediction and report uses. Two effects that both set it, or a value that is
    /// not finite and positive, are an error.
    pub fn k_d(&self, params: &[f64], base: f64) -> Result<f64, ModelError> {
        let (_, eparams) = self.split_params(params);
        let mut k_d = base;
        let mut k_d_from: Option<&str> = None;
        for (e, p) in self.effects.iter().zip(&eparams) {
            if let Some(k) = e.k_d(p) {
                if let Some(first) = k_d_from {
                    return Err(ModelError::ConflictingKd {
                        first: first.to_string(),
                        second: e.name().to_string(),
                    });
                }
                k_d_from = Some(e.name());
                k_d = k;
            }
        }
        if !(k_d.is_finite() && k_d > 0.0) {
            return Err(ModelError::InvalidInput {
                field: "k_d".into(),
                value: k_d,
                allowed: "finite and > 0".into(),
            });
        }
        Ok(k_d)
    }

    /// The closed-form parameters of the model with these parameters, or `None` when an
    /// effect lies outside the closed forms ([`ClosedFormRole::Outside`]).
    pub fn closed_form(
        &self,
        params: &[f64],
        base_k_d: f64,
    ) -> Result<Option<ClosedFormParams>, ModelError> {
        let (beta, eparams) = self.split_params(params);
        let mut alpha = 0.0;
        for (e, p) in self.effects.iter().zip(&eparams) {
            match e.closed_form(p) {
                ClosedFormRole::Outside => return Ok(None),
                ClosedFormRole::ThroughKd => {}
                ClosedFormRole::Alpha(a) => alpha += a,
            }
        }
        Ok(Some(ClosedFormParams {
            beta,
            alpha,
            k_d: self.k_d(params, base_k_d)?,
        }))
    }

    /// The parameter slice of effect `i`, and `beta`, from the full parameter vector.
    pub(crate) fn split_params<'a>(&self, params: &'a [f64]) -> (f64, Vec<&'a [f64]>) {
        let mut out = Vec::with_capacity(self.effects.len());
        let mut k = 1;
        for e in &self.effects {
            let n = e.params().len();
            out.push(&params[k..k + n]);
            k += n;
        }
        (params[0], out)
    }
}

/// The seven library effect names, in a fixed order.
pub fn library_effect_names() -> &'static [&'static str] {
    &[
        "asymmetric",
        "saturation",
        "local_shear_diffusion",
        "local_shear_segregation",
        "mixture_diffusion",
        "diffusion_scale",
        "thermal_diffusion",
    ]
}

/// Effects from the literature that are available by name but not in the default candidate
/// set of the diagnosis (they overlap with combinations of the standard ones): `fan_schlick`
/// (Fan et al. 2014, Schlick et al. 2015), `pressure_scaling` (Trewhela, Ancey & Gray
/// 2021) and `jones_quadratic` (Jones et al. 2018).
pub fn literature_effect_names() -> &'static [&'static str] {
    &["fan_schlick", "pressure_scaling", "jones_quadratic"]
}

/// Effects available by name that take a quantity of the flow from the data's direct
/// measurements instead of a closure: `measured_diffusion` (`D = k_M D_msd`, the
/// diffusivity of the particles' mean-square displacements, as Fan et al. 2014 measure it;
/// needs [`FlowProfile::diffusivity`]), `measured_pressure` (the segregation velocity of
/// Trewhela, Ancey & Gray 2021 with the measured pressure; needs [`FlowProfile::pressure`])
/// and `kinetic_diffusion` (`D = k_K d_m sqrt(T)`, Savage 1993 / Hsiau & Hunt 1993, with
/// the measured granular temperature; needs [`FlowProfile::temperature`]).
pub fn measured_effect_names() -> &'static [&'static str] {
    &[
        "measured_diffusion",
        "measured_pressure",
        "kinetic_diffusion",
    ]
}

/// A library effect by name, `None` for an unknown name.
pub fn library_effect(name: &str) -> Option<Box<dyn Effect>> {
    Some(match name {
        "asymmetric" => Box::new(Asymmetric),
        "saturation" => Box::new(Saturation),
        "local_shear_diffusion" => Box::new(LocalShearDiffusion),
        "local_shear_segregation" => Box::new(LocalShearSegregation),
        "mixture_diffusion" => Box::new(MixtureDiffusion),
        "diffusion_scale" => Box::new(DiffusionScale),
        "thermal_diffusion" => Box::new(ThermalDiffusion),
        "fan_schlick" => Box::new(FanSchlick),
        "pressure_scaling" => Box::new(PressureScaling),
        "jones_quadratic" => Box::new(crate::jones::JonesQuadratic),
        "measured_diffusion" => Box::new(MeasuredDiffusion),
        "measured_pressure" => Box::new(MeasuredPressure),
        "kinetic_diffusion" => Box::new(KineticDiffusion),
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_params_in_order() {
        let m = Model::from_names(&["linear", "asymmetric", "thermal_diffusion"]).unwrap();
        assert_eq!(m.effect_names(), vec!["asymmetric", "thermal_diffusion"]);
        let names: Vec<String> = m.param_specs().into_iter().map(|p| p.name).collect();
        assert_eq!(names, vec!["beta", "alpha", "tau"]);
        assert!(m.needs_temperature());
        assert!(!m.is_linear());
    }

    #[test]
    fn unknown_and_duplicate_names_are_rejected() {
        let err = Model::from_names(&["saturation", "bogus"]).unwrap_err();
        let text = err.to_string();
        assert!(
            text.contains("bogus") && text.contains("local_shear_diffusion"),
            "{text}"
        );
        assert!(matches!(
            Model::from_names(&["saturation", "saturation"]),
            Err(ModelError::DuplicateEffect { .. })
        ));
    }

    #[test]
    fn every_library_name_resolves() {
        for name in library_effect_names() {
            let e = library_effect(name).unwrap();
            assert_eq!(e.name(), *name);
            assert!(!e.explanation().is_empty());
        }
        assert_eq!(library_effect_names().len(), 7);
    }

    #[test]
    fn interpolation_is_linear_and_clamped() {
        let xs = [1.0, 2.0, 4.0];
        let vs = [10.0, 20.0, 0.0];
        assert_eq!(interp_clamped(&xs, &vs, 0.0), 10.0);
        assert_eq!(interp_clamped(&xs, &vs, 1.5), 15.0);
        assert_eq!(interp_clamped(&xs, &vs, 3.0), 10.0);
        assert_eq!(interp_clamped(&xs, &vs, 9.0), 0.0);
    }

    #[test]
    fn profile_validation_names_the_field() {
        let mut p = FlowProfile::uniform(0.03, 4, 20.0);
        assert!(p.validate().is_ok());
        p.gamma_dot[2] = -1.0;
        let e = p.validate().unwrap_err().to_string();
        assert!(e.contains("gamma_dot[2]"), "{e}");
        let mut p = FlowProfile::uniform(0.03, 4, 20.0);
        p.y[1] += 1e-4;
        assert!(p.validate().unwrap_err().to_string().contains("y[1]"));
    }
}
