//! `[materials.NAME]` and `[contact]` of a DEM case file: one raw table each and one
//! resolution, shared by the systems that read them (the periodic chute, the finite chute and
//! the vibrating ratchet), so a field means the same thing, has the same default and gets the
//! same error in every case file.
//!
//! - [`RawMaterial`] keeps every field's position, so an error points at the line of the
//!   field; [`Fields::materials`] resolves the tables into the engine's own [`dem::Material`]
//!   (a [`MaterialSpec`] is the material and the name it has in the case file).
//! - [`RawContact`] is `model` (`hertz_restitution`, `elastic`, `plastic`, `linear`),
//!   `stiffness` (only with `linear`) and `rolling` (`none`, `constant_torque`);
//!   [`Fields::contact`] resolves it against what the system supports ([`ContactRules`]) into
//!   the engine's own [`dem::ContactLaw`] (its library preset for the model, with the rolling
//!   model set), which the resolved case holds and the builder takes as it is.

use super::casefile::{CaseError, End, Fields};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use toml::Spanned;

/// `[materials.NAME]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawMaterial {
    /// Young's modulus [Pa].
    pub youngs_modulus: Spanned<f64>,
    /// Poisson ratio.
    pub poisson_ratio: Spanned<f64>,
    /// Density [kg/m^3].
    pub density: Spanned<f64>,
    /// Sliding friction coefficient (default 0.5).
    pub friction: Option<Spanned<f64>>,
    /// Coefficient of restitution (default 0.5).
    pub restitution: Option<Spanned<f64>>,
    /// Rolling friction coefficient (default 0).
    pub rolling_friction: Option<Spanned<f64>>,
    /// Yield stress [Pa] for the `plastic` model (default: never yields).
    pub yield_stress: Option<Spanned<f64>>,
    /// The seed's viscous damping `gamma_n` [Pa s] of the `elastic` model (default
    /// `0.0015 s * E / (1 - nu^2)`, the seed's value).
    pub damping: Option<Spanned<f64>>,
}

/// A resolved material: the engine's [`dem::Material`] and its name in the case file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MaterialSpec {
    /// Name (the key of `[materials.NAME]`).
    pub name: String,
    /// The engine's material.
    pub material: dem::Material,
}

impl std::ops::Deref for MaterialSpec {
    type Target = dem::Material;
    fn deref(&self) -> &dem::Material {
        &self.material
    }
}

/// `[contact]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawContact {
    /// `hertz_restitution`, `elastic`, `plastic` or `linear`.
    pub model: Spanned<String>,
    /// Normal stiffness [N/m] of the `linear` model.
    pub stiffness: Option<Spanned<f64>>,
    /// Rolling resistance: `none` or `constant_torque`.
    pub rolling: Option<Spanned<String>>,
}

/// What a system supports of `[contact]`.
#[derive(Debug, Clone, Copy)]
pub struct ContactRules {
    /// Whether `model = "plastic"` is allowed.
    pub plastic: bool,
    /// Whether `rolling = "constant_torque"` is allowed.
    pub rolling: bool,
    /// The system's name in the error when a model or rolling is not supported.
    pub system: &'static str,
}

impl Fields<'_> {
    /// `[materials.NAME]` tables into the engine's materials, in the order of their names.
    pub fn materials(
        &self,
        raw: &BTreeMap<String, RawMaterial>,
    ) -> Result<Vec<MaterialSpec>, CaseError> {
        if raw.is_empty() {
            let at = self.text.find("materials").map(|i| i..i + 1);
            return Err(self.err(
                at,
                "materials",
                "(none)",
                "at least one [materials.NAME] table",
            ));
        }
        let mut out = Vec::with_capacity(raw.len());
        for (name, m) in raw {
            let f = |k: &str| format!("materials.{name}.{k}");
            let youngs_modulus = self.positive(&m.youngs_modulus, &f("youngs_modulus"), " Pa")?;
            let poisson_ratio = self.range(
                &m.poisson_ratio,
                &f("poisson_ratio"),
                End::Open(-1.0),
                End::Open(0.5),
                "",
            )?;
            let density = self.positive(&m.density, &f("density"), " kg/m^3")?;
            let friction = self.opt(&m.friction, 0.5, |v| {
                self.range(v, &f("friction"), End::Closed(0.0), End::Closed(10.0), "")
            })?;
            let restitution = self.opt(&m.restitution, 0.5, |v| {
                self.range(v, &f("restitution"), End::Open(0.0), End::Closed(1.0), "")
            })?;
            let rolling_friction = self.opt(&m.rolling_friction, 0.0, |v| {
                self.range(
                    v,
                    &f("rolling_friction"),
                    End::Closed(0.0),
                    End::Closed(1.0),
                    "",
                )
            })?;
            let yield_stress = self.opt(&m.yield_stress, f64::INFINITY, |v| {
                self.positive(v, &f("yield_stress"), " Pa")
            })?;
            let base = dem::Material::new(youngs_modulus, poisson_ratio, density);
            let damping = self.opt(&m.damping, base.damping, |v| {
                self.range(
                    v,
                    &f("damping"),
                    End::Closed(0.0),
                    End::Open(f64::INFINITY),
                    " Pa s",
                )
            })?;
            out.push(MaterialSpec {
                name: name.clone(),
                material: dem::Material { damping, ..base }
                    .with_friction(friction)
                    .with_restitution(restitution)
                    .with_rolling_friction(rolling_friction)
                    .with_yield_stress(yield_stress),
            });
        }
        Ok(out)
    }

    /// `[contact]` against the system's `rules` into the engine's contact law; `finite_yield`
    /// says whether any material has a finite `yield_stress` (the `plastic` model needs one).
    pub fn contact(
        &self,
        raw: &RawContact,
        rules: ContactRules,
        finite_yield: bool,
    ) -> Result<dem::ContactLaw, CaseError> {
        let models: &[&str] = if rules.plastic {
            &["hertz_restitution", "elastic", "plastic", "linear"]
        } else {
            &["hertz_restitution", "elastic", "linear"]
        };
        let listed = models
            .iter()
            .map(|m| format!("\"{m}\""))
            .collect::<Vec<_>>()
            .join(", ");
        let mut law = match raw.model.get_ref().as_str() {
            "hertz_restitution" => dem::ContactLaw::hertz_restitution(),
            "elastic" => dem::ContactLaw::elastic(),
            "plastic" if rules.plastic => dem::ContactLaw::plastic(),
            "linear" => match &raw.stiffness {
                Some(k) => {
                    dem::ContactLaw::linear(self.positive(k, "contact.stiffness", " N/m")?)
                }
                None => {
                    return Err(self.err(
                        Some(raw.model.span()),
                        "contact.stiffness",
                        "(missing)",
                        "a stiffness > 0 N/m with model = \"linear\"",
                    ));
                }
            },
            other => {
                let why = if other == "plastic" {
                    format!("{listed} (the {} has no plastic model)", rules.system)
                } else {
                    listed
                };
                return Err(self.err(
                    Some(raw.model.span()),
                    "contact.model",
                    format!("\"{other}\""),
                    &why,
                ));
            }
        };
        let linear = matches!(law.normal, dem::NormalModel::Linear { .. });
        if let (Some(k), false) = (&raw.stiffness, linear) {
            return Err(self.err(
                Some(k.span()),
                "contact.stiffness",
                k.get_ref(),
                "only with model = \"linear\"",
            ));
        }
        if law.normal == dem::NormalModel::Plastic && !finite_yield {
            return Err(self.err(
                Some(raw.model.span()),
                "materials.*.yield_stress",
                "(missing)",
                "a finite yield_stress with model = \"plastic\"",
            ));
        }
        let rolling = match &raw.rolling {
            None => false,
            Some(r) => match r.get_ref().as_str() {
                "none" => false,
                "constant_torque" if rules.rolling => true,
                other => {
                    let allowed = if rules.rolling {
                        "\"none\", \"constant_torque\"".to_string()
                    } else {
                        format!(
                            "\"none\" (the {} runs without rolling resistance)",
                            rules.system
                        )
                    };
                    return Err(self.err(
                        Some(r.span()),
                        "contact.rolling",
                        format!("\"{other}\""),
                        &allowed,
                    ));
                }
            },
        };
        if rolling {
            law.rolling = dem::RollingModel::ConstantTorque;
        }
        Ok(law)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    const RULES: ContactRules = ContactRules {
        plastic: false,
        rolling: false,
        system: "ratchet",
    };

    fn resolve(text: &str, rules: ContactRules) -> Result<dem::ContactLaw, String> {
        #[derive(Deserialize)]
        struct Doc {
            contact: RawContact,
        }
        let doc: Doc = toml::from_str(text).expect("valid TOML");
        let f = Fields::new(text, Path::new("case.toml"));
        f.contact(&doc.contact, rules, false)
            .map_err(|e| e.to_string())
    }

    #[test]
    fn models_resolve_to_the_engine_laws() {
        let all = ContactRules {
            plastic: true,
            rolling: true,
            system: "periodic chute",
        };
        let law = resolve(
            "[contact]\nmodel = \"linear\"\nstiffness = 1e4\nrolling = \"constant_torque\"\n",
            all,
        )
        .unwrap();
        let mut want = dem::ContactLaw::linear(1e4);
        want.rolling = dem::RollingModel::ConstantTorque;
        assert_eq!(law, want);
        let law = resolve("[contact]\nmodel = \"hertz_restitution\"\n", RULES).unwrap();
        assert_eq!(law, dem::ContactLaw::hertz_restitution());
        let law = resolve("[contact]\nmodel = \"plastic\"\n", all);
        assert!(
            law.unwrap_err().contains("yield_stress"),
            "plastic needs a finite yield stress"
        );
    }

    #[test]
    fn unsupported_choices_name_the_field_line_and_system() {
        let e = resolve("[contact]\nmodel = \"plastic\"\n", RULES).unwrap_err();
        assert!(e.contains("case.toml:2"), "{e}");
        assert!(e.contains("contact.model"), "{e}");
        assert!(e.contains("the ratchet has no plastic model"), "{e}");
        let e = resolve(
            "[contact]\nmodel = \"elastic\"\nrolling = \"constant_torque\"\n",
            RULES,
        )
        .unwrap_err();
        assert!(
            e.contains("case.toml:3") && e.contains("contact.rolling"),
            "{e}"
        );
        let e = resolve("[contact]\nmodel = \"elastic\"\nstiffness = 5.0\n", RULES).unwrap_err();
        assert!(e.contains("only with model = \"linear\""), "{e}");
        let e = resolve("[contact]\nmodel = \"linear\"\n", RULES).unwrap_err();
        assert!(e.contains("contact.stiffness"), "{e}");
        let plastic = ContactRules {
            plastic: true,
            ..RULES
        };
        let e = resolve("[contact]\nmodel = \"plastic\"\n", plastic).unwrap_err();
        assert!(e.contains("yield_stress"), "{e}");
    }
}
