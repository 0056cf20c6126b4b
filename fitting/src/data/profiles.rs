//! The gridded view of a validated dataset ([`Profiles`]) and the structure checks that build
//! it (equal bins tiling the depth, the same bins at every time, optional columns on all rows
//! or none).

use super::{BIN_TOL, DataError, Dataset, EXTRA_COLUMNS, Row};
use std::collections::BTreeMap;
use std::path::Path;

/// The gridded view of a validated dataset: `n_times` profiles of `n_bins` equal bins.
///
/// Index 0 in time is the initial condition (the earliest time); it is not fitted.
#[derive(Debug, Clone, PartialEq)]
pub struct Profiles {
    /// The distinct times, ascending (s); `times[0]` is the initial profile.
    pub times: Vec<f64>,
    /// Bin centres, ascending (m).
    pub y: Vec<f64>,
    /// `c[time][bin]`.
    pub c: Vec<Vec<f64>>,
    /// `c_err[time][bin]`.
    pub c_err: Vec<Vec<f64>>,
    /// Shear rate per bin [1/s]: the mean of the `gamma_dot` column over all times.
    pub gamma_dot: Vec<f64>,
    /// Granular temperature per bin [m^2/s^2] (mean over all times), when the column exists.
    pub temperature: Option<Vec<f64>>,
    /// Streamwise velocity per bin [m/s] (mean over all times), when the column exists.
    pub vx: Option<Vec<f64>>,
    /// `row[time][bin]`: index into [`Dataset::rows`].
    pub row: Vec<Vec<usize>>,
    /// Shear rate `[time][bin]` as measured at each time [1/s] (the `gamma_dot` column).
    pub gamma_dot_t: Vec<Vec<f64>>,
    /// Granular temperature `[time][bin]` as measured [m^2/s^2], when the column exists.
    pub temperature_t: Option<Vec<Vec<f64>>>,
    /// Per bin, the time-mean of the `boundary` column (fraction of frames in a boundary
    /// layer), when the column exists.
    pub boundary: Option<Vec<f64>>,
    /// Extra columns present (see [`EXTRA_COLUMNS`]), gridded `[time][bin]`.
    pub extra: BTreeMap<String, Vec<Vec<f64>>>,
}

impl Profiles {
    /// Number of bins.
    pub fn n_bins(&self) -> usize {
        self.y.len()
    }

    /// Number of fitted values (all bins at every time after the initial one).
    pub fn n_fitted(&self) -> usize {
        (self.times.len() - 1) * self.y.len()
    }

    /// Bins flagged as boundary layers: time-mean `boundary` fraction `>= 1/2` (none without
    /// the column).
    pub fn boundary_bins(&self) -> Vec<usize> {
        match &self.boundary {
            Some(b) => (0..b.len()).filter(|&k| b[k] >= 0.5).collect(),
            None => Vec::new(),
        }
    }

    /// The measured diffusivity `[time][bin]` (column `D_msd`, m^2/s) as the flow the model
    /// sees it: every value floored at `1e-3` of the column's largest (the solver needs a
    /// positive diffusivity; a bin with too few tracked particles to measure it, or one at
    /// rest, then mixes negligibly, as measured). `None` without the column or when it has no
    /// positive value.
    pub fn diffusivity_t(&self) -> Option<Vec<Vec<f64>>> {
        let d = self.extra.get("D_msd")?;
        let max = d
            .iter()
            .flatten()
            .filter(|v| v.is_finite())
            .fold(0.0f64, |a, &b| a.max(b));
        if max <= 0.0 {
            return None;
        }
        let floor = 1e-3 * max;
        Some(
            d.iter()
                .map(|r| {
                    r.iter()
                        .map(|&v| if v.is_finite() { v.max(floor) } else { floor })
                        .collect()
                })
                .collect(),
        )
    }

    /// The time mean per bin of [`Profiles::diffusivity_t`] (m^2/s): the diffusivity of the
    /// time-mean flow.
    pub fn diffusivity(&self) -> Option<Vec<f64>> {
        let d = self.diffusivity_t()?;
        let nt = d.len() as f64;
        Some(
            (0..self.n_bins())
                .map(|k| d.iter().map(|r| r[k]).sum::<f64>() / nt)
                .collect(),
        )
    }

    /// The measured pressure `[time][bin]` (column `p`, Pa) as the flow the model sees it
    /// (`measured_pressure`). `None` without the column.
    pub fn pressure_t(&self) -> Option<Vec<Vec<f64>>> {
        let p = self.extra.get("p")?;
        Some(
            p.iter()
                .map(|r| {
                    r.iter()
                        .map(|&v| if v.is_finite() { v.max(0.0) } else { 0.0 })
                        .collect()
                })
                .collect(),
        )
    }

    /// The time mean per bin of [`Profiles::pressure_t`] (Pa): the pressure of the time-mean
    /// flow.
    pub fn pressure(&self) -> Option<Vec<f64>> {
        let p = self.pressure_t()?;
        let nt = p.len() as f64;
        Some(
            (0..self.n_bins())
                .map(|k| p.iter().map(|r| r[k]).sum::<f64>() / nt)
                .collect(),
        )
    }

    /// Whether the measured shear rate (or temperature) changes with time anywhere.
    pub fn flow_varies_in_time(&self) -> bool {
        let varies = |v: &[Vec<f64>]| {
            v.iter()
                .any(|row| row.iter().zip(&v[0]).any(|(a, b)| a != b))
        };
        varies(&self.gamma_dot_t) || self.temperature_t.as_deref().is_some_and(varies)
    }

    /// Whether `times` are these profiles' times (the same count, each within a relative
    /// 1e-9): the test that two realisations, or a noise field, lie on this grid in time.
    pub fn same_times(&self, times: &[f64]) -> bool {
        self.times.len() == times.len()
            && self
                .times
                .iter()
                .zip(times)
                .all(|(a, b)| (a - b).abs() <= 1e-9 * a.abs().max(1.0))
    }

    /// The profiles at `times`, time `k` carrying the values, errors and flow of measured time
    /// `from[k]` (an index into [`Profiles::times`]); the time means stay those of the data.
    pub fn at_times(&self, times: Vec<f64>, from: &[usize]) -> Profiles {
        let grid = |g: &[Vec<f64>]| from.iter().map(|&i| g[i].clone()).collect::<Vec<_>>();
        Profiles {
            times,
            y: self.y.clone(),
            c: grid(&self.c),
            c_err: grid(&self.c_err),
            gamma_dot: self.gamma_dot.clone(),
            temperature: self.temperature.clone(),
            vx: self.vx.clone(),
            row: from.iter().map(|&i| self.row[i].clone()).collect(),
            gamma_dot_t: grid(&self.gamma_dot_t),
            temperature_t: self.temperature_t.as_deref().map(grid),
            boundary: self.boundary.clone(),
            extra: self
                .extra
                .iter()
                .map(|(k, v)| (k.clone(), grid(v)))
                .collect(),
        }
    }

    /// The same profiles restricted to the bins `keep` (ascending): what a fit that leaves
    /// some bins out compares with. Bin centres keep their heights.
    pub fn select_bins(&self, keep: &[usize]) -> Profiles {
        let pick = |v: &[f64]| keep.iter().map(|&k| v[k]).collect::<Vec<f64>>();
        let grid = |g: &[Vec<f64>]| g.iter().map(|r| pick(r)).collect::<Vec<_>>();
        Profiles {
            times: self.times.clone(),
            y: pick(&self.y),
            c: grid(&self.c),
            c_err: grid(&self.c_err),
            gamma_dot: pick(&self.gamma_dot),
            temperature: self.temperature.as_deref().map(pick),
            vx: self.vx.as_deref().map(pick),
            row: self
                .row
                .iter()
                .map(|r| keep.iter().map(|&k| r[k]).collect())
                .collect(),
            gamma_dot_t: grid(&self.gamma_dot_t),
            temperature_t: self.temperature_t.as_deref().map(grid),
            boundary: self.boundary.as_deref().map(pick),
            extra: self
                .extra
                .iter()
                .map(|(k, v)| (k.clone(), grid(v)))
                .collect(),
        }
    }
}

/// Structure checks (equal bins tiling the depth, the same bins at every time, an initial and
/// at least one later profile, no duplicates, optional columns on all rows or none) and the
/// gridded view.
pub(super) fn build_profiles(
    ds: &Dataset,
    path: &Path,
    lines: &[u64],
) -> Result<Profiles, DataError> {
    let p = || path.to_path_buf();
    if ds.rows.is_empty() {
        return Err(DataError::Profiles {
            path: p(),
            message: "no data rows: an initial profile and at least one later profile are needed"
                .into(),
        });
    }
    // Optional columns: all rows or none.
    type Has = fn(&Row) -> bool;
    let cols: [(&'static str, Has); 3] = [
        ("T", |r| r.temperature.is_some()),
        ("vx", |r| r.vx.is_some()),
        ("phi", |r| r.phi.is_some()),
    ];
    for (name, has) in cols {
        let n = ds.rows.iter().filter(|r| has(r)).count();
        if n > 0 && n < ds.rows.len() {
            let i = ds.rows.iter().position(|r| !has(r)).unwrap_or(0);
            return Err(DataError::PartialColumn {
                path: p(),
                line: lines[i],
                column: name,
            });
        }
    }
    for name in EXTRA_COLUMNS {
        let n = ds
            .rows
            .iter()
            .filter(|r| r.extra.contains_key(name))
            .count();
        if n > 0 && n < ds.rows.len() {
            let i = ds
                .rows
                .iter()
                .position(|r| !r.extra.contains_key(name))
                .unwrap_or(0);
            return Err(DataError::PartialColumn {
                path: p(),
                line: lines[i],
                column: name,
            });
        }
    }
    // Group rows by time (exact equality of the parsed values).
    let mut order: Vec<usize> = (0..ds.rows.len()).collect();
    order.sort_by(|&a, &b| {
        let (ra, rb) = (&ds.rows[a], &ds.rows[b]);
        ra.t.total_cmp(&rb.t).then(ra.y.total_cmp(&rb.y))
    });
    let mut groups: Vec<(f64, Vec<usize>)> = Vec::new();
    for &i in &order {
        let t = ds.rows[i].t;
        match groups.last_mut() {
            Some((gt, g)) if *gt == t => g.push(i),
            _ => groups.push((t, vec![i])),
        }
    }
    let (t0, first) = &groups[0];
    let n = first.len();
    let width = ds.height / n as f64;
    // The initial profile defines the bins; it must tile [0, height] in equal bins.
    for (k, &i) in first.iter().enumerate() {
        let expect = (k as f64 + 0.5) * width;
        if (ds.rows[i].y - expect).abs() > BIN_TOL * width {
            return Err(DataError::Bins {
                path: p(),
                line: lines[i],
                message: format!(
                    "the {n} bins of the initial profile (t = {t0} s) do not tile [0, {h}] m in \
                     equal bins: bin {b} should be centred at y = {expect} m, found {y} m \
                     (a missing, duplicated or unequal bin)",
                    h = ds.height,
                    b = k + 1,
                    y = ds.rows[i].y,
                ),
            });
        }
    }
    if groups.len() < 2 {
        return Err(DataError::Profiles {
            path: p(),
            message: format!(
                "only one profile (t = {t0} s): the earliest profile is the initial condition, \
                 at least one later profile is needed to fit"
            ),
        });
    }
    for (t, g) in &groups[1..] {
        let line_of = |k: usize| lines[g[k.min(g.len() - 1)]];
        if g.len() != n {
            // Find the first bin that differs to name its line.
            let k = (0..g.len().min(n))
                .find(|&k| (ds.rows[g[k]].y - ds.rows[first[k]].y).abs() > BIN_TOL * width)
                .unwrap_or(g.len().min(n));
            return Err(DataError::Bins {
                path: p(),
                line: line_of(k),
                message: format!(
                    "the profile at t = {t} s has {} bins, the initial profile (t = {t0} s) has \
                     {n}: every time must carry the same bins",
                    g.len()
                ),
            });
        }
        for k in 0..n {
            let (a, b) = (ds.rows[g[k]].y, ds.rows[first[k]].y);
            if (a - b).abs() > BIN_TOL * width {
                return Err(DataError::Bins {
                    path: p(),
                    line: line_of(k),
                    message: format!(
                        "the profile at t = {t} s has a bin at y = {a} m where the initial \
                         profile has y = {b} m: every time must carry the same bins (a \
                         duplicated or missing bin?)"
                    ),
                });
            }
        }
    }
    let times: Vec<f64> = groups.iter().map(|(t, _)| *t).collect();
    let y: Vec<f64> = (0..n).map(|k| (k as f64 + 0.5) * width).collect();
    let grid = |f: fn(&Row) -> f64| -> Vec<Vec<f64>> {
        groups
            .iter()
            .map(|(_, g)| g.iter().map(|&i| f(&ds.rows[i])).collect())
            .collect()
    };
    let mean_over_time = |f: fn(&Row) -> f64| -> Vec<f64> {
        (0..n)
            .map(|k| {
                groups.iter().map(|(_, g)| f(&ds.rows[g[k]])).sum::<f64>() / groups.len() as f64
            })
            .collect()
    };
    let gamma_dot = mean_over_time(|r| r.gamma_dot);
    if gamma_dot.iter().all(|&g| g <= 0.0) {
        return Err(DataError::Profiles {
            path: p(),
            message: "gamma_dot is zero everywhere: the layer does not flow".into(),
        });
    }
    let has_t = ds.rows[0].temperature.is_some();
    let has_vx = ds.rows[0].vx.is_some();
    let mut extra = BTreeMap::new();
    for name in EXTRA_COLUMNS {
        if ds.rows[0].extra.contains_key(name) {
            let g: Vec<Vec<f64>> = groups
                .iter()
                .map(|(_, g)| {
                    g.iter()
                        .map(|&i| ds.rows[i].get(name).unwrap_or(f64::NAN))
                        .collect()
                })
                .collect();
            extra.insert(name.to_string(), g);
        }
    }
    let boundary = extra.get("boundary").map(|g: &Vec<Vec<f64>>| {
        (0..n)
            .map(|k| g.iter().map(|r| r[k]).sum::<f64>() / g.len() as f64)
            .collect()
    });
    Ok(Profiles {
        gamma_dot_t: grid(|r| r.gamma_dot),
        temperature_t: has_t.then(|| grid(|r| r.temperature.unwrap_or(f64::NAN))),
        boundary,
        extra,
        times,
        y,
        c: grid(|r| r.c),
        c_err: grid(|r| r.c_err),
        gamma_dot,
        temperature: has_t.then(|| mean_over_time(|r| r.temperature.unwrap_or(f64::NAN))),
        vx: has_vx.then(|| mean_over_time(|r| r.vx.unwrap_or(f64::NAN))),
        row: groups.iter().map(|(_, g)| g.clone()).collect(),
    })
}
