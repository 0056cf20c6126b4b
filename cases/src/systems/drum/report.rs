//! The drum's results in words: the summary of one run and the table across the points of a
//! sweep (with the rank correlation of peak height and asymptotic mixing).

use super::analyse::DrumSummary;
use fitting::stats::spearman;
use std::fmt::Write as _;

/// The summary in words.
pub fn summary_text(s: &DrumSummary) -> String {
    let mut t = String::new();
    let o = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:.4}"));
    let _ = writeln!(
        t,
        "drum `{}`: baffle {}; {} particles, {} wall particles; Fr = {:.4}; {} revolutions, {} replica(s)",
        s.name,
        s.baffle,
        s.particles.0,
        s.particles.1,
        s.froude,
        s.revolutions,
        s.replicas.len()
    );
    for (k, r) in s.replicas.iter().enumerate() {
        let _ = writeln!(
            t,
            "replica {k}: IS {:.4} -> {:.4} (asymptotic {:.4} +- {:.4}, level from revolution {:.2}); Lacey {:.4}, RSD {:.4}",
            r.is_initial,
            r.is_final,
            r.is_asymptotic,
            r.is_asymptotic_sd,
            r.level_off_revolution,
            r.lacey_final,
            r.rsd_final
        );
        if let Some(p) = &r.passes {
            let _ = writeln!(
                t,
                "  layer passes over {:.2} rotations: {:.3} per rotation; rotations per pass peak {:.3} (height {:.4}, FWHM {:.3}); {:.1} % without a pass",
                p.rotations,
                p.mean_passes_per_rotation,
                p.peak_position,
                p.peak_height,
                p.fwhm,
                100.0 * p.no_pass_fraction
            );
            let _ = writeln!(
                t,
                "  {} entry-to-entry intervals: mean {:.3} rotations, peak {:.3} (height {:.4}, FWHM {:.3})",
                p.intervals,
                p.interval_mean,
                p.interval_peak_position,
                p.interval_peak_height,
                p.interval_fwhm
            );
        }
        if let Some(l) = &r.layer {
            let _ = writeln!(
                t,
                "  layer midpoint: delta_0 = {:.4e} m, gamma_dot_0 = {:.4} 1/s, beta_m = {:.2} deg, surface speed {:.4} m/s",
                l.delta_0, l.gamma_dot_0, l.beta_m_deg, l.surface_speed
            );
        }
    }
    let _ = writeln!(
        t,
        "asymptotic IS {:.4} +- {:.4}; layer-pass peak height {:.4} +- {:.4} at {:.3} rotations per pass; entry-interval peak height {:.4} +- {:.4} at {:.3} rotations",
        s.is_asymptotic.0,
        s.is_asymptotic.1,
        s.peak_height.0,
        s.peak_height.1,
        s.peak_position,
        s.interval_peak_height.0,
        s.interval_peak_height.1,
        s.interval_peak_position
    );
    if let Some(th) = &s.theory_measured {
        let _ = writeln!(
            t,
            "theory with the measured gamma_dot_0 = {:.4} 1/s: delta_0 = L (omega/gamma_dot_0)^1/2 = {:.4e} m, f_e = {:.4} 1/s, t_S = {} s, f_crit = {} 1/s",
            th.gamma_dot_0,
            th.delta_0,
            th.f_e,
            o(th.t_s),
            o(th.f_crit)
        );
    }
    if let Some(th) = &s.theory_eq32 {
        let _ = writeln!(
            t,
            "theory with eq. 3.2 (measured beta_m): gamma_dot_0 = {:.4} 1/s, delta_0 = {:.4e} m, f_e = {:.4} 1/s",
            th.gamma_dot_0, th.delta_0, th.f_e
        );
    }
    let _ = writeln!(
        t,
        "measured f_e (layer passes per second) = {}, f_e / f_crit = {}",
        o(s.f_e_measured),
        o(s.f_e_over_f_crit_measured)
    );
    t
}

/// One row per sweep point: label, asymptotic IS, the peak height and full width at half
/// maximum of the per-particle layer-pass distribution (rotations per pass, the source's
/// Fig. 17), the peak height of the entry-interval distribution, f_e/f_crit; sorted by the
/// asymptotic IS; with the Spearman rank correlations of each of the three shape measures
/// with the asymptotic IS (Fig. 19 of the source: a higher, narrower peak, a higher IS).
/// Returns the text and the correlation of the layer-pass peak height.
pub fn sweep_table(points: &[(String, &DrumSummary)]) -> (String, Option<f64>) {
    struct Row {
        label: String,
        is: (f64, f64),
        peak: (f64, f64),
        fwhm: f64,
        interval: (f64, f64),
        fe: Option<f64>,
    }
    let mut rows: Vec<Row> = points
        .iter()
        .map(|(l, s)| {
            let widths: Vec<f64> = s
                .replicas
                .iter()
                .filter_map(|r| r.passes.map(|p| p.fwhm))
                .collect();
            Row {
                label: l.clone(),
                is: s.is_asymptotic,
                peak: s.peak_height,
                fwhm: if widths.is_empty() {
                    f64::NAN
                } else {
                    widths.iter().sum::<f64>() / widths.len() as f64
                },
                interval: s.interval_peak_height,
                fe: s.f_e_over_f_crit_measured,
            }
        })
        .collect();
    rows.sort_by(|a, b| a.is.0.total_cmp(&b.is.0));
    let mut t = String::from(
        "point                          IS_asymptotic        pass_peak_height     pass_fwhm  interval_peak_height f_e/f_crit\n",
    );
    for r in &rows {
        let _ = writeln!(
            t,
            "{:<30} {:.4} +- {:.4}     {:.4} +- {:.4}     {:.4}     {:.4} +- {:.4}     {}",
            r.label,
            r.is.0,
            r.is.1,
            r.peak.0,
            r.peak.1,
            r.fwhm,
            r.interval.0,
            r.interval.1,
            r.fe.map_or("-".into(), |x| format!("{x:.3}"))
        );
    }
    let rank = |f: &dyn Fn(&Row) -> f64| -> (Option<f64>, usize) {
        let good: Vec<(f64, f64)> = rows
            .iter()
            .filter(|r| r.is.0.is_finite() && f(r).is_finite())
            .map(|r| (f(r), r.is.0))
            .collect();
        (spearman(&good), good.len())
    };
    let (rho, n) = rank(&|r| r.peak.0);
    let (rho_w, n_w) = rank(&|r| r.fwhm);
    let (rho_i, n_i) = rank(&|r| r.interval.0);
    let show = |x: Option<f64>| x.map_or("-".to_string(), |x| format!("{x:.3}"));
    let _ = writeln!(
        t,
        "Spearman rank correlation with the asymptotic IS: layer-pass peak height {} ({n} points), its FWHM {} ({n_w}), entry-interval peak height {} ({n_i})",
        show(rho),
        show(rho_w),
        show(rho_i)
    );
    (t, rho)
}
