//! (b) of the length sweep: the 2D steady chute solver of `continuum`, fed with the model
//! fitted to a periodic-chute run of the same mixture, on the flow measured at mid-chute.
//!
//! The fit comes as the `fit.json` that `segflow fit DATASET --effects ... --out DIR` (or a
//! periodic-chute run) writes: its `effects`, the `value` of each parameter and `k_D`. The
//! model's parameters are dimensionless (`beta`, `alpha`, ... with `D = k_D R1^2 gbar`), so
//! they carry over to the finite chute's flow. The flow of the 2D problem is the mid-chute
//! slice of the same DEM run as eq. 4.9's: the layer height H, one shear rate (the slope over
//! 0.2 H..0.8 H) and the measured velocity u(n) across the layer (interpolated at the bin
//! centres); the inflow is the charge mixed at its small-species fraction c. L_crit is the
//! length at which the solver's intensity of segregation reaches 90 % of its developed value
//! (`continuum::chute::critical_length`, the `segflow solve` default), docs/validation.md
//! "Finite chute".

use continuum::chute::{ChuteProblem, critical_length};
use continuum::{
    FlowProfile, Mixture, Model, Problem, SegregationMeasure, SolverOptions, interp_clamped,
};
use std::path::{Path, PathBuf};

/// Bins of the 2D problem across the layer.
const BINS: usize = 12;
/// The fraction of the developed intensity of segregation that defines the solver's L_crit.
pub const FRACTION: f64 = 0.9;

/// A fitted model read from a `fit.json`.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PeriodicFit {
    /// The file it came from.
    pub path: PathBuf,
    /// Effect names (empty: the linear model).
    pub effects: Vec<String>,
    /// Parameter values in the model's order.
    pub params: Vec<f64>,
    /// `k_D` of the fit.
    pub k_d: f64,
}

/// The flow measured at mid-chute, as the 2D problem takes it.
#[derive(Debug, Clone, PartialEq)]
pub struct MeasuredFlow {
    /// Layer height H [m].
    pub height: f64,
    /// Shear rate [1/s].
    pub shear_rate: f64,
    /// `(height above the chute [m], u [m/s])` across the layer, ascending.
    pub velocity: Vec<(f64, f64)>,
}

fn library() -> fitting::Library {
    fitting::Library::literature_measured()
}

impl PeriodicFit {
    /// Reads and checks `path`; the error names the file and the field.
    pub fn load(path: &Path) -> Result<PeriodicFit, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("reading {}: {e}", path.display()))?;
        let doc: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
            format!(
                "{}: not JSON ({e}); give the fit.json of `segflow fit --out DIR`",
                path.display()
            )
        })?;
        let field = |what: &str, allowed: &str| format!("{}: `{what}` {allowed}", path.display());
        let effects: Vec<String> = doc
            .get("effects")
            .and_then(|v| v.as_array())
            .ok_or_else(|| field("effects", "missing: a list of effect names"))?
            .iter()
            .map(|v| v.as_str().map(str::to_string))
            .collect::<Option<_>>()
            .ok_or_else(|| field("effects", "must be a list of effect names"))?;
        let k_d = doc
            .get("k_D")
            .and_then(|v| v.as_f64())
            .filter(|k| k.is_finite() && *k > 0.0)
            .ok_or_else(|| field("k_D", "missing or not a finite number > 0"))?;
        let model = Self::build(&effects).map_err(|e| field("effects", &e))?;
        if model.needs_temperature() || model.needs_diffusivity() {
            return Err(field(
                "effects",
                "need a measured temperature or diffusivity profile, which the finite chute's \
                 2D problem does not have: fit the periodic chute with effects that take the \
                 flow from the shear rate alone",
            ));
        }
        let params = doc.get("params");
        let mut values = Vec::new();
        for s in model.param_specs() {
            let v = params
                .and_then(|p| p.get(&s.name))
                .and_then(|p| p.get("value"))
                .and_then(|v| v.as_f64())
                .ok_or_else(|| {
                    field(
                        &format!("params.{}.value", s.name),
                        "missing: the model's parameters each need a value",
                    )
                })?;
            if !s.admits(v) {
                return Err(field(
                    &format!("params.{}.value", s.name),
                    &format!(
                        "= {v}: allowed [{}, {}] ({})",
                        s.lower, s.upper, s.description
                    ),
                ));
            }
            values.push(v);
        }
        Ok(PeriodicFit {
            path: path.to_path_buf(),
            effects,
            params: values,
            k_d,
        })
    }

    fn build(effects: &[String]) -> Result<Model, String> {
        let names: Vec<String> = effects.to_vec();
        library().model(&names).map_err(|e| e.to_string())
    }

    /// The model's name as the sweep prints it.
    pub fn label(&self) -> String {
        if self.effects.is_empty() {
            "linear".into()
        } else {
            self.effects.join(" + ")
        }
    }

    /// L_crit [m] of the 2D steady solver for the mixture `d_small`, `d_large` entering at
    /// the small-species fraction `c` on the measured flow.
    pub fn critical_length(
        &self,
        d_small: f64,
        d_large: f64,
        c: f64,
        flow: &MeasuredFlow,
    ) -> Result<f64, String> {
        let h = flow.height;
        if !(h.is_finite() && h > 0.0 && flow.shear_rate.is_finite() && flow.shear_rate > 0.0) {
            return Err(format!(
                "the mid-chute flow has no positive layer height and shear rate (H = {h} m, \
                 shear rate {} 1/s)",
                flow.shear_rate
            ));
        }
        if flow.velocity.is_empty() {
            return Err("the mid-chute slice holds no velocity profile".into());
        }
        let model = Self::build(&self.effects)?;
        let section_flow = FlowProfile::uniform(h, BINS, flow.shear_rate);
        let mut section = Problem::new(Mixture { d_small, d_large }, section_flow, vec![c; BINS]);
        section.k_d = self.k_d;
        let (n, u): (Vec<f64>, Vec<f64>) = flow.velocity.iter().copied().unzip();
        let velocity: Vec<f64> = section
            .flow
            .y
            .iter()
            .map(|&y| interp_clamped(&n, &u, y))
            .collect();
        if let Some(v) = velocity.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
            return Err(format!(
                "the measured velocity across the layer is not positive everywhere ({v} m/s): \
                 the steady chute solver marches downstream"
            ));
        }
        let chute = ChuteProblem { section, velocity };
        critical_length(
            &model,
            &self.params,
            &chute,
            SegregationMeasure::Intensity,
            FRACTION,
            &SolverOptions::default(),
        )
        .map(|l| l.length)
        .map_err(|e| format!("the 2D chute solver: {e}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    fn fit_json(beta: f64, alpha: f64) -> String {
        format!(
            r#"{{"effects": ["asymmetric"], "k_D": 0.04,
                "params": {{"beta": {{"value": {beta}}}, "alpha": {{"value": {alpha}}}}}}}"#
        )
    }

    #[test]
    fn the_solver_length_falls_with_the_segregation_strength() {
        let dir = tempfile::tempdir().unwrap();
        let flow = MeasuredFlow {
            height: 0.034,
            shear_rate: 24.7,
            velocity: vec![(0.002, 0.7), (0.017, 1.1), (0.032, 1.5)],
        };
        let weak = PeriodicFit::load(&write(dir.path(), "w.json", &fit_json(2.0, 2.1))).unwrap();
        let strong = PeriodicFit::load(&write(dir.path(), "s.json", &fit_json(4.0, 4.2))).unwrap();
        assert_eq!(weak.label(), "asymmetric");
        let lw = weak.critical_length(0.006, 0.014, 0.54, &flow).unwrap();
        let ls = strong.critical_length(0.006, 0.014, 0.54, &flow).unwrap();
        assert!(lw > 0.0 && ls > 0.0, "{lw} {ls}");
        // twice the strength: about half the length (diffusion sets the rest)
        assert!(ls < 0.75 * lw && ls > 0.3 * lw, "{lw} {ls}");
        // a faster stream carries the same segregation further
        let mut fast = flow.clone();
        for p in &mut fast.velocity {
            p.1 *= 2.0;
        }
        let lf = weak.critical_length(0.006, 0.014, 0.54, &fast).unwrap();
        assert!((lf / lw - 2.0).abs() < 0.05, "{lf} {lw}");
    }

    #[test]
    fn bad_fit_files_are_refused_with_the_field() {
        let dir = tempfile::tempdir().unwrap();
        let e = PeriodicFit::load(&dir.path().join("none.json")).unwrap_err();
        assert!(e.contains("none.json"), "{e}");
        let p = write(
            dir.path(),
            "a.json",
            "{\"effects\": [\"asymmetric\"], \"k_D\": 0.04}",
        );
        let e = PeriodicFit::load(&p).unwrap_err();
        assert!(e.contains("params.beta.value"), "{e}");
        let p = write(
            dir.path(),
            "b.json",
            "{\"effects\": [\"no_such\"], \"k_D\": 0.04}",
        );
        assert!(PeriodicFit::load(&p).unwrap_err().contains("`effects`"));
        let p = write(
            dir.path(),
            "c.json",
            r#"{"effects": ["thermal_diffusion"], "k_D": 0.04, "params": {}}"#,
        );
        let e = PeriodicFit::load(&p).unwrap_err();
        assert!(e.contains("temperature"), "{e}");
        let p = write(dir.path(), "d.json", "[1, 2]");
        assert!(PeriodicFit::load(&p).unwrap_err().contains("`effects`"));
    }
}
