//! Dataset rows from the recorded samples: the rows of each profile window, the diffusivity
//! from mean squared displacements, the error model of `c` (time-correlated samples), the
//! initial row, the `fitting` dataset and the time-series CSV files. How the samples are
//! taken: [`super::binning`].

use super::binning::{Binning, Direct, RecordError, Sample};
use super::case::ChuteCase;
use dem::fields::{self, Profile, Snapshot};
use serde::{Deserialize, Serialize};

use crate::framework::checkpoint::nan_null;

/// One dataset row as recorded (the `fitting::Row` fields; `NaN` where not known yet).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RowRec {
    /// Time [s].
    pub t: f64,
    /// Height above the base [m].
    pub y: f64,
    /// Small-species fraction.
    pub c: f64,
    /// Its error.
    pub c_err: f64,
    /// Shear rate [1/s].
    #[serde(with = "nan_null")]
    pub gamma_dot: f64,
    /// Granular temperature [m^2/s^2].
    #[serde(with = "nan_null")]
    pub temperature: f64,
    /// Streamwise velocity [m/s].
    #[serde(with = "nan_null")]
    pub vx: f64,
    /// Solid fraction.
    #[serde(with = "nan_null")]
    pub phi: f64,
    /// Fraction of the window's frames in which the bin lay in a boundary layer.
    #[serde(default = "nan", with = "nan_null")]
    pub boundary: f64,
    /// Overburden pressure [Pa].
    #[serde(default = "nan", with = "nan_null")]
    pub p: f64,
    /// Inertial number `gamma_dot d_mix / sqrt(p / rho)`.
    #[serde(default = "nan", with = "nan_null")]
    pub inertial: f64,
    /// Measured segregation velocity of the small species [m/s, positive downward].
    #[serde(default = "nan", with = "nan_null")]
    pub w_s: f64,
    /// Diffusivity from the mean-square normal displacement over the window [m^2/s].
    #[serde(default = "nan", with = "nan_null")]
    pub d_msd: f64,
}

fn nan() -> f64 {
    f64::NAN
}

/// Turns the samples of one window into dataset rows; `surfaces` are the frames' free
/// surfaces (for the boundary-layer fraction).
pub fn window_rows(
    binning: &Binning,
    profiles: &[Profile],
    surfaces: &[f64],
    direct: &[Direct],
    d_msd: &[f64],
) -> Result<Vec<RowRec>, RecordError> {
    let blocks = fields::default_blocks(profiles.len()).clamp(1, profiles.len());
    let a = fields::average(profiles, blocks)?;
    let y = binning.y();
    let m = profiles.len() as f64;
    let mut rows = Vec::with_capacity(y.len());
    for (b, &yb) in y.iter().enumerate() {
        let c = a.concentration[b].mean;
        if !c.is_finite() {
            return Err(RecordError::EmptyBin {
                bin: b,
                y: yb,
                t: a.time,
            });
        }
        let block = a.concentration[b].err;
        let count = binning.counting_error(c) / m.sqrt();
        let c_err = [if block.is_finite() { block } else { 0.0 }, count, 1e-3]
            .into_iter()
            .fold(0.0, f64::max);
        rows.push(RowRec {
            t: a.time,
            y: yb,
            c,
            c_err,
            gamma_dot: a.shear_rate[b].mean.max(0.0),
            temperature: a.temperature_total[b].mean,
            vx: a.velocity[b][0].mean,
            phi: a.flow_fraction[b].mean,
            boundary: if surfaces.is_empty() {
                f64::NAN
            } else {
                surfaces
                    .iter()
                    .filter(|&&s| binning.in_boundary_layer(b, s))
                    .count() as f64
                    / surfaces.len() as f64
            },
            p: mean_of(direct.iter().map(|d| d.p[b])),
            inertial: f64::NAN,
            w_s: mean_of(direct.iter().map(|d| d.w_s[b])),
            d_msd: d_msd.get(b).copied().unwrap_or(f64::NAN),
        });
        let r = rows.last_mut().expect("pushed");
        let rho = mean_of(direct.iter().map(|d| d.rho[b]));
        r.inertial = inertial_number(r.gamma_dot, c, binning, r.p, rho);
    }
    Ok(rows)
}

/// Mean of the finite values (NaN when there are none).
fn mean_of(v: impl Iterator<Item = f64>) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for x in v.filter(|x| x.is_finite()) {
        s += x;
        n += 1;
    }
    if n == 0 { f64::NAN } else { s / n as f64 }
}

/// `I = gamma_dot d_mix / sqrt(p / rho)`, `d_mix = c d_small + (1 - c) d_large` (NaN where
/// `p` or `rho` is not positive).
fn inertial_number(gamma_dot: f64, c: f64, b: &Binning, p: f64, rho: f64) -> f64 {
    let d = c.clamp(0.0, 1.0) * b.d_small + (1.0 - c.clamp(0.0, 1.0)) * b.d_large;
    if p > 0.0 && rho > 0.0 {
        gamma_dot * d / (p / rho).sqrt()
    } else {
        f64::NAN
    }
}

/// Diffusivity normal to the base per bin from the displacements over one window, by the
/// definition shared with the coarse-graining of dumps ([`crate::dataset::direct`]):
/// `D = (<dz^2> - <dz>^2) / (2 dt)` of the flowing spheres binned by their mean height over
/// the window (of its two ends; `start`: id -> height above the base at the window's start),
/// `dt` the window's duration.
pub fn msd_diffusivity(
    binning: &Binning,
    start: &std::collections::HashMap<u64, f64>,
    end: &Snapshot,
    dt: f64,
) -> Vec<f64> {
    use crate::dataset::direct::{Displacement, msd_profile};
    let moves: Vec<Displacement> = (0..end.len())
        .filter(|&i| !end.is_wall[i])
        .filter_map(|i| {
            let &y0 = start.get(&end.id[i])?;
            Some(Displacement::new(
                end.id[i],
                y0,
                end.position[i][2] - binning.z0,
            ))
        })
        .collect();
    msd_profile(&moves, binning.height, binning.bins, dt).d
}

/// Heights above the base of the flowing spheres of a snapshot, by id.
pub fn heights_by_id(binning: &Binning, snap: &Snapshot) -> std::collections::HashMap<u64, f64> {
    (0..snap.len())
        .filter(|&i| !snap.is_wall[i])
        .map(|i| (snap.id[i], snap.position[i][2] - binning.z0))
        .collect()
}

/// The error model of the recorded `c` (see [`apply_error_model`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ErrorModel {
    /// Pooled integrated autocorrelation time of the detrended bin fractions [samples].
    pub tau_samples: f64,
    /// The same in seconds.
    pub tau_s: f64,
    /// Sokal window used [samples].
    pub window: usize,
    /// Half-span of the local linear detrending [samples].
    pub detrend_half_span: usize,
    /// Samples per profile window.
    pub samples_per_window: usize,
}

/// Half-span of the local linear detrending, in profile windows: the fluctuations of the
/// demo's bins stay correlated over seconds (their integrated autocorrelation time grows with
/// the span: 3.2, 5.7, 7.6, 10 samples at +-25, 50, 75, 100 samples), so the span sets how
/// much of the slow wandering counts as noise. +-4 windows (+-1.6 s in the demo) is the span
/// at which independent realisations differ by their stated errors (mean z^2 0.8-1.1, table
/// in docs/validation.md); it is a calibrated choice, checked by the held-out replicas.
pub const DETREND_WINDOWS: usize = 4;

/// Fewest flow samples for which the error model is estimated.
pub const MIN_ERROR_SAMPLES: usize = 10;

/// Sets `c_err` of the flow rows (every row after the initial profile) from the sample
/// series, accounting for time correlation: per bin the series of `c` is detrended by a local
/// linear fit over +- [`DETREND_WINDOWS`] profile windows
/// ([`dem::fields::correlation::detrend`]); the
/// integrated autocorrelation time `tau` is pooled over the bins; a window mean of `m`
/// samples then has `c_err = sigma sqrt(min(1, 2 tau / m))` with `sigma` the r.m.s. of the
/// detrended series over the same span around it, floored at 1e-3.
///
/// `series[s][b]`: `c` of bin `b` in flow sample `s` (in order, `samples_per_window` per row
/// time). Fewer than [`MIN_ERROR_SAMPLES`] samples: an error naming what is needed.
pub fn apply_error_model(
    binning: &Binning,
    rows: &mut [RowRec],
    series: &[Vec<f64>],
    samples_per_window: usize,
    sample_interval: f64,
) -> Result<ErrorModel, RecordError> {
    let nb = binning.bins;
    let ns = series.len();
    if ns < MIN_ERROR_SAMPLES {
        return Err(RecordError::TooFewSamples {
            have: ns,
            need: MIN_ERROR_SAMPLES,
        });
    }
    let m = samples_per_window.max(1);
    let half = (DETREND_WINDOWS * m).max(2);
    let detrended: Vec<Vec<f64>> = (0..nb)
        .map(|b| {
            let x: Vec<f64> = series.iter().map(|r| r[b]).collect();
            fields::correlation::detrend(&x, half)
        })
        .collect();
    let max_lag = (ns / 4).max(2);
    let (tau, window) =
        fields::correlation::pooled_integrated_time(&detrended, max_lag).unwrap_or((0.5, 0));
    let flow_rows = rows.len().saturating_sub(nb);
    let windows = flow_rows / nb.max(1);
    for w in 0..windows {
        let a = (w * m).saturating_sub(half);
        let b = ((w + 1) * m + half).min(ns);
        for bin in 0..nb {
            let d = &detrended[bin][a.min(b)..b];
            let sigma = if d.is_empty() {
                0.0
            } else {
                (d.iter().map(|v| v * v).sum::<f64>() / d.len() as f64).sqrt()
            };
            let e = fields::correlation::window_mean_error(sigma, tau, m);
            rows[nb + w * nb + bin].c_err = e.max(1e-3);
        }
    }
    Ok(ErrorModel {
        tau_samples: tau,
        tau_s: tau * sample_interval,
        window,
        detrend_half_span: half,
        samples_per_window: m,
    })
}

/// The rows of the initial profile (`t = 0`, one snapshot); flow columns are filled in from
/// the first window by [`fill_initial_flow`].
pub fn initial_rows(binning: &Binning, p: &Profile) -> Vec<RowRec> {
    let c = p.concentration();
    let phi = p.flow_fraction();
    binning
        .y()
        .iter()
        .enumerate()
        .map(|(b, &y)| RowRec {
            t: 0.0,
            y,
            c: c[b],
            c_err: binning.counting_error(c[b]).max(1e-3),
            gamma_dot: f64::NAN,
            temperature: f64::NAN,
            vx: f64::NAN,
            phi: phi[b],
            boundary: f64::NAN,
            p: f64::NAN,
            inertial: f64::NAN,
            w_s: f64::NAN,
            d_msd: f64::NAN,
        })
        .collect()
}

/// Copies `gamma_dot`, `T` and `vx` of the first window into the initial rows.
pub fn fill_initial_flow(rows: &mut [RowRec], bins: usize) {
    if rows.len() < 2 * bins {
        return;
    }
    for b in 0..bins {
        if rows[b].t == 0.0 && rows[b].gamma_dot.is_nan() {
            rows[b].gamma_dot = rows[bins + b].gamma_dot;
            rows[b].temperature = rows[bins + b].temperature;
            rows[b].vx = rows[bins + b].vx;
            rows[b].boundary = rows[bins + b].boundary;
            rows[b].p = rows[bins + b].p;
            rows[b].inertial = rows[bins + b].inertial;
            rows[b].w_s = rows[bins + b].w_s;
            rows[b].d_msd = rows[bins + b].d_msd;
        }
    }
}

/// Builds the `fitting` dataset from the recorded rows. The `T` and `phi` columns are kept
/// only when every value is in range (T > 0, 0 < phi <= 1).
pub fn dataset(case: &ChuteCase, binning: &Binning, rows: &[RowRec]) -> fitting::Dataset {
    let t_ok = rows
        .iter()
        .all(|r| r.temperature.is_finite() && r.temperature > 0.0);
    let phi_ok = rows.iter().all(|r| r.phi > 0.0 && r.phi <= 1.0);
    let vx_ok = rows.iter().all(|r| r.vx.is_finite());
    let boundary_ok = rows.iter().all(|r| (0.0..=1.0).contains(&r.boundary));
    let p_ok = rows.iter().all(|r| r.p.is_finite() && r.p >= 0.0);
    let i_ok = rows
        .iter()
        .all(|r| r.inertial.is_finite() && r.inertial >= 0.0);
    let ws_ok = rows.iter().all(|r| r.w_s.is_finite());
    let d_ok = rows.iter().all(|r| r.d_msd.is_finite() && r.d_msd >= 0.0);
    let n0: Vec<&RowRec> = rows.iter().filter(|r| r.t == 0.0).collect();
    let c_mean = n0.iter().map(|r| r.c).sum::<f64>() / n0.len().max(1) as f64;
    let mut prov = toml::Table::new();
    prov.insert("code".into(), "segflow-dem".into());
    prov.insert("case".into(), case.name.clone().into());
    prov.insert("seed".into(), toml::Value::Integer(case.seed as i64));
    prov.insert("angle_deg".into(), case.angle_deg.into());
    prov.insert("z0".into(), binning.z0.into());
    fitting::Dataset {
        name: case.name.clone(),
        description: if case.description.is_empty() {
            "Periodic chute DEM run".into()
        } else {
            case.description.clone()
        },
        d_small: case.d_small,
        d_large: case.d_large,
        c_mean,
        height: binning.height,
        rows: rows
            .iter()
            .map(|r| fitting::Row {
                t: r.t,
                y: r.y,
                c: r.c,
                c_err: r.c_err,
                gamma_dot: if r.gamma_dot.is_finite() {
                    r.gamma_dot
                } else {
                    0.0
                },
                temperature: t_ok.then_some(r.temperature),
                vx: vx_ok.then_some(r.vx),
                phi: phi_ok.then_some(r.phi),
                extra: [
                    ("boundary", boundary_ok, r.boundary),
                    ("p", p_ok, r.p),
                    ("I", i_ok, r.inertial),
                    ("w_s", ws_ok, r.w_s),
                    ("D_msd", d_ok, r.d_msd),
                ]
                .into_iter()
                .filter(|(_, ok, _)| *ok)
                .map(|(n, _, v)| (n.to_string(), v))
                .collect(),
            })
            .collect(),
        provenance: Some(prov),
    }
}

/// The time series as CSV text (`indices.csv`).
pub fn indices_csv(samples: &[Sample]) -> String {
    let mut s = String::from("t_s,IS,RSD,one_minus_lacey\n");
    for x in samples {
        s.push_str(&format!(
            "{},{},{},{}\n",
            x.t, x.is, x.rsd, x.one_minus_lacey
        ));
    }
    s
}

/// The shear-rate series as CSV text (`shear.csv`).
pub fn shear_csv(samples: &[Sample]) -> String {
    let mut s =
        String::from("t_s,gamma_dot_1_per_s,u_mean_m_per_s,u_surface_m_per_s,volume_in_range\n");
    for x in samples {
        s.push_str(&format!(
            "{},{},{},{},{}\n",
            x.t, x.gamma_dot, x.u_mean, x.u_surface, x.volume_in_range
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn binning(bins: usize) -> Binning {
        Binning {
            z0: 0.0,
            height: 0.02,
            bins,
            small: vec![0],
            density: vec![2500.0; 3],
            tracer_mean: 0.5,
            tracer_small: false,
            spheres_per_bin: 100.0,
            solid_volume: 1e-6,
            d_small: 0.002,
            d_large: 0.004,
            g_normal: 9.0,
        }
    }

    #[test]
    fn too_few_samples_for_the_error_model_is_an_error_saying_what_is_needed() {
        let b = binning(4);
        let mut rows = vec![
            RowRec {
                t: 0.0,
                y: 0.0,
                c: 0.5,
                c_err: 0.01,
                gamma_dot: 1.0,
                temperature: 1.0,
                vx: 1.0,
                phi: 0.5,
                boundary: 0.0,
                p: 0.0,
                inertial: 0.0,
                w_s: 0.0,
                d_msd: 0.0,
            };
            8
        ];
        let series = vec![vec![0.5; 4]; 5];
        let e = apply_error_model(&b, &mut rows, &series, 5, 0.02)
            .unwrap_err()
            .to_string();
        assert!(e.contains("at least 10") && e.contains("has 5") && e.contains("run.duration"));
    }

    #[test]
    fn boundary_layers_take_half_a_bin_within_a_large_diameter() {
        // 10 bins of 2 mm, surface at 21 mm: bins 0, 1 (base, within 4 mm), 9 (18-20 mm, all
        // above 17 mm) and 8 (16-18 mm, half above 17 mm) are in; with the surface at 21.5 mm
        // bin 8 has only a quarter above 17.5 mm and is not.
        let b = binning(10);
        let inside: Vec<usize> = (0..10).filter(|&k| b.in_boundary_layer(k, 0.021)).collect();
        assert_eq!(inside, vec![0, 1, 8, 9]);
        let inside: Vec<usize> = (0..10)
            .filter(|&k| b.in_boundary_layer(k, 0.0215))
            .collect();
        assert_eq!(inside, vec![0, 1, 9]);
    }
}
