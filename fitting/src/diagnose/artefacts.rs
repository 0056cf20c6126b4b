//! The measurement-artefact candidates of a diagnosis (boundary bins, time-dependent flow,
//! layering), and the measurement that separates two indistinguishable candidates.

use super::Candidate;
use crate::data::{Dataset, Profiles};
use crate::fit::FitOptions;
use crate::problem::{BoundaryUse, FlowUse, Measurement};
use continuum::Model;

/// The measurement-artefact candidates: name, the changed measurement model, explanation.
pub(super) fn artefact_tries(
    profiles: &Profiles,
    current: &Measurement,
    d_large: f64,
) -> Vec<(String, Measurement, String)> {
    let mut out = Vec::new();
    if current.flow == FlowUse::Mean && profiles.flow_varies_in_time() {
        out.push((
            "spin_up".to_string(),
            Measurement {
                flow: FlowUse::Measured,
                ..*current
            },
            "the misfit comes from the flow changing in time (a spin-up, where the shear rate \
             was still rising, or a drift): use the time-dependent flow, the measured \
             gamma_dot(y, t) instead of its time mean"
                .to_string(),
        ));
    }
    if current.boundary == BoundaryUse::Include && !profiles.boundary_bins().is_empty() {
        out.push((
            "boundary_layer".to_string(),
            Measurement {
                boundary: BoundaryUse::Offsets,
                ..*current
            },
            format!(
                "the misfit sits in the bins flagged as boundary layers (a large sphere cannot \
                 be centred within d_l/2 = {:.2e} m of the base or the free surface): a boundary \
                 layer of the coarse-graining (free offsets of c in the flagged bins; leave \
                 them out of the fit)",
                0.5 * d_large
            ),
        ));
    }
    if !current.layering {
        out.push((
            "layering".to_string(),
            Measurement {
                layering: true,
                ..*current
            },
            format!(
                "the residual oscillates with the large-particle diameter d_l = {d_large:.2e} m: \
                 layering of the bed, resolved by the bins; widen the kernel (bins of one d_l \
                 average it out)"
            ),
        ));
    }
    out
}

/// Runs both fitted candidates under other conditions and says which separates them most.
pub(super) fn separating_measurement(
    dataset: &Dataset,
    profiles: &Profiles,
    a: &Candidate,
    b: &Candidate,
    opts: &FitOptions,
) -> String {
    let (ma, mb) = (&a.model, &b.model);
    let err = {
        let mut e: Vec<f64> = profiles.c_err[1..].concat();
        e.sort_by(f64::total_cmp);
        e[e.len() / 2]
    };
    let t_last = *profiles.times.last().unwrap_or(&0.0) - profiles.times[0];
    let nb = profiles.n_bins();
    let gbar = profiles.gamma_dot.iter().sum::<f64>() / nb as f64;
    let mut conditions: Vec<(String, continuum::Problem, Vec<f64>)> = Vec::new();
    let flow = continuum::FlowProfile {
        height: dataset.height,
        y: profiles.y.clone(),
        gamma_dot: profiles.gamma_dot.clone(),
        temperature: profiles.temperature.clone(),
        diffusivity: None,
        pressure: None,
    };
    let mixture = continuum::Mixture {
        d_small: dataset.d_small,
        d_large: dataset.d_large,
    };
    let times: Vec<f64> = (1..=8).map(|i| t_last * i as f64 / 2.0).collect();
    conditions.push((
        format!("the same run continued to t = {} s", 4.0 * t_last),
        continuum::Problem::new(mixture, flow.clone(), profiles.c[0].clone()),
        times.clone(),
    ));
    for c in [0.2, 0.8] {
        if (c - dataset.c_mean).abs() > 0.1 {
            conditions.push((
                format!("a run started well mixed at c_mean = {c}"),
                continuum::Problem::well_mixed(mixture, flow.clone(), c),
                times.clone(),
            ));
        }
    }
    // A shear rate falling linearly from 1.5 gbar at the base to 0.5 gbar at the surface.
    let mut sheared = flow.clone();
    sheared.gamma_dot = profiles
        .y
        .iter()
        .map(|y| gbar * (1.5 - y / dataset.height))
        .collect();
    conditions.push((
        "a flow whose shear rate falls from 1.5 gbar at the base to 0.5 gbar at the surface".into(),
        continuum::Problem::new(mixture, sheared, profiles.c[0].clone()),
        times,
    ));
    let mut best: Option<(f64, String, f64, f64)> = None;
    for (label, problem, times) in &conditions {
        let run = |m: &Model, p: &[f64]| {
            let p = &p[..m.param_specs().len().min(p.len())];
            continuum::solve_bins(m, p, problem, times, &opts.solver)
                .ok()
                .map(|s| s.c)
        };
        let (Some(ca), Some(cb)) = (run(ma, &a.fit.values()), run(mb, &b.fit.values())) else {
            continue;
        };
        for (i, (ra, rb)) in ca.iter().zip(&cb).enumerate() {
            for (k, (x, y)) in ra.iter().zip(rb).enumerate() {
                let d = (x - y).abs();
                if best.as_ref().is_none_or(|b| d > b.0) {
                    best = Some((d, label.clone(), times[i], profiles.y[k]));
                }
            }
        }
    }
    match best {
        Some((d, label, t, y)) if d > err => format!(
            "`{}` and `{}` fit these data equally well; {label} separates them: they differ by \
             {d:.3} in c at y = {:.2} H, t = {t} s, so a measurement there with c_err below \
             {:.3} tells them apart",
            a.effect,
            b.effect,
            y / dataset.height,
            d / 3.0
        ),
        Some((d, _, _, _)) => format!(
            "`{}` and `{}` fit these data equally well and stay within {d:.1e} in c under every \
             other condition tried (longer run, other compositions, another shear profile), \
             below the present c_err of {err:.3}: as fitted they describe the same physics here; \
             only profiles with c_err well below {d:.1e} could separate them",
            a.effect, b.effect
        ),
        None => format!(
            "`{}` and `{}` fit these data equally well (delta AIC within 2)",
            a.effect, b.effect
        ),
    }
}
