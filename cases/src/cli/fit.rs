//! `segflow fit`: fit the continuum model to a dataset.
//!
//! `segflow fit DATASET [--effects linear,asymmetric,...] [--json] [--out DIR]`. DATASET is the
//! folder or its `dataset.toml`; `--out` writes the folder of [`super::dataout::write_fit`]. The JSON document has the keys `effects`, `params` (each with `value`,
//! `std_err`, `ci95`), `chi2`, `chi2_red`, `rmse`, `aic`, `bic` and `predictions` (`t_S`,
//! `f_crit`, `L_crit`), see [`fitting::Fit::to_json`].

use super::UsageError;
use super::output::{print_json, table};
use anyhow::Context;
use clap::Args;
use fitting::{Dataset, Fit, FitOptions, Library};
use std::path::{Path, PathBuf};

/// Arguments of `segflow fit`.
#[derive(Debug, Args)]
pub struct FitArgs {
    /// The dataset: a folder with `dataset.toml` and the profile CSV, or the toml itself.
    pub dataset: PathBuf,
    /// The model's effects, comma-separated: `linear` (the base model) or any of asymmetric,
    /// saturation, local_shear_diffusion, local_shear_segregation, mixture_diffusion,
    /// diffusion_scale, thermal_diffusion, or a term file (*.toml) of `segflow discover`.
    #[arg(long, value_delimiter = ',', default_value = "linear")]
    pub effects: Vec<String>,
    /// Print one JSON document instead of tables.
    #[arg(long)]
    pub json: bool,
    /// No progress lines on stderr (shown after a few seconds otherwise).
    #[arg(long)]
    pub quiet: bool,
    /// Also write into DIR: fit.json, model_fit.csv (the model against the data and the
    /// residuals, units in the column names) and plots/profiles.svg, plots/residuals.svg.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// How the model meets the measurement.
    #[command(flatten)]
    pub measurement: MeasurementArgs,
}

/// The measurement model of a fit (docs/fitting.md, "Measurement model").
#[derive(Debug, Clone, clap::Args)]
pub struct MeasurementArgs {
    /// The flow the model sees: the time mean of each bin's `gamma_dot` (and `T`), or the
    /// measured profiles as a function of time.
    #[arg(long, value_enum, default_value = "mean")]
    pub flow: FlowArg,
    /// Bins flagged by the `boundary` column: left out, compared, or compared with free
    /// offsets.
    #[arg(long, value_enum, default_value = "exclude")]
    pub boundary: BoundaryArg,
    /// Add the layering term at the large diameter.
    #[arg(long)]
    pub layering: bool,
    /// Candidate library: the standard effects, or with the literature's forms
    /// (fan_schlick, pressure_scaling, jones_quadratic, and measured_diffusion where the
    /// dataset has D_msd).
    #[arg(long, value_enum, default_value = "standard")]
    pub library: LibraryArg,
}

/// `--flow`.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum FlowArg {
    /// Time mean.
    Mean,
    /// Measured, time-dependent.
    Measured,
}

/// `--boundary`.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum BoundaryArg {
    /// Left out.
    Exclude,
    /// Compared.
    Include,
    /// Compared with free offsets.
    Offsets,
}

/// `--library`.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum LibraryArg {
    /// The standard library.
    Standard,
    /// With fan_schlick, pressure_scaling, jones_quadratic and measured_diffusion.
    Literature,
}

impl MeasurementArgs {
    /// The fitting crate's measurement model.
    pub fn measurement(&self) -> fitting::Measurement {
        fitting::Measurement {
            flow: match self.flow {
                FlowArg::Mean => fitting::FlowUse::Mean,
                FlowArg::Measured => fitting::FlowUse::Measured,
            },
            boundary: match self.boundary {
                BoundaryArg::Exclude => fitting::BoundaryUse::Exclude,
                BoundaryArg::Include => fitting::BoundaryUse::Include,
                BoundaryArg::Offsets => fitting::BoundaryUse::Offsets,
            },
            layering: self.layering,
            ..fitting::Measurement::default()
        }
    }

    /// The candidate library.
    pub fn library(&self) -> Library {
        match self.library {
            LibraryArg::Standard => Library::standard(),
            LibraryArg::Literature => Library::literature_measured(),
        }
    }
}

/// Loads a dataset with the file named in the error.
pub(crate) fn load_dataset(path: &Path) -> anyhow::Result<Dataset> {
    Dataset::load(path).with_context(|| format!("loading dataset {}", path.display()))
}

/// The model of `--effects`; an unknown name is a usage error naming the valid ones.
pub(crate) fn model_of(effects: &[String], library: &Library) -> anyhow::Result<continuum::Model> {
    let names: Vec<String> = effects
        .iter()
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .collect();
    // A name ending in `.toml` is a term file of `segflow discover`.
    super::discover::model_with_term_files(&names, library, None)
        .map_err(|e| UsageError(format!("--effects: {e}")).into())
}

/// Runs `segflow fit`.
pub fn run(args: FitArgs) -> anyhow::Result<()> {
    let ds = load_dataset(&args.dataset)?;
    let model = model_of(&args.effects, &args.measurement.library())?;
    if let Some(line) = super::resources::dataset_estimate(&ds, &model, 1) {
        eprintln!("{line}");
    }
    let opts = FitOptions {
        measurement: args.measurement.measurement(),
        progress: crate::framework::progress::observer("fit", args.quiet),
        ..FitOptions::default()
    };
    let fit = fitting::fit_model(&ds, &model, &opts)
        .with_context(|| format!("fitting dataset {}", args.dataset.display()))?;
    if let Some(dir) = &args.out {
        let profiles = ds
            .profiles()
            .with_context(|| format!("fitting dataset {}", args.dataset.display()))?;
        super::dataout::write_fit(dir, &profiles, ds.height, &fit)?;
    }
    if args.json {
        return print_json(&fit.to_json());
    }
    print!("{}", fit_report(&ds, &fit));
    Ok(())
}

fn num(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else if x.abs() >= 1e4 || x.abs() < 1e-3 {
        format!("{x:.4e}")
    } else {
        format!("{x:.5}")
    }
}

fn opt(x: Option<f64>) -> String {
    x.map(num).unwrap_or_else(|| "-".into())
}

fn interval(ci: Option<[f64; 2]>) -> String {
    ci.map(|[a, b]| format!("[{}, {}]", num(a), num(b)))
        .unwrap_or_else(|| "-".into())
}

/// The readable report of a fit: estimates, goodness of fit, predictions, correlations.
pub(crate) fn fit_report(ds: &Dataset, fit: &Fit) -> String {
    let mut out = String::new();
    out.push_str(&format!(
        "dataset {}: {} fitted values, model `{}` ({} parameters)\n\n",
        ds.name,
        fit.n_points,
        fit.effects.join(" + "),
        fit.n_params
    ));
    let mut rows = vec![vec![
        "parameter".to_string(),
        "value".into(),
        "std_err".into(),
        "95% interval".into(),
        "note".into(),
    ]];
    for p in &fit.params {
        let note = match (p.at_bound, p.undetermined) {
            (Some(b), _) => format!(
                "at its {} bound: no interval",
                format!("{b:?}").to_lowercase()
            ),
            (None, true) => "not determined by the data".into(),
            _ if p.log_scale => "log scale".into(),
            _ => String::new(),
        };
        rows.push(vec![
            p.name.clone(),
            num(p.value),
            opt(p.std_err),
            interval(p.ci95),
            note,
        ]);
    }
    out.push_str(&table(&rows));
    out.push_str(&format!(
        "\nchi2 {}  chi2_red {}  (p = {:.3e})  RMSE {}  AIC {}  BIC {}\n",
        num(fit.chi2),
        num(fit.chi2_red),
        fit.chi2_p_value,
        num(fit.rmse),
        num(fit.aic),
        num(fit.bic)
    ));
    if fit.covariance == fitting::engine::Covariance::Robust {
        out.push_str(&super::replicas::covariance_line(fit));
        out.push('\n');
    } else if fit.cov_scale > 1.0 {
        out.push_str(&format!(
            "standard errors scaled by sqrt(chi2_red) = {:.3} (the model misfits)\n",
            fit.cov_scale.sqrt()
        ));
    }
    if fit.leaves_unit_interval {
        out.push_str(&format!(
            "the fitted profile leaves [0, 1]: c from {:.4} to {:.4}\n",
            fit.min_c, fit.max_c
        ));
    }
    let pr = &fit.predictions;
    let cf = pr.closed_form.as_ref();
    let mut rows = vec![vec![
        "prediction (fitted model)".to_string(),
        "value".into(),
        "std_err".into(),
        "95% interval".into(),
        "closed form (eqs. 4.8, 4.9)".into(),
        "its 95% interval".into(),
    ]];
    let undetermined = || "not determined by these data".to_string();
    for (name, p, c) in [
        ("t_S [s]", &pr.t_S, cf.map(|c| &c.t_S)),
        ("f_crit [1/s]", &pr.f_crit, cf.map(|c| &c.f_crit)),
        (
            if pr.l_crit_from == "vx" {
                "L_crit [m] (from vx)"
            } else {
                "L_crit [m] (from H)"
            },
            &pr.L_crit,
            cf.map(|c| &c.L_crit),
        ),
    ] {
        rows.push(vec![
            name.to_string(),
            p.value.map(num).unwrap_or_else(undetermined),
            opt(p.std_err),
            interval(p.ci95),
            match c {
                Some(c) => c.value.map(num).unwrap_or_else(undetermined),
                None => "does not apply to this model".into(),
            },
            c.map(|c| interval(c.ci95)).unwrap_or_else(|| "-".into()),
        ]);
    }
    out.push('\n');
    out.push_str(&table(&rows));
    out.push_str(
        "t_S = R1 / v_S, v_S the fitted model's mean sinking velocity of the small species in \
         the well-mixed state (from its discretised flux); f_crit = 1 / t_S; L_crit = U_avg t_S\n",
    );
    if fit.params.len() > 1 {
        out.push_str("\ncorrelation of the estimates\n");
        let mut rows = vec![
            std::iter::once(String::new())
                .chain(fit.params.iter().map(|p| p.name.clone()))
                .collect::<Vec<_>>(),
        ];
        for (i, p) in fit.params.iter().enumerate() {
            let mut row = vec![p.name.clone()];
            row.extend(
                fit.correlation[i]
                    .iter()
                    .map(|c| c.map(|v| format!("{v:+.3}")).unwrap_or_else(|| "-".into())),
            );
            rows.push(row);
        }
        out.push_str(&table(&rows));
    }
    out
}
