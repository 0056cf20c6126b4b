//! The chute-length sweep: peak height per species against L and the DEM critical length.
//!
//! Rule (reproducible, docs/validation.md "Finite chute"): for the smallest species, whose
//! distribution widens with L (Fig. 39), take the peak height P(L) at each length; the plateau
//! is P at the longest length, the drop `P(L_min) - P(L_max)`; L_crit is the first length at
//! which `P(L) - P(L_max)` has fallen to 10 % of the drop, linearly interpolated between the
//! two lengths that bracket it. The plateau must be there: where the last interval still
//! falls by more than 10 % of the drop, the curve has not levelled inside the sweep and no
//! L_crit is read (the longest length would otherwise always pass for the plateau). The
//! rule is applied to each replica's peak heights (replica k of every length) and to their
//! mean; the uncertainty is the replicas' standard deviation.
//!
//! A length whose distribution of any species peaks at an end bin of the tray
//! ([`super::analyse::SpeciesDeposit::peak_at_tray_end`]: the stream reaches the far wall)
//! is not a point of the curve: both rules read only the lengths before the first such one,
//! and the text says which were left out.
//!
//! Second rule, the source's Fig. 40(b): the degree of mixing R of eq. 4.10 (the large
//! species' FWHM over the sum of both FWHMs) against L; L_crit(R) is the first length at which
//! R has fallen to the source's segregated value 0.25, linearly interpolated, per replica and
//! for the mean, with the replicas' standard deviation.

use super::analyse::{SEGREGATED_R, SOURCE_L_CRIT_DEM, SOURCE_L_CRIT_THEORY, Summary};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// The fraction of the drop left at L_crit.
pub const PLATEAU_FRACTION: f64 = 0.1;

/// The sweep's result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepResult {
    /// Chute lengths [m], ascending.
    pub lengths: Vec<f64>,
    /// Species names.
    pub species: Vec<String>,
    /// Mean peak height `[length][species]` [%].
    pub peak_height: Vec<Vec<f64>>,
    /// Its replica standard deviation `[length][species]` [%].
    pub peak_height_std: Vec<Vec<f64>>,
    /// The species the rule reads (the smallest).
    pub rule_species: String,
    /// L_crit of the mean peak heights [m] (`None`: no drop, or it never levels).
    pub l_crit: Option<f64>,
    /// L_crit of each replica [m].
    pub l_crit_replicas: Vec<Option<f64>>,
    /// Standard deviation of the replicas' L_crit [m] (`None` with fewer than two).
    pub l_crit_std: Option<f64>,
    /// Eq. 4.9 with the shear rate and U_avg measured in the DEM, per length [m].
    pub l_crit_eq49: Vec<Option<f64>>,
    /// (b): the 2D steady solver with the periodic-chute fit, per length [m].
    #[serde(default)]
    pub l_crit_2d: Vec<Option<f64>>,
    /// Degree of mixing R (eq. 4.10), replica mean per length (`None`: no deposit of both).
    #[serde(default)]
    pub mixing_r: Vec<Option<f64>>,
    /// Its replica standard deviation per length.
    #[serde(default)]
    pub mixing_r_std: Vec<f64>,
    /// L_crit of the mean R curve: the first length with `R <= 0.25` [m].
    #[serde(default)]
    pub l_crit_r: Option<f64>,
    /// The same for each replica [m].
    #[serde(default)]
    pub l_crit_r_replicas: Vec<Option<f64>>,
    /// Per length: whether a species' distribution peaks at an end bin of the tray (such a
    /// length and the longer ones are left out of both L_crit rules).
    #[serde(default)]
    pub at_tray_end: Vec<bool>,
    /// Standard deviation of the replicas' L_crit(R) [m] (`None` with fewer than two).
    #[serde(default)]
    pub l_crit_r_std: Option<f64>,
}

/// The first length at which `r(L)` has fallen to `threshold`, linearly interpolated between
/// the two lengths that bracket it (lengths ascending); `None` if it never does, or if it is
/// already there at the shortest length (no crossing inside the sweep).
pub fn first_crossing_below(lengths: &[f64], r: &[f64], threshold: f64) -> Option<f64> {
    if lengths.len() != r.len()
        || r.first()
            .is_none_or(|r0| r0.partial_cmp(&threshold) != Some(std::cmp::Ordering::Greater))
    {
        return None;
    }
    (1..r.len()).find(|&k| r[k] <= threshold).map(|k| {
        let (a, b) = (r[k - 1], r[k]);
        lengths[k - 1] + (a - threshold) / (a - b) * (lengths[k] - lengths[k - 1])
    })
}

/// The sample standard deviation of the values found (`None` with fewer than two).
fn std_of_found(values: &[Option<f64>]) -> Option<f64> {
    let got: Vec<f64> = values.iter().flatten().copied().collect();
    (got.len() >= 2).then(|| fitting::stats::mean_std(&got).1)
}

/// L_crit of one peak-height curve `P(L)` (lengths ascending); see the module doc.
pub fn l_crit_rule(lengths: &[f64], p: &[f64]) -> Option<f64> {
    let n = lengths.len();
    if n < 3 || p.len() != n {
        return None;
    }
    let plateau = p[n - 1];
    let drop = p[0] - plateau;
    if drop.is_nan() || drop <= 0.0 {
        return None;
    }
    let target = PLATEAU_FRACTION * drop;
    if p[n - 2] - plateau > target {
        return None;
    }
    for k in 1..n {
        let e = p[k] - plateau;
        if e <= target {
            let e0 = p[k - 1] - plateau;
            let f = if e0 > e {
                (e0 - target) / (e0 - e)
            } else {
                1.0
            };
            return Some(lengths[k - 1] + f * (lengths[k] - lengths[k - 1]));
        }
    }
    None
}

/// The sweep analysis over `(L, summary)` points (any order).
pub fn analyse_lengths(points: &[(f64, &Summary)]) -> Option<SweepResult> {
    let mut pts: Vec<(f64, &Summary)> = points.to_vec();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let first = pts.first()?.1;
    let names: Vec<String> = first.species.iter().map(|s| s.name.clone()).collect();
    let rule = first.small;
    let at_tray_end: Vec<bool> = pts
        .iter()
        .map(|p| p.1.species.iter().any(|s| s.peak_at_tray_end))
        .collect();
    // The lengths the rules read: those before the first whose deposit is cut by the tray.
    let usable = at_tray_end.iter().position(|&b| b).unwrap_or(pts.len());
    let lengths: Vec<f64> = pts.iter().map(|p| p.0).collect();
    let rule_lengths = &lengths[..usable];
    let peak = |f: &dyn Fn(&super::analyse::SpeciesDeposit) -> f64| -> Vec<Vec<f64>> {
        pts.iter()
            .map(|p| p.1.species.iter().map(f).collect())
            .collect()
    };
    let peak_height = peak(&|s| s.peak_height);
    let peak_height_std = peak(&|s| s.peak_height_std);
    let mean: Vec<f64> = peak_height.iter().map(|r| r[rule]).collect();
    let reps = pts
        .iter()
        .map(|p| p.1.species[rule].peak_heights.len())
        .min()
        .unwrap_or(0);
    let l_crit_replicas: Vec<Option<f64>> = (0..reps)
        .map(|k| {
            let p: Vec<f64> = pts[..usable]
                .iter()
                .map(|p| p.1.species[rule].peak_heights[k])
                .collect();
            l_crit_rule(rule_lengths, &p)
        })
        .collect();
    let l_crit_std = std_of_found(&l_crit_replicas);
    let mixing_r: Vec<Option<f64>> = pts.iter().map(|p| p.1.mixing_r).collect();
    let r_reps = pts.iter().map(|p| p.1.mixing_rs.len()).min().unwrap_or(0);
    let l_crit_r_replicas: Vec<Option<f64>> = (0..r_reps)
        .map(|k| {
            let r: Vec<f64> = pts[..usable].iter().map(|p| p.1.mixing_rs[k]).collect();
            first_crossing_below(rule_lengths, &r, SEGREGATED_R)
        })
        .collect();
    let l_crit_r = mixing_r[..usable]
        .iter()
        .copied()
        .collect::<Option<Vec<f64>>>()
        .and_then(|r| first_crossing_below(rule_lengths, &r, SEGREGATED_R));
    Some(SweepResult {
        l_crit_r,
        l_crit_r_std: std_of_found(&l_crit_r_replicas),
        l_crit_r_replicas,
        mixing_r_std: pts.iter().map(|p| p.1.mixing_r_std).collect(),
        mixing_r,
        l_crit: l_crit_rule(rule_lengths, &mean[..usable]),
        at_tray_end,
        lengths,
        rule_species: names[rule].clone(),
        species: names,
        peak_height,
        peak_height_std,
        l_crit_replicas,
        l_crit_std,
        l_crit_eq49: pts.iter().map(|p| p.1.l_crit_eq49).collect(),
        l_crit_2d: pts.iter().map(|p| p.1.l_crit_2d).collect(),
    })
}

/// The sweep in words, beside the source's 5.4 m (DEM) and 4.0 m (eq. 4.9).
pub fn sweep_text(r: &SweepResult) -> String {
    let mut t = String::from("chute-length sweep: peak height [%] per species\n  L [m]");
    for s in &r.species {
        let _ = write!(t, " {s:>16}");
    }
    let with_2d = r.l_crit_2d.iter().any(Option::is_some);
    t.push_str("   R (eq. 4.10)   eq.4.9 L_crit [m]");
    t.push_str(if with_2d {
        "   2D solver L_crit [m]\n"
    } else {
        "\n"
    });
    for (k, l) in r.lengths.iter().enumerate() {
        let _ = write!(t, "  {l:5.2}");
        for s in 0..r.species.len() {
            let _ = write!(
                t,
                " {:8.2} +- {:5.2}",
                r.peak_height[k][s], r.peak_height_std[k][s]
            );
        }
        let cell = |v: Option<f64>| v.map_or_else(|| "-".to_string(), |x| format!("{x:.3}"));
        let rk = match r.mixing_r.get(k).copied().flatten() {
            Some(v) => format!(
                "{v:.3} +- {:.3}",
                r.mixing_r_std.get(k).copied().unwrap_or(0.0)
            ),
            None => "-".to_string(),
        };
        let _ = write!(t, "   {rk:>12}   {:>17}", cell(r.l_crit_eq49[k]));
        if with_2d {
            let _ = write!(t, "   {:>21}", cell(r.l_crit_2d.get(k).copied().flatten()));
        }
        if r.at_tray_end.get(k).copied().unwrap_or(false) {
            t.push_str("   (peak at the tray's end: left out of the L_crit rules)");
        }
        t.push('\n');
    }
    match r.l_crit {
        Some(l) => {
            let _ = write!(
                t,
                "  DEM L_crit ({}, 10 % of the drop left): {l:.3} m",
                r.rule_species
            );
            if let Some(s) = r.l_crit_std {
                let _ = write!(t, " +- {s:.3} m (replicas)");
            }
            let _ = writeln!(
                t,
                "; ratio to the source's DEM {SOURCE_L_CRIT_DEM} m: {:.3}, to its eq. 4.9 {SOURCE_L_CRIT_THEORY} m: {:.3}",
                l / SOURCE_L_CRIT_DEM,
                l / SOURCE_L_CRIT_THEORY
            );
        }
        None => {
            t.push_str("  DEM L_crit: not resolved (no drop of the peak height, or still falling at the longest length: no plateau)\n")
        }
    }
    match r.l_crit_r {
        Some(l) => {
            let _ = write!(
                t,
                "  DEM L_crit (degree of mixing R falls to {SEGREGATED_R}, Fig. 40b): {l:.3} m"
            );
            if let Some(s) = r.l_crit_r_std {
                let _ = write!(t, " +- {s:.3} m (replicas)");
            }
            t.push('\n');
        }
        None => {
            let _ = writeln!(
                t,
                "  DEM L_crit (R <= {SEGREGATED_R}): not reached inside the sweep"
            );
        }
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A length's summary with one species of peak height `peak` (one replica).
    fn point(peak: f64, at_end: bool) -> Summary {
        Summary::of_one_species("d6", vec![peak], 1, if at_end { 1 } else { 4 }, at_end)
    }

    #[test]
    fn lengths_whose_deposit_piles_at_the_tray_end_are_left_out_of_the_rule() {
        // 1-4 m level off at 20 %; at 5 m the stream reaches the far wall and the pile there
        // reads 25 %: a rise that would otherwise set the "plateau".
        let peaks = [
            (40.0, false),
            (30.0, false),
            (21.0, false),
            (20.0, false),
            (25.0, true),
        ];
        let sums: Vec<Summary> = peaks.iter().map(|&(p, e)| point(p, e)).collect();
        let pts: Vec<(f64, &Summary)> = sums
            .iter()
            .enumerate()
            .map(|(k, s)| ((k + 1) as f64, s))
            .collect();
        let r = analyse_lengths(&pts).unwrap();
        assert_eq!(r.at_tray_end, vec![false, false, false, false, true]);
        let want = l_crit_rule(&[1.0, 2.0, 3.0, 4.0], &[40.0, 30.0, 21.0, 20.0]);
        assert!(want.is_some());
        assert_eq!(r.l_crit, want);
        assert_eq!(r.l_crit_replicas, vec![want]);
        assert!(sweep_text(&r).contains("peak at the tray's end: left out of the L_crit rules"));
    }

    #[test]
    fn rule_interpolates_where_the_drop_levels() {
        // drop 40 -> 10; 10 % of the drop (3) is reached between 4 and 5 m
        let l = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0];
        let p = [40.0, 30.0, 22.0, 16.0, 12.0, 10.5, 10.0];
        let x = l_crit_rule(&l, &p).unwrap();
        // at 4 m: 6 above the plateau, at 5 m: 2; 3 at 4 + (6 - 3) / (6 - 2) = 4.75
        assert!((x - 4.75).abs() < 1e-12, "{x}");
        // no drop: none
        assert_eq!(l_crit_rule(&l, &[10.0; 7]), None);
        // too few lengths
        assert_eq!(l_crit_rule(&l[..2], &p[..2]), None);
        // still falling at the longest length (5.2 of a 16.2 drop in the last interval):
        // no plateau inside the sweep, so no L_crit
        let still = [41.7, 39.6, 33.0, 30.7, 25.5];
        assert_eq!(l_crit_rule(&l[..5], &still), None);
    }

    #[test]
    fn r_rule_finds_the_first_crossing() {
        let l = [0.5, 1.0, 2.0, 4.0];
        // 0.45 -> 0.35 -> 0.20: 0.25 is crossed 2/3 of the way from 1 to 2 m
        let x = first_crossing_below(&l, &[0.45, 0.35, 0.20, 0.30], 0.25).unwrap();
        assert!((x - (1.0 + 2.0 / 3.0)).abs() < 1e-12, "{x}");
        // never reached, or already there at the shortest length: no crossing inside
        assert_eq!(first_crossing_below(&l, &[0.5, 0.45, 0.4, 0.3], 0.25), None);
        assert_eq!(first_crossing_below(&l, &[0.2, 0.1, 0.1, 0.1], 0.25), None);
    }
}
