//! The candidate terms of the discovery and the effect that carries the found ones.
//!
//! A term is a product of features `phi = f_1 f_2 ...` (at most two) times a coefficient
//! `theta`, of one of two kinds:
//!
//! - `flux`: `F_x = theta w0 c (1 - c) phi`, added to the flux as the drift velocity
//!   `v = theta w0 (1 - c) phi` (so `v c` is the term; it is discretised with the segregation
//!   velocity, exponentially fitted). Positive `theta` moves small particles up.
//! - `diffusivity`: the diffusivity is multiplied by `exp(theta phi)` (positive for any
//!   `theta`, 1 at `theta = 0`).
//!
//! Features, each of order one on the data it was built from:
//!
//! | feature | value |
//! | --- | --- |
//! | `z` | `y / H` |
//! | `c` | the local small fraction |
//! | `mix` | `c (1 - c)`: the mixed state (in the span of `c` and `c^2`, but one term) |
//! | `tau` | `t / t_scale` (`t_scale`: the last fitted time after the initial profile) |
//! | `fast` | `exp(-10 t / t_scale)` (an effect fading early) |
//! | `slow` | `exp(-3 t / t_scale)` (an effect fading over the run) |
//! | a column name (`gamma_dot`, `T`, `vx`, `phi`, ...) | the measured depth profile divided by its depth mean, linear between bin centres and constant beyond |
//!
//! The terms are conservative by construction (they enter as face fluxes of the finite-volume
//! scheme, whose boundary faces carry no flux) and a flux term vanishes where only one species
//! is present (`c (1 - c)`). A set of terms is one [`continuum::Effect`] ([`FoundTerms`]),
//! written to and read from a TOML term file that `segflow fit --effects` and the `[model]`
//! section of a `segflow solve` model file accept.

use crate::fit::FitError;
use continuum::{Effect, FaceTerms, ParamSpec, Site};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Bounds of a flux coefficient (in units of `w0`).
const FLUX_BOUND: f64 = 1.0e3;
/// Bounds of a diffusivity exponent.
const DIFF_BOUND: f64 = 8.0;

/// What a term changes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Kind {
    /// `F_x = theta w0 c (1 - c) phi`.
    Flux,
    /// `D *= exp(theta phi)`.
    Diffusivity,
}

impl Kind {
    /// `flux` or `diffusivity`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Kind::Flux => "flux",
            Kind::Diffusivity => "diffusivity",
        }
    }
}

/// A measured depth profile used as a feature: values at the bin centres divided by their
/// depth mean.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Column {
    /// The CSV column name (`gamma_dot`, `T`, `vx`, `phi`, ...).
    pub name: String,
    /// Values at the bin centres `z = (k + 1/2) / n`, divided by their mean.
    pub values: Vec<f64>,
}

impl Column {
    /// The normalised value at `z = y / H`: linear between bin centres, constant beyond.
    pub fn at(&self, z: f64) -> f64 {
        let n = self.values.len();
        if n == 1 {
            return self.values[0];
        }
        let x = z * n as f64 - 0.5;
        if x <= 0.0 {
            return self.values[0];
        }
        if x >= (n - 1) as f64 {
            return self.values[n - 1];
        }
        let i = x.floor() as usize;
        let s = x - i as f64;
        self.values[i] + s * (self.values[i + 1] - self.values[i])
    }
}

/// One candidate or found term.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Term {
    /// Flux or diffusivity.
    pub kind: Kind,
    /// The features multiplied (empty: the constant 1).
    pub features: Vec<String>,
    /// The coefficient's parameter name (`theta_<kind>_<features>`).
    pub param: String,
    /// Coefficient (the parameter's default in a model; the estimate in a term file).
    pub value: f64,
    /// Standard error of the estimate, where known.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub std_err: Option<f64>,
    /// 95 % interval of the estimate, where known.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ci95: Option<[f64; 2]>,
}

impl Term {
    /// A term with coefficient 0.
    pub fn new(kind: Kind, features: &[&str]) -> Term {
        let tail = if features.is_empty() {
            "1".to_string()
        } else {
            features.join("_")
        };
        Term {
            kind,
            features: features.iter().map(|s| s.to_string()).collect(),
            param: format!("theta_{}_{tail}", kind.as_str()),
            value: 0.0,
            std_err: None,
            ci95: None,
        }
    }

    /// Readable name: `flux c(1-c) z*tau`, `diffusivity exp(c^2)`.
    pub fn label(&self) -> String {
        let phi = self.phi_text();
        match self.kind {
            Kind::Flux => format!("flux w0 c(1-c) {phi}"),
            Kind::Diffusivity => format!("diffusivity exp({phi})"),
        }
    }

    /// The feature product as text (`1`, `z`, `z*c`, `z^2`).
    pub fn phi_text(&self) -> String {
        match self.features.as_slice() {
            [] => "1".to_string(),
            [a] => a.clone(),
            [a, b] if a == b => format!("{a}^2"),
            f => f.join("*"),
        }
    }

    /// The parameter of this term.
    pub fn spec(&self) -> ParamSpec {
        let (b, what) = match self.kind {
            Kind::Flux => (
                FLUX_BOUND,
                "flux coefficient: F_x = theta w0 c (1 - c) phi (dimensionless, in units of w0)",
            ),
            Kind::Diffusivity => (
                DIFF_BOUND,
                "diffusivity exponent: D multiplied by exp(theta phi) (dimensionless)",
            ),
        };
        ParamSpec::new(
            &self.param,
            self.value.clamp(-b, b),
            -b,
            b,
            false,
            &format!("{what}; phi = {}", self.phi_text()),
        )
    }
}

/// The features a term may use, resolved against the scales and columns of a term set.
#[derive(Debug, Clone, PartialEq)]
enum Feat {
    Depth,
    Conc,
    Mix,
    Tau,
    Fast,
    Slow,
    Col(usize),
}

/// A set of terms with the scales and measured profiles their features need: one
/// [`continuum::Effect`].
#[derive(Debug, Clone, PartialEq)]
pub struct FoundTerms {
    /// Effect name (default `discovered`).
    pub name: String,
    /// Time scale `t_scale` of the features `tau`, `fast`, `slow` (s).
    pub t_scale: f64,
    /// Measured profiles referenced by the features.
    pub columns: Vec<Column>,
    /// The terms.
    pub terms: Vec<Term>,
    feats: Vec<Vec<Feat>>,
    explanation: String,
}

/// The time features' names.
pub const TIME_FEATURES: [&str; 3] = ["tau", "fast", "slow"];

impl FoundTerms {
    /// A term set; every feature must be `z`, `c`, a time feature or one of the columns.
    pub fn new(
        name: &str,
        t_scale: f64,
        columns: Vec<Column>,
        terms: Vec<Term>,
    ) -> Result<FoundTerms, String> {
        if !(t_scale.is_finite() && t_scale > 0.0) {
            return Err(format!("t_scale = {t_scale}: allowed finite and > 0 (s)"));
        }
        for c in &columns {
            if c.values.is_empty() || c.values.iter().any(|v| !v.is_finite()) {
                return Err(format!(
                    "column `{}`: allowed a non-empty list of finite values",
                    c.name
                ));
            }
        }
        let mut feats = Vec::with_capacity(terms.len());
        for t in &terms {
            if t.features.len() > 2 {
                return Err(format!(
                    "term `{}`: {} features, allowed at most 2",
                    t.param,
                    t.features.len()
                ));
            }
            let mut f = Vec::new();
            for name in &t.features {
                f.push(match name.as_str() {
                    "z" => Feat::Depth,
                    "c" => Feat::Conc,
                    "mix" => Feat::Mix,
                    "tau" => Feat::Tau,
                    "fast" => Feat::Fast,
                    "slow" => Feat::Slow,
                    other => match columns.iter().position(|c| c.name == other) {
                        Some(i) => Feat::Col(i),
                        None => {
                            return Err(format!(
                                "term `{}`: unknown feature `{other}`; allowed z, c, mix, tau, fast, slow or a [[column]] name ({})",
                                t.param,
                                columns
                                    .iter()
                                    .map(|c| c.name.as_str())
                                    .collect::<Vec<_>>()
                                    .join(", ")
                            ));
                        }
                    },
                });
            }
            feats.push(f);
        }
        let mut seen = std::collections::BTreeSet::new();
        for t in &terms {
            if !seen.insert(t.param.clone()) {
                return Err(format!("term parameter `{}` given twice", t.param));
            }
        }
        let explanation = format!(
            "terms found in the data: {}",
            terms
                .iter()
                .map(|t| t.label())
                .collect::<Vec<_>>()
                .join(" + ")
        );
        Ok(FoundTerms {
            name: name.to_string(),
            t_scale,
            columns,
            terms,
            feats,
            explanation,
        })
    }

    /// Whether any term depends on time.
    pub fn depends_on_time(&self) -> bool {
        self.feats
            .iter()
            .flatten()
            .any(|f| matches!(f, Feat::Tau | Feat::Fast | Feat::Slow))
    }

    /// Value of term `k`'s feature product at a face (and its derivative in `c`).
    #[inline]
    fn phi(&self, k: usize, s: &Site, c: f64, t: f64) -> (f64, f64) {
        let mut v = 1.0;
        let mut dv = 0.0;
        for f in &self.feats[k] {
            let (a, da) = match f {
                Feat::Depth => (s.y / s.height, 0.0),
                Feat::Conc => (c, 1.0),
                Feat::Mix => (c * (1.0 - c), 1.0 - 2.0 * c),
                Feat::Tau => (t / self.t_scale, 0.0),
                Feat::Fast => ((-10.0 * t / self.t_scale).exp(), 0.0),
                Feat::Slow => ((-3.0 * t / self.t_scale).exp(), 0.0),
                Feat::Col(i) => (self.columns[*i].at(s.y / s.height), 0.0),
            };
            dv = dv * a + v * da;
            v *= a;
        }
        (v, dv)
    }

    /// The TOML term file.
    pub fn to_toml(&self) -> String {
        let file = TermFile {
            version: 1,
            name: self.name.clone(),
            t_scale: self.t_scale,
            column: self.columns.clone(),
            term: self.terms.clone(),
        };
        let body = toml::to_string(&file).expect("term file serialises");
        format!(
            "# Terms found by `segflow discover` (docs/fitting.md, \"Discovering a missing term\").\n\
             # flux: F_x = theta w0 c (1 - c) phi; diffusivity: D *= exp(theta phi).\n\
             # Use: segflow fit DATASET --effects <base effects>,<this file>\n\
             {body}"
        )
    }

    /// Reads a term file; errors name the file and the field.
    pub fn load(path: &Path) -> Result<FoundTerms, FitError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| FitError::Model(format!("reading term file {}: {e}", path.display())))?;
        Self::parse(&text).map_err(|e| FitError::Model(format!("{}: {e}", path.display())))
    }

    /// Parses the text of a term file.
    pub fn parse(text: &str) -> Result<FoundTerms, String> {
        let file: TermFile = toml::from_str(text).map_err(|e| e.to_string())?;
        if file.version != 1 {
            return Err(format!("version = {}: allowed 1", file.version));
        }
        if file.term.is_empty() {
            return Err("no [[term]]: at least one term is needed".into());
        }
        for t in &file.term {
            let b = match t.kind {
                Kind::Flux => FLUX_BOUND,
                Kind::Diffusivity => DIFF_BOUND,
            };
            if !(t.value.is_finite() && t.value.abs() <= b) {
                return Err(format!(
                    "term `{}`: value = {}: allowed [-{b}, {b}]",
                    t.param, t.value
                ));
            }
        }
        FoundTerms::new(&file.name, file.t_scale, file.column, file.term)
    }
}

/// The term file as written.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TermFile {
    version: u32,
    name: String,
    t_scale: f64,
    #[serde(default)]
    column: Vec<Column>,
    term: Vec<Term>,
}

impl Effect for FoundTerms {
    fn name(&self) -> &str {
        &self.name
    }

    fn explanation(&self) -> &str {
        &self.explanation
    }

    fn params(&self) -> Vec<ParamSpec> {
        self.terms.iter().map(Term::spec).collect()
    }

    fn apply(&self, p: &[f64], sites: &[Site], c: &[f64], dcdy: &[f64], acc: &mut FaceTerms) {
        self.apply_at(p, 0.0, sites, c, dcdy, acc);
    }

    fn apply_at(
        &self,
        p: &[f64],
        t: f64,
        sites: &[Site],
        c: &[f64],
        _dcdy: &[f64],
        acc: &mut FaceTerms,
    ) {
        for (j, s) in sites.iter().enumerate() {
            let cj = c[j];
            let (mut flux, mut flux_dc, mut ex, mut ex_dc) = (0.0, 0.0, 0.0, 0.0);
            for (k, term) in self.terms.iter().enumerate() {
                let (v, dv) = self.phi(k, s, cj, t);
                match term.kind {
                    Kind::Flux => {
                        flux += p[k] * v;
                        flux_dc += p[k] * dv;
                    }
                    Kind::Diffusivity => {
                        ex += p[k] * v;
                        ex_dc += p[k] * dv;
                    }
                }
            }
            if flux != 0.0 || flux_dc != 0.0 {
                // v = w0 (1 - c) S, so that v c = w0 c (1 - c) S.
                acc.drift[j] += s.w0 * (1.0 - cj) * flux;
                acc.drift_dc[j] += s.w0 * ((1.0 - cj) * flux_dc - flux);
            }
            if ex != 0.0 || ex_dc != 0.0 {
                let f = ex.exp();
                acc.dfac_dc[j] = acc.dfac_dc[j] * f + acc.dfac[j] * f * ex_dc;
                acc.dfac[j] *= f;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn site(y: f64) -> Site {
        Site {
            y,
            height: 0.03,
            gamma_dot: 20.0,
            gbar: 20.0,
            temperature: f64::NAN,
            dlnt_dy: 0.0,
            diffusivity: f64::NAN,
            pressure: f64::NAN,
            pressure_mean: f64::NAN,
            d_small: 0.002,
            d_large: 0.004,
            r1: 0.001,
            dbar: 0.5,
            d0: 2e-7,
            w0: 1e-4,
        }
    }

    #[test]
    fn file_round_trip_and_errors_name_the_field() {
        let cols = vec![Column {
            name: "phi".into(),
            values: vec![0.9, 1.0, 1.1],
        }];
        let mut a = Term::new(Kind::Flux, &["z", "tau"]);
        a.value = -1.5;
        a.std_err = Some(0.1);
        let mut b = Term::new(Kind::Diffusivity, &["c", "phi"]);
        b.value = 0.4;
        let ft = FoundTerms::new("discovered", 240.0, cols, vec![a, b]).unwrap();
        let text = ft.to_toml();
        let back = FoundTerms::parse(&text).unwrap();
        assert_eq!(back, ft);
        let names: Vec<String> = back.params().into_iter().map(|p| p.name).collect();
        assert_eq!(names, ["theta_flux_z_tau", "theta_diffusivity_c_phi"]);
        let bad = text.replace("\"tau\"", "\"zz\"");
        let e = FoundTerms::parse(&bad).unwrap_err();
        assert!(e.contains("unknown feature `zz`"), "{e}");
        let bad = text.replace("t_scale = 240.0", "t_scale = -1.0");
        assert!(FoundTerms::parse(&bad).unwrap_err().contains("t_scale"));
        let bad = text.replace("version = 1", "version = 1\nextra = 2");
        assert!(FoundTerms::parse(&bad).unwrap_err().contains("extra"));
    }

    #[test]
    fn flux_term_is_c_one_minus_c_phi_and_derivatives_match() {
        let mut a = Term::new(Kind::Flux, &["z", "c"]);
        a.value = 2.0;
        let mut b = Term::new(Kind::Diffusivity, &["mix", "z"]);
        b.value = 0.7;
        let ft = FoundTerms::new("d", 100.0, vec![], vec![a, b]).unwrap();
        let p = [2.0, 0.7];
        let s = [site(0.01)];
        let at = |c: f64| {
            let mut acc = FaceTerms::new(1);
            acc.reset(1.0);
            ft.apply_at(&p, 30.0, &s, &[c], &[0.0], &mut acc);
            acc
        };
        let c = 0.3;
        let acc = at(c);
        let z = 0.01 / 0.03;
        // flux v c = theta w0 c (1 - c) z c
        assert!((acc.drift[0] * c - 2.0 * 1e-4 * c * (1.0 - c) * z * c).abs() < 1e-18);
        assert!((acc.dfac[0] - (0.7 * c * (1.0 - c) * z).exp()).abs() < 1e-14);
        let h = 1e-6;
        let fd = (at(c + h).drift[0] - at(c - h).drift[0]) / (2.0 * h);
        assert!(
            (acc.drift_dc[0] - fd).abs() < 1e-9 * fd.abs().max(1e-6),
            "{fd}"
        );
        let fd = (at(c + h).dfac[0] - at(c - h).dfac[0]) / (2.0 * h);
        assert!((acc.dfac_dc[0] - fd).abs() < 1e-7, "{fd}");
    }

    #[test]
    fn column_interpolates_between_bin_centres() {
        let c = Column {
            name: "x".into(),
            values: vec![1.0, 3.0],
        };
        assert_eq!(c.at(0.0), 1.0);
        assert_eq!(c.at(0.25), 1.0);
        assert_eq!(c.at(0.5), 2.0);
        assert_eq!(c.at(1.0), 3.0);
    }
}
