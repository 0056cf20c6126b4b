//! The finite chute's deposit against another: a measured distribution read from a CSV
//! (`compare.measured`, [`read_measured`]) and the two-sample K-S tests of the summary
//! ([`ks_tests`]): DEM species against each other, replica against replica, DEM against the
//! measurement.

use super::analyse::{AnalysisError, bin_centres};
use super::case::FiniteChuteCase;
use super::record::Recorder;
use fitting::stats::{KsMethod, ks_two_sample};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A two-sample K-S comparison.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct KsResult {
    /// What was compared.
    pub what: String,
    /// The statistic `k` (`D`).
    pub k: f64,
    /// The p value.
    pub p: f64,
}

/// Samples at the bin centres with the given counts (a binned distribution as a sample).
fn binned_sample(centres: &[f64], counts: &[u64]) -> Vec<f64> {
    centres
        .iter()
        .zip(counts)
        .flat_map(|(&x, &c)| std::iter::repeat_n(x, c as usize))
        .collect()
}

/// One measured species' distribution (`compare.measured`).
#[derive(Debug, Clone, PartialEq)]
pub struct MeasuredSpecies {
    /// Index of the species in the case.
    pub species: usize,
    /// Mass fraction per bin (bin 1 first) [%].
    pub fraction: Vec<f64>,
    /// Its standard error per bin [%], from a `NAME_err` column (`None`: not given).
    pub err: Option<Vec<f64>>,
}

/// Reads a measured distribution: CSV with a header `bin,NAME,...` (species names of the
/// case, each optionally followed anywhere by `NAME_err`, its standard error), one row per
/// bin (1-based, the source's numbering), mass fractions in %.
pub fn read_measured(
    case: &FiniteChuteCase,
    path: &Path,
) -> Result<Vec<MeasuredSpecies>, AnalysisError> {
    let bad = |line: usize, reason: String| AnalysisError::Measured {
        path: path.to_path_buf(),
        line,
        reason,
    };
    let text = std::fs::read_to_string(path).map_err(|e| bad(0, e.to_string()))?;
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.starts_with('#'));
    let (hl, header) = lines.next().ok_or_else(|| bad(0, "empty file".into()))?;
    let cols: Vec<&str> = header.split(',').map(str::trim).collect();
    if cols.first() != Some(&"bin") || cols.len() < 2 {
        return Err(bad(
            hl + 1,
            "header must be `bin,SPECIES,...` (species names of the case, optionally `SPECIES_err`)"
                .into(),
        ));
    }
    // (species, is the error column) of every value column
    let mut which = Vec::new();
    for c in &cols[1..] {
        let (name, is_err) = match c.strip_suffix("_err") {
            Some(n) if case.species.iter().all(|s| s.name != *c) => (n, true),
            _ => (*c, false),
        };
        let s = case
            .species
            .iter()
            .position(|s| s.name == name)
            .ok_or_else(|| {
                bad(
                    hl + 1,
                    format!("column `{c}` is no species of the case (nor `SPECIES_err`)"),
                )
            })?;
        if which.contains(&(s, is_err)) {
            return Err(bad(hl + 1, format!("column `{c}` is given twice")));
        }
        which.push((s, is_err));
    }
    for &(s, is_err) in &which {
        if is_err && !which.contains(&(s, false)) {
            return Err(bad(
                hl + 1,
                format!(
                    "`{}_err` without the column `{}` it is the error of",
                    case.species[s].name, case.species[s].name
                ),
            ));
        }
    }
    let mut vals = vec![vec![0.0; case.bins]; which.len()];
    let mut seen = vec![false; case.bins];
    for (l, row) in lines {
        let v: Vec<&str> = row.split(',').map(str::trim).collect();
        if v.len() != cols.len() {
            return Err(bad(
                l + 1,
                format!("{} values, the header has {}", v.len(), cols.len()),
            ));
        }
        let b: usize = v[0]
            .parse()
            .ok()
            .filter(|b| (1..=case.bins).contains(b))
            .ok_or_else(|| bad(l + 1, format!("bin `{}` (allowed: 1..{})", v[0], case.bins)))?;
        if std::mem::replace(&mut seen[b - 1], true) {
            return Err(bad(l + 1, format!("bin {b} is given twice")));
        }
        for (k, x) in v[1..].iter().enumerate() {
            let what = if which[k].1 {
                "standard error"
            } else {
                "mass fraction"
            };
            let f: f64 = x
                .parse()
                .ok()
                .filter(|f: &f64| f.is_finite() && *f >= 0.0)
                .ok_or_else(|| bad(l + 1, format!("{what} `{x}` (allowed: >= 0 %)")))?;
            vals[k][b - 1] = f;
        }
    }
    let mut out = Vec::new();
    for (k, &(s, is_err)) in which.iter().enumerate() {
        if is_err {
            continue;
        }
        let err = which
            .iter()
            .position(|&w| w == (s, true))
            .map(|e| vals[e].clone());
        out.push(MeasuredSpecies {
            species: s,
            fraction: vals[k].clone(),
            err,
        });
    }
    Ok(out)
}

/// The K-S comparisons: largest vs smallest species (landing x), replica 1 vs 2 per species,
/// and each measured species against the DEM (binned, see docs/validation.md).
pub fn ks_tests(
    case: &FiniteChuteCase,
    recs: &[Recorder],
    measured: Option<&[MeasuredSpecies]>,
) -> Vec<KsResult> {
    let mut out = Vec::new();
    let (big, small) = case.large_small();
    let pool = |s: usize| -> Vec<f64> {
        recs.iter()
            .flat_map(|r| r.landed_x[s].iter().copied())
            .collect()
    };
    let mut push = |what: String, a: &[f64], b: &[f64]| {
        if let Ok(t) = ks_two_sample(a, b, KsMethod::Asymptotic) {
            out.push(KsResult {
                what,
                k: t.statistic,
                p: t.p_value,
            });
        }
    };
    if big != small {
        push(
            format!(
                "DEM {} vs DEM {} (landing x)",
                case.species[big].name, case.species[small].name
            ),
            &pool(big),
            &pool(small),
        );
    }
    if recs.len() >= 2 {
        for (s, sp) in case.species.iter().enumerate() {
            push(
                format!("DEM replica 1 vs replica 2, {} (landing x)", sp.name),
                &recs[0].landed_x[s],
                &recs[1].landed_x[s],
            );
        }
    }
    if let Some(meas) = measured {
        let centres = bin_centres(case);
        for MeasuredSpecies {
            species: s,
            fraction: fr,
            ..
        } in meas
        {
            let dem: Vec<u64> = (0..case.bins)
                .map(|b| recs.iter().map(|r| r.counts[b][*s]).sum())
                .collect();
            let n: u64 = dem.iter().sum();
            let sum: f64 = fr.iter().sum();
            if n == 0 || sum <= 0.0 {
                continue;
            }
            let m: Vec<u64> = fr
                .iter()
                .map(|f| (f / sum * n as f64).round() as u64)
                .collect();
            push(
                format!("DEM vs measured, {} (binned)", case.species[*s].name),
                &binned_sample(&centres, &dem),
                &binned_sample(&centres, &m),
            );
        }
    }
    out
}
