//! `segflow diagnose`: where the model fails and which effect is missing.
//!
//! `segflow diagnose DATASET [--effects ...] [--auto] [--discover] [--json] [--plots DIR]
//! [--out DIR]` (`--out`: the folder of [`super::dataout::write_diagnosis`] and its pictures). The JSON
//! document has the keys `base`, `candidates` (best first, each with `effect`, `delta_aic`,
//! `p_value`, `chi2_red`, `params`), `indistinguishable`, `regions`, `verdict`, `suggested`,
//! and with `--auto` also `steps` (`effects`, `chi2_red`, `rmse`) and `final`; see
//! [`fitting::Diagnosis::to_json`] and [`fitting::AutoDiagnosis::to_json`].

use super::dataout::{DiagnosisModels, write_diagnosis};
use super::fit::{fit_report, load_dataset, model_of};
use super::output::{print_json, table};
use anyhow::Context;
use clap::Args;
use fitting::{Dataset, DiagnoseOptions, Diagnosis};
use std::path::PathBuf;

/// Arguments of `segflow diagnose`.
#[derive(Debug, Args)]
pub struct DiagnoseArgs {
    /// The dataset: a folder with `dataset.toml` and the profile CSV, or the toml itself.
    pub dataset: PathBuf,
    /// The model to start from, comma-separated effects (`linear` is the base model).
    #[arg(long, value_delimiter = ',', default_value = "linear")]
    pub effects: Vec<String>,
    /// Add the best accepted effect and diagnose again until the verdict is `adequate` or
    /// `unexplained`, showing the error history.
    #[arg(long)]
    pub auto: bool,
    /// Print one JSON document instead of tables.
    #[arg(long)]
    pub json: bool,
    /// Write pictures (profiles.svg, residuals.svg, and with --auto residuals_start.svg and
    /// history.svg) into DIR.
    #[arg(long, value_name = "DIR")]
    pub plots: Option<PathBuf>,
    /// Write the results into DIR: diagnosis.json, the models against the data as CSV
    /// (model_start.csv, model_final.csv with --auto, model_discovered.csv with --discover;
    /// units in the column names) and the pictures in DIR/plots.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Then search the term library for what the (final) model misses, as
    /// `segflow discover` does; JSON key `discovery`.
    #[arg(long)]
    pub discover: bool,
    /// No progress lines on stderr (shown after a few seconds otherwise).
    #[arg(long)]
    pub quiet: bool,
    /// Another realisation of the same case (repeatable): diagnose all together with
    /// `--auto`, report the effects selected by all and those selected by some, and whether
    /// the consensus model's parameters agree across the realisations.
    #[arg(long = "replica", value_name = "DATASET")]
    pub replicas: Vec<PathBuf>,
    /// The evidence a candidate is accepted by (both are reported): every value counted as
    /// independent, or the likelihood ratio scaled by the variance inflation of correlated
    /// values (docs/fitting.md, "Evidence with correlated residuals"); `auto` scales where
    /// the correlation is measured on the noise alone (with `--replica`: each realisation
    /// against the others) and counts independent otherwise.
    #[arg(long, value_enum, default_value_t = EvidenceArg::Independent)]
    pub evidence: EvidenceArg,
    /// How the model meets the measurement (the start of the diagnosis).
    #[command(flatten)]
    pub measurement: super::fit::MeasurementArgs,
}

/// `--evidence`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum EvidenceArg {
    /// Scaled where the noise alone is known (replicas), else independent.
    Auto,
    /// Every value counted as independent with its stated error.
    Independent,
    /// The likelihood ratio divided by the variance inflation of correlated residuals.
    Scaled,
}

impl From<EvidenceArg> for fitting::evidence::EvidenceRule {
    fn from(a: EvidenceArg) -> Self {
        match a {
            EvidenceArg::Auto => fitting::evidence::EvidenceRule::Auto,
            EvidenceArg::Independent => fitting::evidence::EvidenceRule::Independent,
            EvidenceArg::Scaled => fitting::evidence::EvidenceRule::Scaled,
        }
    }
}

/// Runs `segflow diagnose`.
pub fn run(args: DiagnoseArgs) -> anyhow::Result<()> {
    let ds = load_dataset(&args.dataset)?;
    let mut opts = DiagnoseOptions {
        library: args.measurement.library(),
        refuse_unidentified: true,
        evidence: args.evidence.into(),
        ..DiagnoseOptions::default()
    };
    opts.fit.measurement = args.measurement.measurement();
    opts.fit.progress = crate::framework::progress::observer("diagnose", args.quiet);
    let model = model_of(&args.effects, &opts.library)?;
    let ctx = || format!("diagnosing dataset {}", args.dataset.display());
    let profiles = ds.profiles().with_context(ctx)?;
    if let Some(line) =
        super::resources::dataset_estimate(&ds, &model, 1 + opts.library.names().len())
    {
        eprintln!("{line}");
    }
    if !args.replicas.is_empty() {
        let mut all = vec![ds];
        for p in &args.replicas {
            all.push(load_dataset(p)?);
        }
        let paths: Vec<&std::path::Path> = std::iter::once(args.dataset.as_path())
            .chain(args.replicas.iter().map(|p| p.as_path()))
            .collect();
        super::replicas::check_same_case(&paths, &all)?;
        return super::replicas::run(&all, &model, &opts, args.json, args.out.as_deref())
            .with_context(ctx);
    }
    if args.auto {
        let auto = fitting::diagnose_auto(&ds, &model, &opts).with_context(ctx)?;
        let plots = args
            .plots
            .clone()
            .or(args.out.as_ref().map(|d| d.join("plots")));
        if let Some(dir) = &plots {
            fitting::plot::write_plots(dir, &profiles, ds.height, auto.last(), Some(&auto))
                .with_context(|| format!("writing pictures into {}", dir.display()))?;
        }
        let discovery = if args.discover {
            let last = model_of(&auto.final_fit().effects, &opts.library)?;
            // The measurement the diagnosis ended with (flags, plus accepted artefacts).
            let fit = fitting::FitOptions {
                measurement: auto.final_fit().measurement,
                ..opts.fit.clone()
            };
            Some(super::discover::run_default(&ds, &last, &fit)?)
        } else {
            None
        };
        let mut v = auto.to_json();
        if let Some(x) = &discovery {
            v["discovery"] = x.to_json();
        }
        if let Some(dir) = &args.out {
            let models = DiagnosisModels {
                start: &auto.history[0].base,
                final_fit: Some(auto.final_fit()),
                suggested: None,
                discovered: discovery.as_ref().and_then(|x| x.final_fit.as_ref()),
            };
            write_diagnosis(dir, &profiles, &v, &models)?;
        }
        if args.json {
            return print_json(&v);
        }
        for (i, d) in auto.history.iter().enumerate() {
            println!("=== step {i}: model `{}`", d.base.effects.join(" + "));
            print!("{}", diagnosis_report(&ds, d));
            println!();
        }
        println!("error history");
        let mut rows = vec![vec![
            "step".to_string(),
            "model".into(),
            "chi2_red".into(),
            "RMSE".into(),
            "AIC".into(),
        ]];
        for (i, s) in auto.steps.iter().enumerate() {
            rows.push(vec![
                i.to_string(),
                s.effects.join(" + "),
                format!("{:.4}", s.chi2_red),
                format!("{:.5}", s.rmse),
                format!("{:.1}", s.aic),
            ]);
        }
        print!("{}", table(&rows));
        println!("\nfinal verdict: {}", auto.last().summary);
        if let Some(x) = &discovery {
            print!("\n{}", super::discover::report(x));
        }
        return Ok(());
    }
    let d = fitting::diagnose(&ds, &model, &opts).with_context(ctx)?;
    let plots = args
        .plots
        .clone()
        .or(args.out.as_ref().map(|d| d.join("plots")));
    if let Some(dir) = &plots {
        fitting::plot::write_plots(dir, &profiles, ds.height, &d, None)
            .with_context(|| format!("writing pictures into {}", dir.display()))?;
    }
    let discovery = if args.discover {
        Some(super::discover::run_default(&ds, &model, &opts.fit)?)
    } else {
        None
    };
    let mut v = d.to_json();
    if let Some(x) = &discovery {
        v["discovery"] = x.to_json();
    }
    if let Some(dir) = &args.out {
        let models = DiagnosisModels {
            start: &d.base,
            final_fit: None,
            suggested: d.candidates.iter().find(|c| c.accepted).map(|c| &c.fit),
            discovered: discovery.as_ref().and_then(|x| x.final_fit.as_ref()),
        };
        write_diagnosis(dir, &profiles, &v, &models)?;
    }
    if args.json {
        return print_json(&v);
    }
    print!("{}", diagnosis_report(&ds, &d));
    if let Some(x) = &discovery {
        print!("\n{}", super::discover::report(x));
    }
    Ok(())
}

/// The readable report of one diagnosis.
fn diagnosis_report(ds: &Dataset, d: &Diagnosis) -> String {
    let mut out = fit_report(ds, &d.base);
    let r = &d.residuals;
    out.push_str("\nwhere it fails (residuals in units of c_err, data - model)\n");
    if r.regions.is_empty() {
        out.push_str("  no systematic region\n");
    }
    for reg in &r.regions {
        out.push_str(&format!("  - {}\n", reg.text));
    }
    out.push_str(&format!(
        "  runs test along y: {} runs, {:.1} expected, z = {:+.2}, p = {:.2e} (lag-1 autocorrelation {:+.2})\n",
        r.runs_y.runs, r.runs_y.expected, r.runs_y.z, r.runs_y.p_value, r.runs_y.lag1_autocorrelation
    ));
    out.push_str(&format!(
        "  runs test along t: {} runs, {:.1} expected, z = {:+.2}, p = {:.2e} (lag-1 autocorrelation {:+.2})\n",
        r.runs_t.runs, r.runs_t.expected, r.runs_t.z, r.runs_t.p_value, r.runs_t.lag1_autocorrelation
    ));
    let corr: Vec<String> = r
        .correlations
        .iter()
        .map(|c| match (c.r, c.p_value) {
            (Some(v), Some(p)) => format!("{} {v:+.2} (p {p:.1e})", c.with),
            _ => format!("{} - (constant)", c.with),
        })
        .collect();
    out.push_str(&format!("  correlation with {}\n", corr.join(", ")));
    out.push_str(&format!(
        "  prediction {} [0, 1] (c from {:.4} to {:.4})\n",
        if d.base.leaves_unit_interval {
            "leaves"
        } else {
            "stays in"
        },
        d.base.min_c,
        d.base.max_c
    ));
    out.push_str(&format!(
        "\ncandidate effects (best first; accepted: delta AIC <= -10 and p < 0.001 where defined; \
         evidence: {})\n",
        d.evidence.as_str()
    ));
    let mut rows = vec![vec![
        "effect".to_string(),
        "delta AIC".into(),
        "LR p".into(),
        "the other evidence: delta AIC (LR / s)".into(),
        "chi2_red".into(),
        "RMSE".into(),
        "accepted".into(),
        "t_S [s] (its own)".into(),
        "estimates".into(),
    ]];
    for c in &d.candidates {
        let est: Vec<String> = c
            .fit
            .params
            .iter()
            .map(|p| format!("{} = {:.4}", p.name, p.value))
            .collect();
        rows.push(vec![
            c.effect.clone(),
            if c.fit.refined {
                format!("{:.1}", c.delta_aic)
            } else {
                format!("<= {:.1} *", c.delta_aic)
            },
            c.p_value
                .map(|p| format!("{p:.2e}"))
                .unwrap_or_else(|| "-".into()),
            {
                // The evidence the rule did not use: scaled beside independent, and back.
                let e = &c.evidence;
                let other = if c.scaled {
                    e.delta_aic_independent
                } else {
                    e.delta_aic
                };
                format!("{other:.1} (/ {:.2})", e.scale)
            },
            format!("{:.4}", c.fit.chi2_red),
            format!("{:.5}", c.fit.rmse),
            if c.accepted {
                "yes"
            } else if c.refused.is_some() {
                "refused"
            } else {
                "no"
            }
            .into(),
            c.fit
                .predictions
                .t_S
                .value
                .map(|t| format!("{t:.4}"))
                .unwrap_or_else(|| "-".into()),
            est.join(", "),
        ]);
    }
    out.push_str(&table(&rows));
    if d.candidates.iter().any(|c| !c.fit.refined) {
        out.push_str(
            "  * not refined on the full model: its statistics are at the coarse minimum, and \
             delta AIC there is an upper bound (refining can only lower it) too high to \
             compete with the best\n",
        );
    }
    for c in &d.candidates {
        out.push_str(&format!("  {}: {}\n", c.effect, c.explanation));
    }
    for c in &d.candidates {
        if let Some(why) = &c.refused {
            out.push_str(&format!("  (refused: {}: {why})\n", c.effect));
        }
    }
    for (name, why) in &d.skipped {
        out.push_str(&format!("  (not tried: {name}: {why})\n"));
    }
    if !d.indistinguishable.is_empty() {
        out.push_str(&format!(
            "\nindistinguishable (within 2 AIC of the best): {}\n",
            d.indistinguishable.join(", ")
        ));
        for s in &d.distinguish {
            out.push_str(&format!("  - {s}\n"));
        }
    }
    out.push_str(&format!("\nverdict: {}\n", d.summary));
    out
}
