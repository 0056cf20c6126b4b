//! The candidate effects a diagnosis tries ([`Library`]): the continuum crate's library, the
//! literature's forms, the effects that take a measured flow quantity, and user effects.

use crate::fit::FitError;
use continuum::{Effect, Model};
use std::sync::Arc;

/// Makes a fresh instance of an effect (a model takes ownership of its effects).
pub type EffectFactory = Arc<dyn Fn() -> Box<dyn Effect> + Send + Sync>;

/// The effects the diagnosis tries, by name.
#[derive(Clone)]
pub struct Library {
    entries: Vec<(String, EffectFactory)>,
}

impl std::fmt::Debug for Library {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.names()).finish()
    }
}

impl Library {
    /// The continuum crate's library effects ([`continuum::library_effect_names`]).
    pub fn standard() -> Library {
        let entries = continuum::library_effect_names()
            .iter()
            .map(|&name| {
                let f: EffectFactory = Arc::new(move || {
                    continuum::library_effect(name).expect("library name resolves to its effect")
                });
                (name.to_string(), f)
            })
            .collect();
        Library { entries }
    }

    /// The standard library plus the literature's forms that overlap with combinations of it
    /// ([`continuum::literature_effect_names`]: `fan_schlick`, `pressure_scaling`,
    /// `jones_quadratic`).
    pub fn literature() -> Library {
        let mut lib = Library::standard();
        for &name in continuum::literature_effect_names() {
            let f: EffectFactory = Arc::new(move || {
                continuum::library_effect(name).expect("literature name resolves to its effect")
            });
            lib.entries.push((name.to_string(), f));
        }
        lib
    }

    /// [`Library::literature`] plus the effects that take a flow quantity from the data's
    /// direct measurements ([`continuum::measured_effect_names`]: `measured_diffusion`, from
    /// the column `D_msd`). The diagnosis tries them where the dataset has the column and
    /// lists them as skipped where it has not. The `--library literature` of `segflow fit`
    /// and `segflow diagnose`.
    pub fn literature_measured() -> Library {
        let mut lib = Library::literature();
        for &name in continuum::measured_effect_names() {
            let f: EffectFactory = Arc::new(move || {
                continuum::library_effect(name).expect("measured name resolves to its effect")
            });
            lib.entries.push((name.to_string(), f));
        }
        lib
    }

    /// An empty library.
    pub fn empty() -> Library {
        Library {
            entries: Vec::new(),
        }
    }

    /// Adds a (user-defined) effect; it replaces a library entry of the same name.
    pub fn with(mut self, factory: EffectFactory) -> Library {
        let name = factory().name().to_string();
        self.entries.retain(|(n, _)| *n != name);
        self.entries.push((name, factory));
        self
    }

    /// The entries of this library named in `names` (in the library's order).
    pub fn only(&self, names: &[String]) -> Library {
        Library {
            entries: self
                .entries
                .iter()
                .filter(|(n, _)| names.contains(n))
                .cloned()
                .collect(),
        }
    }

    /// The effect names, in order.
    pub fn names(&self) -> Vec<String> {
        self.entries.iter().map(|(n, _)| n.clone()).collect()
    }

    /// A fresh instance of effect `name`.
    pub fn make(&self, name: &str) -> Option<Box<dyn Effect>> {
        self.entries
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, f)| f())
    }

    /// A model from effect names of this library (`linear` adds nothing).
    pub fn model(&self, names: &[String]) -> Result<Model, FitError> {
        let mut m = Model::linear();
        for n in names {
            if n == "linear" {
                continue;
            }
            let e = self.make(n).ok_or_else(|| {
                FitError::Model(format!(
                    "unknown effect `{n}`; valid names: linear, {}",
                    self.names().join(", ")
                ))
            })?;
            m = m
                .with_effect(e)
                .map_err(|e| FitError::Model(e.to_string()))?;
        }
        Ok(m)
    }
}
