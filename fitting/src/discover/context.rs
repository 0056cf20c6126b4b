//! The discovery's working context: the base model, the term library, the fitted and held-out
//! times, and the operations every step needs (solve, linearise around a point, refit, score
//! the held-out times, record a step).

use super::*;

pub(super) struct Ctx<'a> {
    pub(super) base: &'a Model,
    pub(super) lib: TermLibrary,
    pub(super) opts: &'a DiscoverOptions,
    /// The fit settings with the measurement the discovery uses ([`discovery_measurement`]).
    pub(super) fit: FitOptions,
    /// The compared bins (all, or those outside the boundary layers).
    pub(super) observe: Vec<usize>,
    pub(super) train: Dataset,
    pub(super) train_prof: Profiles,
    pub(super) full: &'a Dataset,
    pub(super) full_prof: Profiles,
    pub(super) held: Vec<usize>,
}

/// Weighted residuals and their columns around a point.
pub(super) struct Linearised {
    pub(super) r: Vec<f64>,
    /// Columns of the model's own parameters (base then found terms).
    pub(super) params: Vec<Vec<f64>>,
    /// Columns of the candidates (None: not asked for, or the solve failed).
    pub(super) cand: Vec<Option<Vec<f64>>>,
}

impl Ctx<'_> {
    pub(super) fn model(&self, terms: &[Term]) -> Result<Model, FitError> {
        model_with_terms(self.base, &self.lib, terms)
    }

    pub(super) fn solve(
        &self,
        model: &Model,
        values: &[f64],
        on_full: bool,
    ) -> Result<Vec<f64>, String> {
        let (d, p) = if on_full {
            (self.full, &self.full_prof)
        } else {
            (&self.train, &self.train_prof)
        };
        let fwd = ContinuumForward::with_measurement(
            model.clone(),
            d,
            p,
            self.fit.solver.clone(),
            &self.fit.measurement,
        );
        fwd.evaluate(values).map(|o| o.c.concat())
    }

    pub(super) fn linearise(
        &self,
        terms: &[Term],
        values: &[f64],
        want: &[bool],
    ) -> Result<Linearised, FitError> {
        let model = self.model(terms)?;
        let pick = |v: &[Vec<f64>]| -> Vec<f64> {
            v[1..]
                .iter()
                .flat_map(|row| self.observe.iter().map(move |&k| row[k]))
                .collect()
        };
        let obs = pick(&self.train_prof.c);
        let sig = pick(&self.train_prof.c_err);
        let m0 = self.solve(&model, values, false).map_err(FitError::Model)?;
        let r: Vec<f64> = (0..obs.len()).map(|i| (obs[i] - m0[i]) / sig[i]).collect();
        let col = |m: &[f64], h: f64| -> Vec<f64> {
            (0..obs.len())
                .map(|i| (m[i] - m0[i]) / (h * sig[i]))
                .collect()
        };
        let specs = model.param_specs();
        let params: Vec<Option<Vec<f64>>> = (0..specs.len())
            .into_par_iter()
            .map(|i| {
                let s = &specs[i];
                let h: f64 = 1e-3;
                let mut v = values.to_vec();
                let (p1, du) = if s.log_scale && s.lower > 0.0 {
                    let up = values[i] * h.exp();
                    if up <= s.upper {
                        (up, h)
                    } else {
                        (values[i] * (-h).exp(), -h)
                    }
                } else {
                    let step = h * values[i].abs().max(1.0);
                    if values[i] + step <= s.upper {
                        (values[i] + step, step)
                    } else {
                        (values[i] - step, -step)
                    }
                };
                v[i] = p1;
                self.solve(&model, &v, false).ok().map(|m| col(&m, du))
            })
            .collect();
        let params: Vec<Vec<f64>> = params
            .into_iter()
            .enumerate()
            .map(|(i, c)| {
                c.ok_or_else(|| {
                    FitError::Model(format!(
                        "linearising: the model fails next to the fit (parameter {})",
                        specs[i].name
                    ))
                })
            })
            .collect::<Result<_, _>>()?;
        let h = self.opts.fd_theta;
        let cand: Vec<Option<Vec<f64>>> = (0..self.lib.terms.len())
            .into_par_iter()
            .map(|k| {
                if !want[k] {
                    return None;
                }
                let mut t = terms.to_vec();
                t.push(self.lib.terms[k].clone());
                let m = self.model(&t).ok()?;
                let mut v = values.to_vec();
                v.push(h);
                self.solve(&m, &v, false).ok().map(|mm| col(&mm, h))
            })
            .collect();
        Ok(Linearised { r, params, cand })
    }

    /// `chi^2 / n` and RMSE on the held-out times.
    pub(super) fn held_out(&self, terms: &[Term], values: &[f64]) -> Option<(f64, f64)> {
        if self.held.is_empty() {
            return None;
        }
        let model = self.model(terms).ok()?;
        let m = self.solve(&model, values, true).ok()?;
        let nb = self.observe.len();
        let (mut chi2, mut sq, mut n) = (0.0, 0.0, 0usize);
        for &i in &self.held {
            for (j, &k) in self.observe.iter().enumerate() {
                let d = self.full_prof.c[i + 1][k] - m[i * nb + j];
                let s = self.full_prof.c_err[i + 1][k];
                chi2 += (d / s) * (d / s);
                sq += d * d;
                n += 1;
            }
        }
        Some((chi2 / n as f64, (sq / n as f64).sqrt()))
    }

    pub(super) fn refit(
        &self,
        on_full: bool,
        terms: &[Term],
        start: Vec<f64>,
        screen: Vec<usize>,
    ) -> Result<Fit, FitError> {
        let model = self.model(terms)?;
        let (d, p) = if on_full {
            (self.full, &self.full_prof)
        } else {
            (&self.train, &self.train_prof)
        };
        let specs = model.param_specs();
        let start: Vec<f64> = start
            .iter()
            .zip(&specs)
            .map(|(&v, s)| v.clamp(s.lower, s.upper))
            .collect();
        let starts = Starts {
            informed: vec![start],
            screen_only: Some(screen),
        };
        fit_with_starts(d, p, &model, &starts, &self.fit)
    }

    pub(super) fn step_record(&self, terms: &[Term], fit: &Fit) -> DiscoveryStep {
        let held = self.held_out(terms, &fit.values());
        DiscoveryStep {
            terms: terms.iter().map(Term::label).collect(),
            added: None,
            chi2_red: fit.chi2_red,
            rmse: fit.rmse,
            aic: fit.aic,
            chi2_red_held_out: held.map(|h| h.0),
            rmse_held_out: held.map(|h| h.1),
            tried: Vec::new(),
            indistinguishable: Vec::new(),
            correlated: Vec::new(),
        }
    }
}
