//! Data out: a fitted model's profile and residuals as CSV, for notebooks and other plotting
//! tools (docs/fitting.md, "Data out").
//!
//! One row per compared bin and fitted time, with the unit of each column in its name (no
//! suffix: dimensionless, as `c` is a volume fraction):
//!
//! ```text
//! t_s,y_m,c,c_err,c_model,residual,residual_over_c_err,model
//! 6,0.00075,0.5612,0.015,0.5570,0.0042,0.28,linear+asymmetric
//! ```
//!
//! `t_s` is the time of the profile [s], `y_m` the bin centre above the base [m], `c` and
//! `c_err` the data, `c_model` what the fitted model (with its measurement terms) gives for that
//! bin, `residual = c - c_model` (in c) and `residual_over_c_err` the same in units of `c_err`
//! (the residual map's colour), `model` the model's effects joined by `+`. Bins the fit left out
//! (boundary layers) and the initial profile have no row.

use crate::data::{DataError, Profiles, write_atomic};
use crate::fit::Fit;
use std::fmt::Write as _;
use std::path::Path;

/// The header line of a model CSV.
pub const MODEL_CSV_HEADER: &str = "t_s,y_m,c,c_err,c_model,residual,residual_over_c_err,model";

/// The model CSV text of `fit` against the full gridded `profiles` of its dataset.
pub fn model_csv(profiles: &Profiles, fit: &Fit) -> String {
    let mut s = String::with_capacity(64 * fit.model.len() * fit.observed_bins.len() + 80);
    s.push_str(MODEL_CSV_HEADER);
    s.push('\n');
    // Effect names and term-file names never hold a comma or a quote; a `+` joins them.
    let model: String = fit
        .effects
        .join("+")
        .chars()
        .map(|c| if c == ',' || c == '"' { '_' } else { c })
        .collect();
    for (i, row) in fit.model.iter().enumerate() {
        let t = profiles.times[i + 1];
        for (&k, &m) in fit.observed_bins.iter().zip(row) {
            let (c, e) = (profiles.c[i + 1][k], profiles.c_err[i + 1][k]);
            // `{}` prints the shortest text that reads back to the same f64.
            let _ = writeln!(
                s,
                "{t},{},{c},{e},{m},{},{},{model}",
                profiles.y[k],
                c - m,
                (c - m) / e
            );
        }
    }
    s
}

/// Writes the model CSV of `fit` to `path` (atomically).
pub fn write_model_csv(path: &Path, profiles: &Profiles, fit: &Fit) -> Result<(), DataError> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|source| DataError::Write {
            path: dir.to_path_buf(),
            source,
        })?;
    }
    write_atomic(path, model_csv(profiles, fit).as_bytes())
}
