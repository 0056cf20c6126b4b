//! The ratchet's analysis: the drift velocity of each species fitted over the steady part
//! of every realisation with its error by block averaging, the distance the source's Fig. 68
//! plots (the displacement over the reference time, 200 s, in device lengths), the extent of
//! separation `E_s` of eq. 5.3 ([`dem::fields::measures::extent_of_separation`]), and the
//! sweep over the tooth height (the shape of Fig. 68: its minimum and where the direction
//! of transport switches).
//!
//! **Drift and its error.** The steady part of a realisation (the samples from
//! `analysis.transient` on, one vibration period apart at the same phase) gives the
//! per-sample velocities `u_i = (X_{i+1} - X_i) / dt_s` of the mean displacement `X`; the
//! drift is their mean over every realisation (each realisation's end-to-end velocity,
//! averaged). The bed moves as a whole for a while (its centre of mass wanders on a flat
//! base too), so the `u_i` are correlated and `sigma / sqrt(n)` would be too small. Two
//! estimates are made and the larger is reported: `sigma sqrt(2 tau_int / n)` with the
//! integrated autocorrelation time pooled over the realisations
//! ([`dem::fields::correlation`]), and block averaging (the steady part of each realisation
//! cut into `analysis.blocks` blocks, the standard error of the block velocities). With
//! several realisations the spread of their own velocities is reported beside it. The
//! steady part is checked by the velocities of its first and second halves (`steady`: they
//! agree within twice their combined block error).
//! The difference between the species, (small - big) or, for equal sizes, (light - heavy)
//! as the source's Fig. 69, is blocked the same way from the difference of the mean
//! displacements, so that the motion the species share cancels in its error.

use super::case::RatchetCase;
use super::record::RatchetRecorder;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// A drift velocity with its error.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Drift {
    /// Drift velocity [m/s] (positive: towards the gentle sides).
    pub velocity: f64,
    /// Its standard error [m/s].
    pub velocity_err: f64,
    /// Blocks it was averaged over (all realisations).
    pub blocks: usize,
    /// The error from the blocks [m/s].
    pub block_err: f64,
    /// The error from the integrated autocorrelation time [m/s].
    pub correlation_err: f64,
    /// The integrated autocorrelation time of the per-sample velocities, in samples.
    pub tau_int: f64,
    /// Each realisation's velocity over its steady part [m/s].
    pub replica_velocities: Vec<f64>,
    /// Velocity of the first half of the steady part [m/s] and its error.
    pub first_half: [f64; 2],
    /// Velocity of the second half [m/s] and its error.
    pub second_half: [f64; 2],
    /// Whether the two halves agree within twice their combined error.
    pub steady: bool,
    /// Mean displacement at the end of the run over `L` (the run's own time, start-up
    /// included).
    pub distance_over_length: f64,
    /// `velocity * reference_time / L`: the distance of the source's Fig. 68 at the
    /// measured drift.
    pub reference_distance_over_length: f64,
    /// Its standard error.
    pub reference_distance_err: f64,
}

/// The drift of one species.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SpeciesDrift {
    /// Name.
    pub name: String,
    /// Diameter [m].
    pub diameter: f64,
    /// Density [kg/m^3].
    pub density: f64,
    /// Spheres.
    pub count: usize,
    /// Mean height over the steady part [m] (above the teeth's foot at rest).
    pub mean_height: f64,
    /// The drift.
    pub drift: Drift,
}

/// The difference of the two species' drifts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Difference {
    /// `small - big`, `light - heavy`, or the species' names.
    pub label: String,
    /// Index of the first species of the difference.
    pub first: usize,
    /// Index of the second.
    pub second: usize,
    /// The drift of the difference of their mean displacements.
    pub drift: Drift,
    /// `E_s` of eq. 5.3 over the steady time of the run, `(V_1 - V_2) t / L`.
    pub extent_of_separation: f64,
    /// Its standard error.
    pub extent_of_separation_err: f64,
    /// `E_s` over the reference time (the source's 200 s).
    pub extent_of_separation_reference: f64,
}

/// The summary of a ratchet run (`summary.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RatchetSummary {
    /// Case name.
    pub name: String,
    /// Tooth height `h/d`.
    pub tooth_height_over_d: f64,
    /// Asymmetry `a`.
    pub asymmetry: f64,
    /// Tooth length `w/d`.
    pub tooth_length_over_d: f64,
    /// `Gamma`.
    pub gamma: f64,
    /// Frequency [Hz].
    pub frequency: f64,
    /// Amplitude [m].
    pub amplitude: f64,
    /// `d`, the largest diameter [m].
    pub d: f64,
    /// Device length [m].
    pub length: f64,
    /// Device length over `d`.
    pub length_over_d: f64,
    /// Width over `d`.
    pub width_over_d: f64,
    /// Loading `N_h`.
    pub layers: f64,
    /// Realisations.
    pub replicas: usize,
    /// Free spheres.
    pub particles: usize,
    /// Wall spheres of the base.
    pub wall_spheres: usize,
    /// Time step [s].
    pub dt: f64,
    /// Simulated time of each realisation [s].
    pub duration: f64,
    /// Start-up left out of the fits [s].
    pub transient: f64,
    /// Time of the source's distances [s].
    pub reference_time: f64,
    /// The species.
    pub species: Vec<SpeciesDrift>,
    /// Their difference and `E_s`.
    pub difference: Difference,
    /// Warnings of the case (Gamma below 1).
    pub warnings: Vec<String>,
}

/// Why the analysis failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum AnalysisError {
    /// Too few samples after the transient.
    #[error(
        "realisation {realisation} has {samples} samples after `analysis.transient`, fewer than \
         the {blocks} blocks asked for"
    )]
    TooShort {
        /// Realisation.
        realisation: usize,
        /// Samples after the transient.
        samples: usize,
        /// Blocks.
        blocks: usize,
    },
}

/// Mean and its standard error (NaN below two values).
fn mean_se(v: &[f64]) -> [f64; 2] {
    let (m, sd) = fitting::stats::mean_std(v);
    let se = if v.len() < 2 {
        f64::NAN
    } else {
        sd / (v.len() as f64).sqrt()
    };
    [m, se]
}

/// The drift of the series `(t, X)` of every realisation over its samples from `transient`
/// on, in `blocks` blocks each; `length` and `reference_time` scale the distances.
pub fn drift(
    series: &[Vec<(f64, f64)>],
    transient: f64,
    blocks: usize,
    length: f64,
    reference_time: f64,
) -> Result<Drift, AnalysisError> {
    let mut all = Vec::new();
    let (mut first, mut second) = (Vec::new(), Vec::new());
    let mut replica = Vec::new();
    let mut end = Vec::new();
    let mut increments: Vec<Vec<f64>> = Vec::new();
    for (r, s) in series.iter().enumerate() {
        let i0 = s
            .iter()
            .position(|p| p.0 >= transient - 1e-9)
            .unwrap_or(s.len());
        let m = s.len().saturating_sub(i0 + 1);
        if m < blocks {
            return Err(AnalysisError::TooShort {
                realisation: r,
                samples: m,
                blocks,
            });
        }
        let v = |a: usize, b: usize| (s[b].1 - s[a].1) / (s[b].0 - s[a].0);
        for b in 0..blocks {
            let (a, e) = (i0 + b * m / blocks, i0 + (b + 1) * m / blocks);
            all.push(v(a, e));
            if b < blocks / 2 {
                first.push(v(a, e));
            } else {
                second.push(v(a, e));
            }
        }
        increments.push((i0..s.len() - 1).map(|i| v(i, i + 1)).collect());
        replica.push(v(i0, s.len() - 1));
        end.push(s[s.len() - 1].1);
    }
    let [velocity, block_err] = mean_se(&all);
    let flat: Vec<f64> = increments.iter().flatten().copied().collect();
    let n = flat.len();
    let mu = flat.iter().sum::<f64>() / n as f64;
    let sigma = (flat.iter().map(|u| (u - mu).powi(2)).sum::<f64>() / (n as f64 - 1.0)).sqrt();
    let max_lag = increments.iter().map(Vec::len).min().unwrap_or(0) / 2;
    let tau = dem::fields::correlation::pooled_integrated_time(&increments, max_lag)
        .map(|t| t.0)
        .unwrap_or(0.5);
    let correlation_err = dem::fields::correlation::window_mean_error(sigma, tau, n);
    let velocity_err = block_err.max(correlation_err);
    let (f, g) = (mean_se(&first), mean_se(&second));
    let combined = (f[1].powi(2) + g[1].powi(2)).sqrt();
    Ok(Drift {
        velocity,
        velocity_err,
        blocks: all.len(),
        block_err,
        correlation_err,
        tau_int: tau,
        replica_velocities: replica,
        first_half: f,
        second_half: g,
        steady: (f[0] - g[0]).abs() <= 2.0 * combined + 1e-9 * f[0].abs().max(g[0].abs()),
        distance_over_length: end.iter().sum::<f64>() / end.len() as f64 / length,
        reference_distance_over_length: velocity * reference_time / length,
        reference_distance_err: velocity_err * reference_time / length,
    })
}

/// Which species comes first in the difference, and its label: the smaller (eq. 5.3's
/// small - big) or, for equal sizes, the lighter (the source's light - heavy).
pub fn order(case: &RatchetCase) -> (usize, usize, String) {
    let (a, b) = (&case.species[0], &case.species[1]);
    let (ra, rb) = (case.density(0), case.density(1));
    if (a.diameter - b.diameter).abs() > 1e-9 * a.diameter.max(b.diameter) {
        let (i, j) = if a.diameter < b.diameter {
            (0, 1)
        } else {
            (1, 0)
        };
        (i, j, "small - big".into())
    } else if (ra - rb).abs() > 1e-9 * ra.max(rb) {
        let (i, j) = if ra < rb { (0, 1) } else { (1, 0) };
        (i, j, "light - heavy".into())
    } else {
        (0, 1, format!("{} - {}", a.name, b.name))
    }
}

/// The analysis of all realisations of `case`.
pub fn analyse(
    case: &RatchetCase,
    recs: &[RatchetRecorder],
) -> Result<RatchetSummary, AnalysisError> {
    let (l, tr, b, t_ref) = (
        case.length,
        case.transient,
        case.blocks,
        case.reference_time,
    );
    let series = |f: &dyn Fn(&super::record::Sample) -> f64| -> Vec<Vec<(f64, f64)>> {
        recs.iter()
            .map(|r| r.samples.iter().map(|s| (s.t, f(s))).collect())
            .collect()
    };
    let mut species = Vec::new();
    for (k, sp) in case.species.iter().enumerate() {
        let d = drift(&series(&|s| s.dx[k]), tr, b, l, t_ref)?;
        let heights: Vec<f64> = recs
            .iter()
            .flat_map(|r| {
                r.samples
                    .iter()
                    .filter(|s| s.t >= tr - 1e-9)
                    .map(|s| s.z[k])
            })
            .collect();
        species.push(SpeciesDrift {
            name: sp.name.clone(),
            diameter: sp.diameter,
            density: case.density(k),
            count: sp.count,
            mean_height: heights.iter().sum::<f64>() / heights.len().max(1) as f64,
            drift: d,
        });
    }
    let (i, j, label) = order(case);
    let dd = drift(&series(&|s| s.dx[i] - s.dx[j]), tr, b, l, t_ref)?;
    let steady_time = case.duration - tr;
    let es = |t: f64| {
        dem::fields::measures::extent_of_separation(
            species[i].drift.velocity,
            species[j].drift.velocity,
            t,
            l,
        )
        .expect("the device length is positive")
    };
    let difference = Difference {
        label,
        first: i,
        second: j,
        extent_of_separation: es(steady_time),
        extent_of_separation_err: dd.velocity_err * steady_time / l,
        extent_of_separation_reference: es(t_ref),
        drift: dd,
    };
    Ok(RatchetSummary {
        name: case.name.clone(),
        tooth_height_over_d: case.tooth_height / case.d,
        asymmetry: case.asymmetry,
        tooth_length_over_d: case.tooth_length / case.d,
        gamma: case.gamma,
        frequency: case.frequency,
        amplitude: case.amplitude,
        d: case.d,
        length: l,
        length_over_d: l / case.d,
        width_over_d: case.width / case.d,
        layers: case.layers,
        replicas: recs.len(),
        particles: case.particle_count(),
        wall_spheres: recs.first().map(|r| r.wall_spheres).unwrap_or(0),
        dt: recs.first().map(|r| r.dt).unwrap_or(f64::NAN),
        duration: case.duration,
        transient: tr,
        reference_time: t_ref,
        species,
        difference,
        warnings: case.warnings.clone(),
    })
}

/// `drift.csv`: one row per species and one for the difference.
pub fn drift_csv(s: &RatchetSummary) -> String {
    let mut out = String::from(
        "what,velocity_m_s,velocity_err_m_s,first_half_m_s,second_half_m_s,steady,\
         distance_over_L,reference_distance_over_L,reference_distance_err\n",
    );
    let mut row = |what: &str, d: &Drift| {
        let _ = writeln!(
            out,
            "{what},{},{},{},{},{},{},{},{}",
            d.velocity,
            d.velocity_err,
            d.first_half[0],
            d.second_half[0],
            d.steady,
            d.distance_over_length,
            d.reference_distance_over_length,
            d.reference_distance_err
        );
    };
    for sp in &s.species {
        row(&sp.name, &sp.drift);
    }
    row(&s.difference.label.replace(' ', ""), &s.difference.drift);
    out
}

/// The summary in words.
pub fn summary_text(s: &RatchetSummary) -> String {
    let mut out = String::new();
    for w in &s.warnings {
        let _ = writeln!(out, "warning: {w}");
    }
    let _ = writeln!(
        out,
        "ratchet `{}`: h/d = {:.3}, a = {}, w/d = {}, {} teeth (L = {:.0} d, W = {:.1} d), \
         Gamma = {} at {} Hz (A = {:.2} mm), N_h = {}, {} spheres on {} wall spheres, \
         dt = {:.3e} s",
        s.name,
        s.tooth_height_over_d,
        s.asymmetry,
        s.tooth_length_over_d,
        (s.length_over_d / s.tooth_length_over_d).round(),
        s.length_over_d,
        s.width_over_d,
        s.gamma,
        s.frequency,
        s.amplitude * 1e3,
        s.layers,
        s.particles,
        s.wall_spheres,
        s.dt
    );
    let _ = writeln!(
        out,
        "{} realisation(s) of {} s, drift fitted after {} s; distances scaled by L, at the \
         measured drift over the reference {} s (the source's Fig. 68)",
        s.replicas, s.duration, s.transient, s.reference_time
    );
    let mut rows = vec![vec![
        "species".to_string(),
        "d (mm)".into(),
        "rho".into(),
        "drift (mm/s)".into(),
        "halves (mm/s)".into(),
        "x(end)/L".into(),
        format!("x({} s)/L", s.reference_time),
    ]];
    let mut row = |name: &str, d: Option<(f64, f64)>, dr: &Drift| {
        rows.push(vec![
            name.to_string(),
            d.map(|d| format!("{:.3}", d.0 * 1e3)).unwrap_or_default(),
            d.map(|d| format!("{:.0}", d.1)).unwrap_or_default(),
            format!("{:+.3} +- {:.3}", dr.velocity * 1e3, dr.velocity_err * 1e3),
            format!(
                "{:+.3} / {:+.3}{}",
                dr.first_half[0] * 1e3,
                dr.second_half[0] * 1e3,
                if dr.steady { "" } else { " (not steady)" }
            ),
            format!("{:+.3}", dr.distance_over_length),
            format!(
                "{:+.2} +- {:.2}",
                dr.reference_distance_over_length, dr.reference_distance_err
            ),
        ]);
    };
    for sp in &s.species {
        row(&sp.name, Some((sp.diameter, sp.density)), &sp.drift);
    }
    row(&s.difference.label, None, &s.difference.drift);
    out.push_str(&crate::cli::output::table(&rows));
    let _ = writeln!(
        out,
        "E_s ({}) = {:+.3} +- {:.3} over the {} s fitted, {:+.2} over {} s",
        s.difference.label,
        s.difference.extent_of_separation,
        s.difference.extent_of_separation_err,
        s.duration - s.transient,
        s.difference.extent_of_separation_reference,
        s.reference_time
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(v: f64, noise: &[f64]) -> Vec<(f64, f64)> {
        (0..=40)
            .map(|i| {
                let t = 0.25 * i as f64;
                (t, v * t + noise[i % noise.len()])
            })
            .collect()
    }

    #[test]
    fn drift_of_a_line_is_its_slope_with_the_block_scatter() {
        let d = drift(&[line(-0.01, &[0.0])], 2.0, 4, 0.1, 200.0).unwrap();
        assert!((d.velocity + 0.01).abs() < 1e-12);
        assert!(d.velocity_err < 1e-12 && d.steady);
        assert!((d.reference_distance_over_length + 20.0).abs() < 1e-9);
        assert!((d.distance_over_length + 1.0).abs() < 1e-9);
        // noise makes the blocks differ: an error that is not zero
        let d = drift(
            &[line(0.0, &[0.0, 1e-3, -2e-3]), line(0.0, &[1e-3, 0.0])],
            2.0,
            4,
            0.1,
            200.0,
        )
        .unwrap();
        assert_eq!(d.blocks, 8);
        assert!(d.velocity_err > 0.0 && d.velocity.abs() < 3.0 * d.velocity_err);
        assert_eq!(d.replica_velocities.len(), 2);
        let e = drift(&[line(0.0, &[0.0])], 9.5, 4, 0.1, 200.0).unwrap_err();
        assert!(e.to_string().contains("2 samples"), "{e}");
    }
}
