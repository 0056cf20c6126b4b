//! `segflow diagnose DATASET --replica OTHER [--replica ...]`: the automatic diagnosis of
//! independent realisations of one case together ([`fitting::diagnose_replicas`]): the
//! effects selected by all, those selected by some only, and the consensus model's
//! parameters across the realisations.

use super::output::{print_json, table};
use fitting::{Dataset, DiagnoseOptions, ReplicaDiagnosis};

/// The held-out check of the stated errors ([`crate::chute::replicas::held_out_chi2`]) where
/// every realisation has the same rows (times, and bins at the same fractions of its own
/// depth); `None` otherwise.
fn held_out(sets: &[Dataset]) -> Option<Vec<f64>> {
    let first = sets.first()?;
    let same = sets.iter().all(|d| {
        d.rows.len() == first.rows.len()
            && d.rows.iter().zip(&first.rows).all(|(a, b)| {
                (a.t - b.t).abs() <= 1e-6 * b.t.abs().max(1.0)
                    && (a.y / d.height - b.y / first.height).abs() <= 1e-6
            })
    });
    same.then(|| crate::chute::replicas::held_out_chi2(sets))
}

/// Replicas are realisations of one case: the same species, the same number of bins and
/// the same sampling times (each may have its own depth). Anything else is refused with the
/// file and the field that differs, before any fit runs.
pub(crate) fn check_same_case(paths: &[&std::path::Path], sets: &[Dataset]) -> anyhow::Result<()> {
    let (Some(first), Some(p0)) = (sets.first(), paths.first()) else {
        return Ok(());
    };
    let prof0 = first.profiles()?;
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-300);
    for (d, p) in sets.iter().zip(paths).skip(1) {
        let prof = d.profiles()?;
        let differs = |what: &str, a: String, b: String| {
            anyhow::anyhow!(
                "replica {}: {what} is {b}, {a} in {} (replicas must be realisations of one \
                 case: the same species, bins and sampling times)",
                p.display(),
                p0.display()
            )
        };
        for (name, a, b) in [
            ("dataset.toml `d_small`", first.d_small, d.d_small),
            ("dataset.toml `d_large`", first.d_large, d.d_large),
        ] {
            if !close(a, b) {
                return Err(differs(name, format!("{a} m"), format!("{b} m")));
            }
        }
        if prof.n_bins() != prof0.n_bins() {
            return Err(differs(
                "the number of bins (profiles.csv column `y`)",
                prof0.n_bins().to_string(),
                prof.n_bins().to_string(),
            ));
        }
        let moved = prof
            .times
            .iter()
            .zip(&prof0.times)
            .position(|(&a, &b)| (a - b).abs() > 1e-6 * b.abs().max(1.0));
        let sampling = match moved {
            Some(k) => Some((
                format!("t = {} s at time {k}", prof0.times[k]),
                format!("t = {} s", prof.times[k]),
            )),
            None if prof.times.len() != prof0.times.len() => Some((
                format!("{} times", prof0.times.len()),
                format!("{} times", prof.times.len()),
            )),
            None => None,
        };
        if let Some((a, b)) = sampling {
            return Err(differs("the sampling (profiles.csv column `t`)", a, b));
        }
    }
    Ok(())
}

/// Onsets of one realisation, like for like: the DEM's `t_95` of IS (from the dataset's
/// provenance, written by `segflow coarse-grain`), the consensus model's from the 1D solver
/// on the same bins and initial profile (`chute::onset::model_onset`), and the closed-form
/// `t_S` of the consensus fit.
#[derive(Debug, Clone, serde::Serialize)]
pub(crate) struct Onsets {
    dem_t95: Option<f64>,
    dem_t95_err: Option<f64>,
    dem_within_record: Option<bool>,
    model_t95: Option<f64>,
    model_t95_err: Option<f64>,
    model_error: Option<String>,
    t_s: Option<f64>,
    t_s_ci95: Option<[f64; 2]>,
    /// The same on the bins and times the fit compared (`chute::onset::compared_onsets`).
    compared: crate::chute::onset::ComparedOnsets,
}

fn onsets(
    datasets: &[Dataset],
    r: &ReplicaDiagnosis,
    opts: &DiagnoseOptions,
) -> anyhow::Result<Vec<Onsets>> {
    let model = opts.library.model(&r.consensus_effects)?;
    Ok(datasets
        .iter()
        .zip(&r.fits)
        .map(|(d, f)| {
            let prov = |k: &str| d.provenance.as_ref().and_then(|p| p.get(k).cloned());
            let binning = crate::chute::binning::Binning {
                z0: 0.0,
                height: d.height,
                bins: d.profiles().map(|p| p.n_bins()).unwrap_or(0),
                small: vec![0],
                density: Vec::new(),
                tracer_mean: d.c_mean,
                tracer_small: true,
                spheres_per_bin: 0.0,
                solid_volume: 0.0,
                d_small: d.d_small,
                d_large: d.d_large,
                g_normal: 0.0,
            };
            let t_end = d.rows.iter().map(|r| r.t).fold(0.0, f64::max);
            let m = crate::chute::onset::model_onset(
                d,
                &model,
                &f.values(),
                &binning,
                t_end,
                &r.consensus_measurement,
            );
            Onsets {
                dem_t95: prov("onset_t95").and_then(|v| v.as_float()),
                dem_t95_err: prov("onset_t95_err").and_then(|v| v.as_float()),
                dem_within_record: prov("onset_within_record").and_then(|v| v.as_bool()),
                model_t95: m.as_ref().ok().map(|o| o.t95),
                model_t95_err: m.as_ref().ok().map(|o| o.t95_err),
                model_error: m.as_ref().err().map(|e| e.to_string()),
                t_s: f.predictions.t_S.value,
                t_s_ci95: f.predictions.t_S.ci95,
                compared: d.profiles().map_or(
                    crate::chute::onset::ComparedOnsets {
                        dem: None,
                        model: None,
                        bins: 0,
                        times: 0,
                    },
                    |p| crate::chute::onset::compared_onsets(&p, f, true, d.c_mean),
                ),
            }
        })
        .collect())
}

fn onset_report(r: &ReplicaDiagnosis, on: &[Onsets]) -> String {
    let labels = labels(r);
    let mut rows = vec![vec![
        "replica".to_string(),
        "DEM t_95 of IS [s]".into(),
        "consensus model t_95 (1D solver) [s]".into(),
        "model / DEM".into(),
        "closed-form t_S [s] (95 %)".into(),
    ]];
    for (name, o) in labels.iter().zip(on) {
        let dem = match (o.dem_t95, o.dem_t95_err) {
            (Some(t), Some(e)) => format!(
                "{t:.3} +- {e:.3}{}",
                if o.dem_within_record == Some(false) {
                    " (extrapolated)"
                } else {
                    ""
                }
            ),
            _ => "- (not in the dataset)".into(),
        };
        let model = match (o.model_t95, o.model_t95_err, &o.model_error) {
            (Some(t), Some(e), _) => format!("{t:.3} +- {e:.3}"),
            (_, _, Some(e)) => format!("- ({e})"),
            _ => "-".into(),
        };
        let ratio = match (o.model_t95, o.dem_t95) {
            (Some(m), Some(d)) if d > 0.0 => format!("{:.3}", m / d),
            _ => "-".into(),
        };
        let ts = match (o.t_s, o.t_s_ci95) {
            (Some(t), Some([a, b])) => format!("{t:.3} [{a:.3}, {b:.3}]"),
            (Some(t), None) => format!("{t:.3}"),
            _ => "not determined".into(),
        };
        rows.push(vec![name.clone(), dem, model, ratio, ts]);
    }
    let mut cmp = vec![vec![
        "replica".to_string(),
        "DEM t_95 of IS [s]".into(),
        "consensus model t_95 [s]".into(),
        "model / DEM".into(),
    ]];
    let show = |o: &Option<crate::chute::onset::Onset>| {
        o.as_ref().map_or("-".to_string(), |o| {
            format!(
                "{:.3} +- {:.3}{}",
                o.t95,
                o.t95_err,
                if o.within_record {
                    ""
                } else {
                    " (extrapolated)"
                }
            )
        })
    };
    for (name, o) in labels.iter().zip(on) {
        let c = &o.compared;
        let ratio = match (&c.model, &c.dem) {
            (Some(m), Some(d)) if d.t95 > 0.0 => format!("{:.3}", m.t95 / d.t95),
            _ => "-".into(),
        };
        cmp.push(vec![name.clone(), show(&c.dem), show(&c.model), ratio]);
    }
    let (bins, times) = on
        .first()
        .map_or((0, 0), |o| (o.compared.bins, o.compared.times));
    format!(
        "\nonset of segregation, like for like\nover every bin (the DEM's t_95 from every snapshot, the model's from the 1D solver, boundary layers included):\n{}\non the bins and times the fit compared ({bins} bins, {times} profile times, boundary layers left out; both from the profiles):\n{}",
        table(&rows),
        table(&cmp)
    )
}

/// Which covariance gives a fit's standard errors, with the robust one's bandwidths.
pub(crate) fn covariance_line(f: &fitting::Fit) -> String {
    match (f.covariance, f.bandwidths) {
        (fitting::engine::Covariance::Robust, Some(b)) => format!(
            "standard errors from the correlation-robust covariance (each at least the \
             model-based one; bandwidths {:.1} profiles{} x {:.1} bins, residual lag-1 \
             correlation {:.2} in t, {:.2} in y)",
            b.t,
            match f.profile_spacing {
                Some([lo, hi]) if f.evenly_spaced() => format!(" ({:.3} s)", b.t * 0.5 * (lo + hi)),
                Some([lo, hi]) => format!(
                    " (profiles {lo:.3}-{hi:.3} s apart: lags count profiles, not seconds, \
                     approximate where the spacing varies)"
                ),
                None => String::new(),
            },
            b.y,
            b.rho_t,
            b.rho_y
        ),
        _ => format!(
            "standard errors from the model-based covariance (x {:.2})",
            f.cov_scale.sqrt()
        ),
    }
}

fn opt(x: Option<f64>) -> String {
    x.map(|v| format!("{v:.2}")).unwrap_or_else(|| "-".into())
}

/// The folder of `segflow diagnose --replica ... --out DIR`: `diagnosis.json` (the document
/// `--json` prints) and, per realisation K (in the order given), `replica_K/model_start.csv`,
/// `replica_K/model_final.csv` (its own `--auto` diagnosis) and
/// `replica_K/model_consensus.csv` (the consensus model fitted to it), in the columns of
/// [`fitting::export`].
fn write_out(
    dir: &std::path::Path,
    datasets: &[Dataset],
    r: &ReplicaDiagnosis,
    json: &serde_json::Value,
) -> anyhow::Result<()> {
    super::dataout::make_dir(dir)?;
    super::dataout::write_json(&dir.join("diagnosis.json"), json)?;
    for (k, ds) in datasets.iter().enumerate() {
        let sub = dir.join(format!("replica_{k}"));
        super::dataout::make_dir(&sub)?;
        let profiles = ds.profiles()?;
        let run = &r.runs[k];
        super::dataout::write_model(&sub, "model_start.csv", &profiles, &run.history[0].base)?;
        super::dataout::write_model(&sub, "model_final.csv", &profiles, run.final_fit())?;
        if let Some(f) = r.fits.get(k) {
            super::dataout::write_model(&sub, "model_consensus.csv", &profiles, f)?;
        }
    }
    Ok(())
}

/// Runs the replica diagnosis and prints it (JSON with `json`); with `out`, writes the
/// folder of [`write_out`] too.
pub(crate) fn run(
    datasets: &[Dataset],
    model: &continuum::Model,
    opts: &DiagnoseOptions,
    json: bool,
    out: Option<&std::path::Path>,
) -> anyhow::Result<()> {
    let r = fitting::diagnose_replicas(datasets, model, opts)?;
    let held = held_out(datasets);
    let on = onsets(datasets, &r, opts)?;
    let mut v = r.to_json();
    v["held_out_mean_z2"] = serde_json::to_value(&held).unwrap_or_default();
    v["onsets"] = serde_json::to_value(&on).unwrap_or_default();
    if let Some(dir) = out {
        write_out(dir, datasets, &r, &v)?;
    }
    if json {
        return print_json(&v);
    }
    print!("{}", report(&r));
    print!("{}", onset_report(&r, &on));
    match held {
        Some(h) => println!(
            "stated errors against the other realisations (held-out mean z^2 of c per replica, \
             every row after the initial profile; about 1 when the errors are honest): {}",
            h.iter()
                .map(|z| format!("{z:.2}"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        None => println!(
            "held-out check of the errors: not computed (the realisations have different times \
             or bins)"
        ),
    }
    Ok(())
}

/// The realisations' names in the tables: the dataset names, numbered where they repeat (the
/// replicas of one case share its name).
fn labels(r: &ReplicaDiagnosis) -> Vec<String> {
    let unique = r
        .datasets
        .iter()
        .enumerate()
        .all(|(i, a)| !r.datasets[..i].contains(a));
    r.datasets
        .iter()
        .enumerate()
        .map(|(i, n)| {
            if unique {
                n.clone()
            } else {
                format!("{i}: {n}")
            }
        })
        .collect()
}

/// The readable report of a replica diagnosis.
pub(crate) fn report(r: &ReplicaDiagnosis) -> String {
    let mut out = format!(
        "replica diagnosis of {} realisations: {}\n\n",
        r.datasets.len(),
        r.datasets.join(", ")
    );
    let mut rows = vec![vec![
        "replica".to_string(),
        "selected (in order)".into(),
        "chi2_red".into(),
        "RMSE".into(),
        "verdict".into(),
    ]];
    let labels = labels(r);
    for (name, run) in labels.iter().zip(&r.runs) {
        let f = run.final_fit();
        rows.push(vec![
            name.clone(),
            fitting::replicas::selected(run).join(", "),
            format!("{:.3}", f.chi2_red),
            format!("{:.4}", f.rmse),
            run.last().verdict.as_str().to_string(),
        ]);
    }
    out.push_str(&table(&rows));
    out.push_str(&format!(
        "\nselected by all: {}\n",
        if r.selected_by_all.is_empty() {
            "none".to_string()
        } else {
            r.selected_by_all.join(", ")
        }
    ));
    let n = r.datasets.len();
    let counted = |v: &[(String, usize)]| -> String {
        let v: Vec<String> = v.iter().map(|(e, k)| format!("{e} ({k} of {n})")).collect();
        v.join(", ")
    };
    if r.selected_by_some.is_empty() {
        // nothing disputed: the joint round had nothing to join, flag or resolve
        out.push_str("selected by some only: none\n");
    } else {
        out.push_str(&format!(
            "selected by some only (tried again on the consensus, below): {}\n",
            counted(&r.selected_by_some)
        ));
        for j in &r.joined {
            let d: Vec<String> = j.delta_aic.iter().map(|d| format!("{d:.1}")).collect();
            let how = if j.pooled.accepted_by == n {
                format!("accepted on it by all {n}")
            } else {
                format!(
                    "accepted on it by {} of {n} alone, supported by the pooled evidence",
                    j.pooled.accepted_by
                )
            };
            out.push_str(&format!(
                "joined the consensus: {} ({how}; delta AIC {}, pooled {})\n",
                j.name,
                d.join(", "),
                pooled(&j.pooled)
            ));
        }
        for p in &r.not_joined {
            let d: Vec<String> = p.delta_aic_each.iter().map(|d| format!("{d:.1}")).collect();
            out.push_str(&format!(
                "not joined: {} (accepted on the consensus by {} of {n} alone; delta AIC {}, \
                 pooled {}, without the strongest {:.1}: {})\n",
                p.name,
                p.accepted_by,
                d.join(", "),
                pooled(p),
                p.delta_aic_without_strongest,
                if p.supported {
                    "supported"
                } else {
                    "not supported"
                }
            ));
        }
        out.push_str(&format!(
            "on the consensus, accepted by some only without the pooled evidence (not \
             reproducible): {}\n",
            if r.flagged.is_empty() {
                "none".to_string()
            } else {
                counted(&r.flagged)
            }
        ));
        if !r.resolved.is_empty() {
            out.push_str(&format!(
                "on the consensus, accepted by none: {}\n",
                r.resolved.join(", ")
            ));
        }
    }
    out.push_str(&format!(
        "consensus model `{}`, flow {:?}, boundary bins {:?}, layering {}\n\n",
        r.consensus_effects.join(" + "),
        r.consensus_measurement.flow,
        r.consensus_measurement.boundary,
        r.consensus_measurement.layering
    ));
    for x in &r.restarted {
        out.push_str(&format!(
            "{}'s consensus fit refitted from the optimum of {}: chi2 {:.1} -> {:.1} (a parameter \
             disagreed, and a lower minimum of the same model was found)\n",
            labels[x.replica], labels[x.from], x.chi2[0], x.chi2[1]
        ));
    }
    if !r.restarted.is_empty() {
        out.push('\n');
    }
    let mut head = vec!["parameter".to_string()];
    head.extend(labels.iter().cloned());
    head.extend([
        "max |z|".into(),
        "max |z| model-based".into(),
        "spread".into(),
        "p / Holm".into(),
        "agree".into(),
    ]);
    let mut rows = vec![head];
    for (i, a) in r.agreement.iter().enumerate() {
        let mut row = vec![a.name.clone()];
        for (k, (v, s)) in a.values.iter().zip(&a.std_errs).enumerate() {
            let param = r.fits.get(k).and_then(|f| f.params.get(i));
            row.push(match (s, param.and_then(|p| p.std_err_model)) {
                (Some(s), Some(m)) => format!("{v:.4} +- {s:.4} (model-based {m:.4})"),
                (Some(s), None) => format!("{v:.4} +- {s:.4}"),
                (None, _) => match param.and_then(|p| p.at_bound) {
                    Some(fitting::engine::Bound::Lower) => format!("{v:.4} (at its lower bound)"),
                    Some(fitting::engine::Bound::Upper) => format!("{v:.4} (at its upper bound)"),
                    None => format!("{v:.4} (no error)"),
                },
            });
        }
        row.push(opt(a.max_abs_z));
        row.push(opt(a.max_abs_z_model));
        row.push(opt(a.spread_ratio));
        row.push(match (a.p_value, a.p_adjusted) {
            (Some(p), Some(q)) => format!("{} / {}", p_text(p), p_text(q)),
            _ => "-".into(),
        });
        row.push(format!(
            "{}{}{}",
            if a.agrees { "yes" } else { "no" },
            if a.p_value.is_none() {
                " (undetermined)"
            } else if a.bound_pairs.is_empty() {
                ""
            } else {
                " (bound pairs tested)"
            },
            if a.pairs_within_95 {
                ""
            } else {
                "; a pair beyond 95 %"
            }
        ));
        rows.push(row);
    }
    rows.push({
        let mut row = vec!["chi2_red / RMSE".to_string()];
        row.extend(
            r.fits
                .iter()
                .map(|f| format!("{:.3} / {:.4}", f.chi2_red, f.rmse)),
        );
        row.extend(["".into(), "".into(), "".into(), "".into(), "".into()]);
        row
    });
    out.push_str(&table(&rows));
    for (name, f) in labels.iter().zip(&r.fits) {
        out.push_str(&format!("{name}: {}\n", covariance_line(f)));
    }
    out.push_str(&format!(
        "\nreproducible: {} (yes requires that no candidate is accepted on the consensus by \
         some realisations only without the support of the pooled evidence, and that every \
         parameter is consistent across the realisations: Cochran's Q of its estimates on \
         their stated errors, and the bound pairs, at 5 % family-wise over the parameters, \
         Holm; |z| on the log for log-scaled parameters)\n",
        if r.reproducible { "yes" } else { "no" }
    ));
    out
}

/// A p-value in the report: three significant digits, or an upper bound below 1e-4.
fn p_text(p: f64) -> String {
    if p < 1e-4 {
        "<1e-4".to_string()
    } else {
        format!("{p:.3}")
    }
}

/// The pooled evidence of a candidate: `delta AIC` and p over the replicas.
fn pooled(p: &fitting::replicas::Pooled) -> String {
    format!(
        "delta AIC {:.1}{}",
        p.delta_aic,
        p.p_value
            .map(|q| format!(", p {}", p_text(q)))
            .unwrap_or_default()
    )
}
