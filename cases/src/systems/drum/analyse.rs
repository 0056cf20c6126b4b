//! The drum's analysis: IS against revolutions and its asymptote, the layer-pass
//! distribution (rotations per pass: peak position, height and FWHM), the flowing layer at
//! its midpoint (thickness `delta_0`, shear rate `gamma_dot_0`, dynamic angle `beta_m`) from
//! the time-averaged velocity field, and the tumbler relations of eqs. 3.1-3.6
//! ([`crate::cli::predict::tumbler`]) beside them; the files of a run; the comparison of
//! the points of a sweep ([`sweep_table`]).
//!
//! The layer at its midpoint: the free surface is where the flowing solid fraction of the
//! time average falls to half its largest value, found per grid column over `|x| < R/2` and
//! fitted by a line (`beta_m` its slope); the midpoint is the foot of the perpendicular
//! from the axis onto that line. Along the inward normal from it, the velocity component
//! along the surface goes from downslope (the layer) to upslope (the bed in solid-body
//! rotation); `delta_0` is the depth of its zero crossing (the layer-bed interface) and
//! `gamma_dot_0` the least-squares slope of that component over the inner 80 % of the layer.

use super::case::DrumCase;
use super::record::{DrumRecorder, MixSample, phase_fields};
use crate::cli::predict::{TumblerInputs, TumblerPrediction, TumblerShear, tumbler};
use dem::fields::measures::MassDistribution;
use dem::fields::{Field2d, Snapshot};
use fitting::stats::mean_std;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;

/// The flowing layer at its midpoint, measured.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LayerMeasure {
    /// Dynamic angle of repose beta_m (degrees).
    pub beta_m_deg: f64,
    /// Layer thickness at the midpoint (m).
    pub delta_0: f64,
    /// Shear rate at the midpoint (1/s).
    pub gamma_dot_0: f64,
    /// Surface speed at the midpoint (m/s).
    pub surface_speed: f64,
}

/// The layer-pass distribution of one realisation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PassStats {
    /// Rotations counted over.
    pub rotations: f64,
    /// Mean passes per rotation.
    pub mean_passes_per_rotation: f64,
    /// Fraction of particles with no pass (left out of the distribution).
    pub no_pass_fraction: f64,
    /// Peak position (rotations per pass).
    pub peak_position: f64,
    /// Peak height (probability in a bin of `bin_width`).
    pub peak_height: f64,
    /// Full width at half maximum (rotations per pass).
    pub fwhm: f64,
    /// Entry-to-entry intervals counted.
    pub intervals: u64,
    /// Mean interval between two entries of a particle (rotations).
    pub interval_mean: f64,
    /// Peak of the interval distribution (rotations).
    pub interval_peak_position: f64,
    /// Its height (probability in a bin of `bin_width`).
    pub interval_peak_height: f64,
    /// Its full width at half maximum (rotations).
    pub interval_fwhm: f64,
}

/// One realisation's results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReplicaResult {
    /// IS at the first sample.
    pub is_initial: f64,
    /// IS at the last sample.
    pub is_final: f64,
    /// Mean IS over the last `asymptote_fraction` of the run.
    pub is_asymptotic: f64,
    /// Its standard deviation over those samples.
    pub is_asymptotic_sd: f64,
    /// First revolution from which IS stays within `max(2 sd, 0.01)` of the asymptote.
    pub level_off_revolution: f64,
    /// Lacey index at the end (NaN for one species).
    pub lacey_final: f64,
    /// RSD at the end.
    pub rsd_final: f64,
    /// Layer passes.
    pub passes: Option<PassStats>,
    /// The layer at its midpoint (from the all-phase mean field).
    pub layer: Option<LayerMeasure>,
}

/// The result of a drum run (`summary.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DrumSummary {
    /// Case name.
    pub name: String,
    /// The baffle in words.
    pub baffle: String,
    /// Free particles, wall particles.
    pub particles: (usize, usize),
    /// Revolutions.
    pub revolutions: f64,
    /// Froude number.
    #[serde(rename = "Fr")]
    pub froude: f64,
    /// Per realisation.
    pub replicas: Vec<ReplicaResult>,
    /// Mean over realisations of the asymptotic IS, and its standard deviation.
    pub is_asymptotic: (f64, f64),
    /// Mean peak height of the layer-pass distribution, and its standard deviation.
    pub peak_height: (f64, f64),
    /// Mean peak position (rotations per pass).
    pub peak_position: f64,
    /// Mean peak height of the entry-interval distribution, and its standard deviation.
    pub interval_peak_height: (f64, f64),
    /// Mean peak position of the entry-interval distribution (rotations).
    pub interval_peak_position: f64,
    /// Eqs. 3.1-3.6 with the measured `gamma_dot_0` (mean over realisations).
    pub theory_measured: Option<TumblerPrediction>,
    /// Eqs. 3.1-3.6 with eq. 3.2 (measured `beta_m`, the case's static angle).
    pub theory_eq32: Option<TumblerPrediction>,
    /// Measured effective forcing frequency: mean layer passes per second (1/s).
    pub f_e_measured: Option<f64>,
    /// `f_e_measured / f_crit` with the f_crit of `theory_measured` (bidisperse only).
    pub f_e_over_f_crit_measured: Option<f64>,
}

/// The drum's analysis errors.
pub type AnalysisError = super::DrumError;

/// Mean and sample standard deviation of the finite values.
fn mean_sd(v: &[f64]) -> (f64, f64) {
    let finite: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    mean_std(&finite)
}

/// Layer-pass statistics of a record (None before the table was built or with no pass).
pub fn pass_stats(case: &DrumCase, rec: &DrumRecorder) -> Option<PassStats> {
    if rec.counted_time <= 0.0 {
        return None;
    }
    let rotations = rec.counted_time / case.period();
    let per_pass: Vec<f64> = rec
        .passes
        .iter()
        .filter(|&&p| p > 0)
        .map(|&p| rotations / p as f64)
        .collect();
    let n = rec.passes.len().max(1) as f64;
    let mean_ppr = rec.passes.iter().map(|&p| p as f64).sum::<f64>() / n / rotations;
    if per_pass.is_empty() {
        return None;
    }
    let top = per_pass.iter().copied().fold(0.0, f64::max).min(rotations);
    let nb = ((top / case.bin_width).floor() as usize + 1).max(2);
    let edges: Vec<f64> = (0..=nb).map(|k| k as f64 * case.bin_width).collect();
    let d = MassDistribution::from_samples(&per_pass, &vec![1.0; per_pass.len()], &edges).ok()?;
    let p = d.peak();
    let edges: Vec<f64> = (0..=rec.intervals.len())
        .map(|k| k as f64 * case.bin_width)
        .collect();
    let masses: Vec<f64> = rec.intervals.iter().map(|&c| c as f64).collect();
    let count: u64 = rec.intervals.iter().sum();
    let (ip, ih, iw, im) = match MassDistribution::from_masses(&edges, &masses, 0.0) {
        Ok(di) if count > 0 => {
            let pk = di.peak();
            let mean = di
                .centres()
                .iter()
                .zip(&masses)
                .map(|(c, m)| c * m)
                .sum::<f64>()
                / count as f64;
            (pk.position, pk.height, di.fwhm(), mean)
        }
        _ => (f64::NAN, f64::NAN, f64::NAN, f64::NAN),
    };
    Some(PassStats {
        intervals: count,
        interval_mean: im,
        interval_peak_position: ip,
        interval_peak_height: ih,
        interval_fwhm: iw,
        rotations,
        mean_passes_per_rotation: mean_ppr,
        no_pass_fraction: 1.0 - per_pass.len() as f64 / n,
        peak_position: p.position,
        peak_height: p.height,
        fwhm: d.fwhm(),
    })
}

/// The all-phase mean of the phase fields (mass-weighted velocity, mean fractions).
fn mean_field(fields: &[Field2d]) -> Option<Field2d> {
    Field2d::mean(fields).ok()
}

/// The layer at its midpoint from a time-averaged field (see the module docs).
pub fn measure_layer(case: &DrumCase, f: &Field2d) -> Option<LayerMeasure> {
    let [nx, ny] = f.cells();
    let phi_max = f
        .flow_fraction
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    if phi_max <= 0.0 {
        return None;
    }
    let half = 0.5 * phi_max;
    let mut pts = Vec::new();
    for i in 0..nx {
        let x = f.centres[0][i];
        if x.abs() > 0.5 * case.radius {
            continue;
        }
        for j in (0..ny - 1).rev() {
            let (lo, hi) = (f.flow_fraction[i * ny + j], f.flow_fraction[i * ny + j + 1]);
            if lo >= half && hi < half {
                let t = (lo - half) / (lo - hi);
                pts.push((x, f.centres[1][j] + t * f.cell_size[1]));
                break;
            }
        }
    }
    if pts.len() < 3 {
        return None;
    }
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let b = sxy / sxx;
    let a = my - b * mx;
    let beta = b.atan();
    let (t, nrm) = ([beta.cos(), beta.sin()], [beta.sin(), -beta.cos()]);
    let x0 = -a * b / (1.0 + b * b);
    let p0 = [x0, a + b * x0];
    let vx: Vec<f64> = f.velocity.iter().map(|v| v[0]).collect();
    let vy: Vec<f64> = f.velocity.iter().map(|v| v[1]).collect();
    let step = 0.25 * f.cell_size[0].min(f.cell_size[1]);
    let ut = |s: f64| {
        let p = [p0[0] + s * nrm[0], p0[1] + s * nrm[1]];
        f.interpolate(&vx, p[0], p[1]) * t[0] + f.interpolate(&vy, p[0], p[1]) * t[1]
    };
    // Downslope at the surface; the first upslope depth is the interface.
    let mut prof = Vec::new();
    let mut s = 0.0;
    let mut delta = None;
    let mut prev: Option<(f64, f64)> = None;
    while s < case.radius {
        let u = ut(s);
        if u.is_finite() {
            if let Some((sp, up)) = prev
                && up < 0.0
                && u >= 0.0
            {
                delta = Some(sp + (s - sp) * (-up) / (u - up));
                break;
            }
            prof.push((s, u));
            prev = Some((s, u));
        }
        s += step;
    }
    let delta = delta?;
    let fit: Vec<(f64, f64)> = prof
        .iter()
        .copied()
        .filter(|(s, _)| *s >= 0.1 * delta && *s <= 0.9 * delta)
        .collect();
    if fit.len() < 2 {
        return None;
    }
    let n = fit.len() as f64;
    let ms = fit.iter().map(|p| p.0).sum::<f64>() / n;
    let mu = fit.iter().map(|p| p.1).sum::<f64>() / n;
    let sss: f64 = fit.iter().map(|p| (p.0 - ms).powi(2)).sum();
    let ssu: f64 = fit.iter().map(|p| (p.0 - ms) * (p.1 - mu)).sum();
    Some(LayerMeasure {
        beta_m_deg: beta.to_degrees(),
        delta_0: delta,
        gamma_dot_0: ssu / sss,
        surface_speed: -prof.first().map(|p| p.1).unwrap_or(f64::NAN),
    })
}

fn asymptote(case: &DrumCase, series: &[MixSample]) -> (f64, f64, f64) {
    let good: Vec<&MixSample> = series.iter().filter(|m| m.is.is_finite()).collect();
    if good.is_empty() {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    let from = ((1.0 - case.asymptote_fraction) * good.len() as f64).floor() as usize;
    let tail: Vec<f64> = good[from.min(good.len() - 1)..]
        .iter()
        .map(|m| m.is)
        .collect();
    let (m, sd) = mean_sd(&tail);
    let band = (2.0 * sd).max(0.01);
    let mut level = good[good.len() - 1].t;
    for k in (0..good.len()).rev() {
        if (good[k].is - m).abs() > band {
            break;
        }
        level = good[k].t;
    }
    (m, sd, level / case.period())
}

/// The baffle in words.
pub fn baffle_label(case: &DrumCase) -> String {
    use super::case::Shape;
    let b = &case.baffle;
    let d = 2.0 * case.radius;
    match b.shape {
        Shape::None => "none".into(),
        Shape::Wall => format!("{} wall baffles, L/D = {:.3}", b.count, b.length / d),
        Shape::Flat if b.segments > 1 => {
            format!("flat, {} segments, L/D = {:.3}", b.segments, b.length / d)
        }
        s => format!(
            "{s:?}, L/D = {:.3}{}, offset ({:.3}, {:.3}) D",
            b.length / d,
            if matches!(s, Shape::S | Shape::ReverseS | Shape::C) {
                format!(", A/L = {:.3}", b.amplitude / b.length)
            } else {
                String::new()
            },
            b.offset[0] / d,
            b.offset[1] / d
        ),
    }
}

fn write(path: &Path, text: &str) -> Result<(), super::DrumError> {
    crate::fsutil::write_atomic(path, text.as_bytes()).map_err(|source| super::DrumError::Write {
        path: path.to_path_buf(),
        source,
    })
}

/// An empty snapshot of the case's box: the grid template of [`phase_fields`].
fn template(case: &DrumCase) -> Snapshot {
    let r = case.radius;
    Snapshot {
        time: 0.0,
        box_lo: [-r, -r, 0.0],
        box_hi: [r, r, case.depth],
        periodic: [false, false, false],
        ..Snapshot::default()
    }
}

/// The analysis of all realisations; writes `mixing.csv`, `velocity_phase_K.csv`,
/// `layer_passes.csv`, `layer_pass_distribution.csv` into `dir`.
pub fn analyse(
    case: &DrumCase,
    recs: &[DrumRecorder],
    dir: &Path,
) -> Result<DrumSummary, super::DrumError> {
    let mut mix = String::from(
        "# IS (eq. 2.18), Lacey (eq. 2.19), RSD (eq. 2.21) on square cells of the cross-section\nreplica,t_s,revolutions,IS,lacey,RSD,cells,in_layer_fraction\n",
    );
    let mut lp = String::from(
        "# layer passes per particle over the counted revolutions\nreplica,id,species,passes,rotations,passes_per_rotation,rotations_per_pass\n",
    );
    let mut dist = String::from(
        "# distribution of rotations per layer pass (particles with at least one pass)\nreplica,rotations_per_pass,probability\n",
    );
    let mut ivals = String::from(
        "# distribution of the interval between two entries of a particle into a layer\nreplica,interval_rotations,probability\n",
    );
    let mut results = Vec::new();
    let mut gammas = Vec::new();
    let mut betas = Vec::new();
    for (r, rec) in recs.iter().enumerate() {
        for m in &rec.series {
            let _ = writeln!(
                mix,
                "{r},{},{},{},{},{},{},{}",
                m.t,
                m.t / case.period(),
                m.is,
                m.lacey,
                m.rsd,
                m.cells,
                m.in_layer
            );
        }
        let stats = pass_stats(case, rec);
        if let Some(st) = &stats {
            for i in 0..rec.ids.len() {
                let p = rec.passes[i];
                let _ = writeln!(
                    lp,
                    "{r},{},{},{p},{},{},{}",
                    rec.ids[i],
                    rec.species[i],
                    st.rotations,
                    p as f64 / st.rotations,
                    if p > 0 {
                        st.rotations / p as f64
                    } else {
                        f64::INFINITY
                    }
                );
            }
            let per_pass: Vec<f64> = rec
                .passes
                .iter()
                .filter(|&&p| p > 0)
                .map(|&p| st.rotations / p as f64)
                .collect();
            let top = per_pass
                .iter()
                .copied()
                .fold(0.0, f64::max)
                .min(st.rotations);
            let nb = ((top / case.bin_width).floor() as usize + 1).max(2);
            let edges: Vec<f64> = (0..=nb).map(|k| k as f64 * case.bin_width).collect();
            if let Ok(d) =
                MassDistribution::from_samples(&per_pass, &vec![1.0; per_pass.len()], &edges)
            {
                for (c, p) in d.centres().iter().zip(&d.fraction) {
                    let _ = writeln!(dist, "{r},{c},{p}");
                }
            }
            let total: u64 = rec.intervals.iter().sum();
            for (k, &n) in rec.intervals.iter().enumerate() {
                if total > 0 && n > 0 {
                    let _ = writeln!(
                        ivals,
                        "{r},{},{}",
                        (k as f64 + 0.5) * case.bin_width,
                        n as f64 / total as f64
                    );
                }
            }
        }
        let mut layer = None;
        if rec.phases.iter().all(|p| p.count > 0) {
            let fields = phase_fields(case, &rec.phases, &template(case))?;
            if r == 0 {
                let table = super::record::relative_table(case, fields.clone());
                for (k, (f, w)) in fields.iter().zip(&table.vorticity).enumerate() {
                    let mut s = String::from(
                        "# phase-averaged velocity field, vorticity relative to the drum\nx_m,y_m,vx_m_per_s,vy_m_per_s,vorticity_1_per_s,flow_fraction\n",
                    );
                    let [nx, ny] = f.cells();
                    for i in 0..nx {
                        for j in 0..ny {
                            let c = i * ny + j;
                            let _ = writeln!(
                                s,
                                "{},{},{},{},{},{}",
                                f.centres[0][i],
                                f.centres[1][j],
                                f.velocity[c][0],
                                f.velocity[c][1],
                                w[c],
                                f.flow_fraction[c]
                            );
                        }
                    }
                    write(&dir.join(format!("velocity_phase_{k:03}.csv")), &s)?;
                }
            }
            if let Some(mean) = mean_field(&fields) {
                layer = measure_layer(case, &mean);
                if let Some(l) = layer {
                    gammas.push(l.gamma_dot_0);
                    betas.push(l.beta_m_deg);
                }
            }
        }
        let (a, sd, level) = asymptote(case, &rec.series);
        let first = rec.series.iter().find(|m| m.is.is_finite());
        let last = rec.series.iter().rev().find(|m| m.is.is_finite());
        results.push(ReplicaResult {
            is_initial: first.map_or(f64::NAN, |m| m.is),
            is_final: last.map_or(f64::NAN, |m| m.is),
            is_asymptotic: a,
            is_asymptotic_sd: sd,
            level_off_revolution: level,
            lacey_final: last.map_or(f64::NAN, |m| m.lacey),
            rsd_final: last.map_or(f64::NAN, |m| m.rsd),
            passes: stats,
            layer,
        });
    }
    write(&dir.join("mixing.csv"), &mix)?;
    write(&dir.join("layer_passes.csv"), &lp)?;
    write(&dir.join("layer_pass_distribution.csv"), &dist)?;
    write(&dir.join("layer_pass_intervals.csv"), &ivals)?;
    let seg = if case.species.len() == 2 {
        let (a, b) = (case.species[0].diameter, case.species[1].diameter);
        Some((case.xi, a.min(b) / a.max(b)))
    } else {
        None
    };
    let inputs = |shear| TumblerInputs {
        omega: case.omega,
        radius: case.radius,
        fill: case.fill,
        gravity: case.gravity,
        shear,
        segregation: seg,
    };
    let g = mean_sd(&gammas).0;
    let theory_measured = if g.is_finite() {
        tumbler(&inputs(TumblerShear::Given(g))).ok()
    } else {
        None
    };
    let bm = mean_sd(&betas).0;
    let d_mean = case
        .species
        .iter()
        .map(|s| s.volume_fraction * s.diameter)
        .sum::<f64>();
    let theory_eq32 = if bm.is_finite() {
        tumbler(&inputs(TumblerShear::Eq32 {
            d: d_mean,
            beta_m: bm.abs().to_radians(),
            beta_s: case.static_angle,
            c: case.c_visc,
        }))
        .ok()
    } else {
        None
    };
    let ppr: Vec<f64> = results
        .iter()
        .filter_map(|r| r.passes.map(|p| p.mean_passes_per_rotation))
        .collect();
    let f_e_measured = if ppr.is_empty() {
        None
    } else {
        Some(mean_sd(&ppr).0 / case.period())
    };
    let f_e_over = match (
        f_e_measured,
        theory_measured.as_ref().and_then(|t| t.f_crit),
    ) {
        (Some(fe), Some(fc)) => Some(fe / fc),
        _ => None,
    };
    let heights: Vec<f64> = results
        .iter()
        .filter_map(|r| r.passes.map(|p| p.peak_height))
        .collect();
    let positions: Vec<f64> = results
        .iter()
        .filter_map(|r| r.passes.map(|p| p.peak_position))
        .collect();
    let is_a: Vec<f64> = results.iter().map(|r| r.is_asymptotic).collect();
    Ok(DrumSummary {
        name: case.name.clone(),
        baffle: baffle_label(case),
        particles: recs.first().map_or((0, 0), |r| r.counts),
        revolutions: case.revolutions,
        froude: case.froude(),
        is_asymptotic: mean_sd(&is_a),
        peak_height: mean_sd(&heights),
        peak_position: mean_sd(&positions).0,
        interval_peak_height: mean_sd(
            &results
                .iter()
                .filter_map(|r| r.passes.map(|p| p.interval_peak_height))
                .collect::<Vec<_>>(),
        ),
        interval_peak_position: mean_sd(
            &results
                .iter()
                .filter_map(|r| r.passes.map(|p| p.interval_peak_position))
                .collect::<Vec<_>>(),
        )
        .0,
        replicas: results,
        theory_measured,
        theory_eq32,
        f_e_measured,
        f_e_over_f_crit_measured: f_e_over,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_layer_of_a_synthetic_field_is_found() {
        // A half-filled drum of R = 0.05 m turning at omega = 1 rad/s about +z, with a flat
        // surface at y = 0 and a linear layer of thickness 0.01 m: u_x = -2 (0.01 + y)/0.01...
        let case =
            crate::systems::drum::case::parse(crate::systems::drum::DRUM_TOML, Path::new("d.toml"))
                .unwrap();
        let r = case.radius;
        let n = 60;
        let h = 2.0 * r / n as f64;
        let centres: Vec<f64> = (0..n).map(|k| -r + (k as f64 + 0.5) * h).collect();
        let (delta, gamma) = (0.012, 12.0);
        let mut f = Field2d {
            time: 0.0,
            axes: [dem::fields::Axis::X, dem::fields::Axis::Y],
            centres: [centres.clone(), centres.clone()],
            cell_size: [h, h],
            periodic: [false, false],
            depth: case.depth,
            solid_fraction: vec![0.0; n * n],
            wall_fraction: vec![0.0; n * n],
            flow_fraction: vec![0.0; n * n],
            small_fraction: vec![0.0; n * n],
            species_fraction: Vec::new(),
            mass: vec![0.0; n * n],
            velocity: vec![[f64::NAN; 3]; n * n],
            temperature: vec![[0.0; 3]; n * n],
        };
        for i in 0..n {
            for j in 0..n {
                let (x, y) = (centres[i], centres[j]);
                if y < 0.0 && x * x + y * y < r * r {
                    let c = i * n + j;
                    f.flow_fraction[c] = 0.6;
                    f.mass[c] = 1.0;
                    // Layer: downslope (-x) at the surface, zero at y = -delta; bed: +x.
                    let u = if y > -delta {
                        -gamma * (delta + y)
                    } else {
                        -(y + delta)
                    };
                    f.velocity[c] = [u, 0.0, 0.0];
                }
            }
        }
        let l = measure_layer(&case, &f).unwrap();
        assert!(l.beta_m_deg.abs() < 1.0, "{l:?}");
        assert!((l.delta_0 - delta).abs() < 0.15 * delta, "{l:?}");
        assert!((l.gamma_dot_0 - gamma).abs() < 0.1 * gamma, "{l:?}");
    }
}
