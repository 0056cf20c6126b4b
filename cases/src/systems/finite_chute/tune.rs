//! Tuning one number of the case (the `plastic` model's yield stress, as the source does in
//! section 4.4.1.1) to a measured deposit: `segflow sweep CASE --vary KEY=V1,V2,...` with
//! `compare.measured` set runs the case at every value; this module scores each point against
//! the measured mass fractions and reads the best value off the scores.
//!
//! Objective (docs/validation.md "Finite chute", "Yield-stress tuning"): for every measured
//! species and bin, `chi^2 = sum (f - m)^2 / (p (1 - p) / N + e^2)` with `f` and `m` the DEM's
//! and the measured mass fractions (as fractions of 1, the measured ones normalised to sum to
//! 1), `N` the DEM spheres of that species counted in bins (all replicas), `p = (f + m) / 2`
//! (floored at `1 / (2 N)`) the pooled fraction whose multinomial variance is the DEM's
//! counting noise, and `e` the measured standard error where the file gives a `NAME_err`
//! column (otherwise 0). Degrees of freedom: `bins - 1` per species (the fractions sum to
//! one), minus the one tuned parameter. Beside it, each point's two-sample K-S `k` and `p`
//! against the measured distribution (the source's Table 4 criterion).
//!
//! Estimate: on `ln(value)` when every value is positive (a yield stress spans decades),
//! otherwise on the value, the least-squares parabola through the grid minimum of `chi^2` and
//! up to two neighbours on each side; its vertex is the tuned value and `Delta chi^2 = s^2` its 68 % interval, with
//! `s^2 = max(1, chi^2_min / dof)` (the usual scale factor when the minimum is a poor fit).
//! A minimum at the end of the grid, or a parabola that opens downward, gives no value and
//! says how to extend the grid.

use super::analyse::{SpeciesDeposit, Summary};
use super::compare::MeasuredSpecies;
use fitting::stats::chi2_sf;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// Grid points on each side of the minimum that the parabola is fitted through.
pub const NEIGHBOURS: usize = 2;

/// One point's score against the measured distribution.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TunePoint {
    /// The varied value.
    pub value: f64,
    /// `chi^2` of the DEM deposit against the measured one.
    pub chi2: f64,
    /// Bins compared (all species).
    pub bins: usize,
    /// The K-S statistic `k` per measured species (landing x, binned), in the order of the
    /// measured file.
    pub ks_k: Vec<f64>,
    /// The K-S p value per measured species.
    pub ks_p: Vec<f64>,
    /// The grid point with the highest K-S p (the source's criterion) is this one.
    pub best_ks: bool,
}

/// The tuning's result (`tune.json` in the sweep folder).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TuneResult {
    /// The varied key.
    pub key: String,
    /// `"log"` (the parabola in `ln(value)`) or `"linear"`.
    pub scale: String,
    /// The measured species compared.
    pub species: Vec<String>,
    /// The points, ascending in value.
    pub points: Vec<TunePoint>,
    /// Degrees of freedom of `chi^2` at the minimum (bins - species - 1).
    pub dof: usize,
    /// The tuned value (`None`: not bracketed by the grid, see `note`).
    pub best: Option<f64>,
    /// Its 68 % interval `[low, high]`.
    pub interval: Option<[f64; 2]>,
    /// `chi^2` of the parabola at its vertex.
    pub chi2_min: Option<f64>,
    /// The goodness of fit at the minimum, `P(chi^2 > chi2_min)` with `dof`.
    pub p_value: Option<f64>,
    /// The scale factor `s` applied to the interval (`>= 1`).
    pub scale_factor: Option<f64>,
    /// Why there is no value, or how far to trust it.
    pub note: String,
    /// `--set KEY=VALUE` to reuse the tuned value in the other cases.
    pub reuse: Option<String>,
}

/// `chi^2` and the bins compared of one point (see the module doc).
pub fn chi2_point(deposit: &[SpeciesDeposit], measured: &[MeasuredSpecies]) -> (f64, usize) {
    let mut chi2 = 0.0;
    let mut bins = 0;
    for m in measured {
        let d = &deposit[m.species];
        let n = d.in_bins as f64;
        let total: f64 = m.fraction.iter().sum();
        if n <= 0.0 || total <= 0.0 {
            continue;
        }
        for (b, (&f, &mf)) in d.fraction.iter().zip(&m.fraction).enumerate() {
            let f = f / 100.0;
            let mf = mf / total;
            let p = (0.5 * (f + mf)).clamp(0.5 / n, 1.0 - 0.5 / n);
            let e = m.err.as_ref().map_or(0.0, |e| e[b] / total);
            chi2 += (f - mf).powi(2) / (p * (1.0 - p) / n + e * e);
            bins += 1;
        }
    }
    (chi2, bins)
}

/// The least-squares parabola `y = a (x - x0)^2 + c` through the points (at least three
/// distinct `x`): `(x0, a, c)`, `None` unless it opens upward.
fn parabola(x: &[f64], y: &[f64]) -> Option<(f64, f64, f64)> {
    // normal equations of y = p0 + p1 u + p2 u^2 about the mean of x (conditioning)
    let n = x.len() as f64;
    let xm = x.iter().sum::<f64>() / n;
    let mut m = [[0.0; 3]; 3];
    let mut r = [0.0; 3];
    for (&xi, &yi) in x.iter().zip(y) {
        let u = xi - xm;
        let b = [1.0, u, u * u];
        for i in 0..3 {
            r[i] += b[i] * yi;
            for j in 0..3 {
                m[i][j] += b[i] * b[j];
            }
        }
    }
    // Cramer's rule on the 3 x 3 system
    let det = |m: &[[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(&m);
    if d.abs() < 1e-300 {
        return None;
    }
    let mut p = [0.0; 3];
    for (k, pk) in p.iter_mut().enumerate() {
        let mut mk = m;
        for i in 0..3 {
            mk[i][k] = r[i];
        }
        *pk = det(&mk) / d;
    }
    let a = p[2];
    if !(a.is_finite() && a > 0.0) {
        return None;
    }
    let u0 = -p[1] / (2.0 * a);
    Some((xm + u0, a, p[0] - a * u0 * u0))
}

/// Scores the points and tunes the value. `points`: `(value, summary)`; `measured`: the
/// measured distribution as the case reads it; `names`: the case's species names.
pub fn tune(
    key: &str,
    points: &[(f64, &Summary)],
    measured: &[MeasuredSpecies],
    names: &[String],
) -> Option<TuneResult> {
    if points.is_empty() || measured.is_empty() {
        return None;
    }
    let mut pts: Vec<(f64, &Summary)> = points.to_vec();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let log = pts.iter().all(|p| p.0 > 0.0);
    let species: Vec<String> = measured.iter().map(|m| names[m.species].clone()).collect();
    let mut scored: Vec<TunePoint> = pts
        .iter()
        .map(|(v, s)| {
            let (chi2, bins) = chi2_point(&s.species, measured);
            let ks: Vec<(f64, f64)> = species
                .iter()
                .filter_map(|n| {
                    let what = format!("DEM vs measured, {n} (binned)");
                    s.ks.iter().find(|k| k.what == what).map(|k| (k.k, k.p))
                })
                .collect();
            TunePoint {
                value: *v,
                chi2,
                bins,
                ks_k: ks.iter().map(|k| k.0).collect(),
                ks_p: ks.iter().map(|k| k.1).collect(),
                best_ks: false,
            }
        })
        .collect();
    let ks_score = |p: &TunePoint| p.ks_p.iter().copied().fold(f64::INFINITY, f64::min);
    if let Some(k) = (0..scored.len())
        .filter(|&k| !scored[k].ks_p.is_empty())
        .max_by(|&a, &b| ks_score(&scored[a]).total_cmp(&ks_score(&scored[b])))
    {
        scored[k].best_ks = true;
    }
    let bins = scored.iter().map(|p| p.bins).max().unwrap_or(0);
    let dof = bins.saturating_sub(species.len() + 1).max(1);
    let mut r = TuneResult {
        key: key.to_string(),
        scale: if log { "log" } else { "linear" }.into(),
        species,
        dof,
        best: None,
        interval: None,
        chi2_min: None,
        p_value: None,
        scale_factor: None,
        note: String::new(),
        reuse: None,
        points: scored,
    };
    let n = r.points.len();
    let kmin = (0..n).min_by(|&a, &b| r.points[a].chi2.total_cmp(&r.points[b].chi2))?;
    if n < 3 {
        r.note = "fewer than three values: give at least three, bracketing the best one".into();
        return Some(r);
    }
    if kmin == 0 || kmin == n - 1 {
        let side = if kmin == 0 { "below" } else { "above" };
        r.note = format!(
            "the smallest chi^2 is at the {} end of the grid ({} = {}): extend the values {side} it",
            if kmin == 0 { "lower" } else { "upper" },
            key,
            r.points[kmin].value
        );
        return Some(r);
    }
    let tx = |v: f64| if log { v.ln() } else { v };
    let fx = |x: f64| if log { x.exp() } else { x };
    // the grid minimum and up to two neighbours on each side
    let window = kmin.saturating_sub(NEIGHBOURS)..(kmin + NEIGHBOURS + 1).min(n);
    let x: Vec<f64> = r.points[window.clone()]
        .iter()
        .map(|p| tx(p.value))
        .collect();
    let y: Vec<f64> = r.points[window].iter().map(|p| p.chi2).collect();
    let Some((x0, a, c)) = parabola(&x, &y) else {
        r.note = "chi^2 is not convex about its grid minimum: refine the grid there".into();
        return Some(r);
    };
    let c = c.max(0.0);
    let s2 = (c / dof as f64).max(1.0);
    let half = (s2 / a).sqrt();
    r.best = Some(fx(x0));
    r.interval = Some([fx(x0 - half), fx(x0 + half)]);
    r.chi2_min = Some(c);
    r.p_value = Some(chi2_sf(c, dof as f64));
    r.scale_factor = Some(s2.sqrt());
    r.note = if s2 > 1.0 {
        format!(
            "chi^2 / dof = {:.2} at the minimum: the interval is widened by {:.2}; the deposit differs from the measured one beyond the DEM's counting noise",
            c / dof as f64,
            s2.sqrt()
        )
    } else {
        "the best value fits the measured deposit within the DEM's counting noise".into()
    };
    r.reuse = Some(format!("--set {key}={:.4e}", fx(x0)));
    Some(r)
}

/// The tuning in words.
pub fn tune_text(r: &TuneResult) -> String {
    let mut t = format!(
        "tuning `{}` to the measured deposit ({}; chi^2 of the mass fractions, K-S per species)\n",
        r.key,
        r.species.join(", ")
    );
    let _ = writeln!(
        t,
        "  {:>12} {:>10} {:>6}  K-S k / p",
        "value", "chi^2", "bins"
    );
    for p in &r.points {
        let _ = write!(t, "  {:>12.4e} {:>10.2} {:>6} ", p.value, p.chi2, p.bins);
        for (k, pv) in p.ks_k.iter().zip(&p.ks_p) {
            let _ = write!(t, " {k:.3} / {pv:.3}");
        }
        if p.best_ks {
            t.push_str("  (highest K-S p)");
        }
        t.push('\n');
    }
    match (r.best, r.interval) {
        (Some(b), Some([lo, hi])) => {
            let _ = writeln!(
                t,
                "  tuned {} = {b:.4e} (68 %: [{lo:.4e}, {hi:.4e}], parabola in {} value); chi^2_min = {:.2} for {} dof, p = {:.3}",
                r.key,
                r.scale,
                r.chi2_min.unwrap_or(f64::NAN),
                r.dof,
                r.p_value.unwrap_or(f64::NAN)
            );
        }
        _ => t.push_str("  tuned value: none\n"),
    }
    let _ = writeln!(t, "  {}", r.note);
    if let Some(s) = &r.reuse {
        let _ = writeln!(t, "  reuse in the other cases: {s}");
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    const BINS: usize = 10;

    /// A deposit like the tray's: a peak at bin 4 whose width grows with the tuned value
    /// (a stiffer, less plastic sphere bounces further), `value` relative to the truth.
    fn distribution(value: f64) -> Vec<f64> {
        let w = 1.2 * value.powf(0.5);
        let g: Vec<f64> = (0..BINS)
            .map(|b| (-0.5 * ((b as f64 - 3.3) / w).powi(2)).exp() + 0.01)
            .collect();
        let s: f64 = g.iter().sum();
        g.into_iter().map(|x| x / s).collect()
    }

    fn draw(p: &[f64], n: usize, rng: &mut ChaCha8Rng) -> Vec<u64> {
        let mut c = vec![0; p.len()];
        for _ in 0..n {
            let mut u: f64 = rng.random();
            let mut k = 0;
            while k + 1 < p.len() && u >= p[k] {
                u -= p[k];
                k += 1;
            }
            c[k] += 1;
        }
        c
    }

    fn summary(counts: &[u64]) -> Summary {
        let n: u64 = counts.iter().sum();
        let fraction: Vec<f64> = counts
            .iter()
            .map(|&c| 100.0 * c as f64 / n as f64)
            .collect();
        Summary::of_one_species("d7", fraction, n, 4, false)
    }

    /// The 68 % interval covers the value that generated the "measurement" in about 68 % of
    /// independent trials (DEM and measurement both multinomial draws of 200 spheres, a
    /// log-spaced grid of five values around the truth, the truth placed at random on it).
    #[test]
    fn the_interval_covers_the_truth_as_often_as_it_says() {
        let mut rng = ChaCha8Rng::seed_from_u64(13);
        let n = 200;
        let trials = 400;
        let (mut covered, mut tuned) = (0, 0);
        let mut log_err = Vec::new();
        for _ in 0..trials {
            let shift: f64 = rng.random_range(-0.5..0.5);
            let grid: Vec<f64> = (0..5)
                .map(|k| (shift + 0.6 * (k as f64 - 2.0)).exp())
                .collect();
            let sums: Vec<Summary> = grid
                .iter()
                .map(|&v| summary(&draw(&distribution(v), n, &mut rng)))
                .collect();
            let mc = draw(&distribution(1.0), n, &mut rng);
            let mf: Vec<f64> = mc.iter().map(|&c| 100.0 * c as f64 / n as f64).collect();
            let err = mf
                .iter()
                .map(|&f| {
                    let p = (f / 100.0).max(0.5 / n as f64);
                    100.0 * (p * (1.0 - p) / n as f64).sqrt()
                })
                .collect();
            let measured = [MeasuredSpecies {
                species: 0,
                fraction: mf,
                err: Some(err),
            }];
            let pts: Vec<(f64, &Summary)> = grid.iter().copied().zip(sums.iter()).collect();
            let r = tune("materials.ps.yield_stress", &pts, &measured, &["d7".into()]).unwrap();
            assert_eq!(r.scale, "log");
            if let (Some(b), Some([lo, hi])) = (r.best, r.interval) {
                tuned += 1;
                assert!(lo < b && b < hi);
                covered += usize::from(lo <= 1.0 && 1.0 <= hi);
                log_err.push(b.ln().abs());
            }
        }
        let cov = covered as f64 / tuned as f64;
        log_err.sort_by(f64::total_cmp);
        let median = log_err[log_err.len() / 2];
        eprintln!("tuned {tuned} of {trials}, coverage {cov:.3}, median |ln(best)| {median:.3}");
        assert!(
            tuned as f64 > 0.9 * trials as f64,
            "tuned only {tuned} of {trials}"
        );
        assert!((0.6..=0.85).contains(&cov), "coverage {cov}");
        assert!(median < 0.25, "median |ln(best / truth)| {median}");
    }

    #[test]
    fn measured_files_with_errors_are_read_and_bad_ones_named() {
        use crate::systems::finite_chute::{FINITE_CHUTE_TOML, compare::read_measured, parse_case};
        let case =
            parse_case(FINITE_CHUTE_TOML, std::path::Path::new("finite_chute.toml")).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let file = |name: &str, text: &str| {
            let p = dir.path().join(name);
            std::fs::write(&p, text).unwrap();
            p
        };
        let ok = file(
            "ok.csv",
            "# a deposit\nbin,d6,d6_err,d14\n1,60,2.5,10\n2,40,2.0,90\n",
        );
        let m = read_measured(&case, &ok).unwrap();
        assert_eq!(m.len(), 2);
        assert_eq!(m[0].species, 0);
        assert_eq!(&m[0].fraction[..2], &[60.0, 40.0]);
        assert_eq!(&m[0].err.as_ref().unwrap()[..2], &[2.5, 2.0]);
        assert_eq!(m[1].species, 2);
        assert!(m[1].err.is_none());
        let err = |text: &str| {
            read_measured(&case, &file("bad.csv", text))
                .unwrap_err()
                .to_string()
        };
        let e = err("bin,d7_err\n1,2\n");
        assert!(
            e.contains("bad.csv:1") && e.contains("`d7_err` without the column `d7`"),
            "{e}"
        );
        let e = err("bin,d6\n1,50\n1,50\n");
        assert!(
            e.contains("bad.csv:3") && e.contains("bin 1 is given twice"),
            "{e}"
        );
        let e = err("bin,d6,d6_err\n1,50,-1\n");
        assert!(
            e.contains("bad.csv:2") && e.contains("standard error `-1` (allowed: >= 0 %)"),
            "{e}"
        );
        let e = err("bin,d9\n1,50\n");
        assert!(e.contains("column `d9` is no species"), "{e}");
    }

    #[test]
    fn an_unbracketed_minimum_says_which_way_to_extend() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let grid = [1.5, 2.5, 4.0];
        let sums: Vec<Summary> = grid
            .iter()
            .map(|&v| summary(&draw(&distribution(v), 400, &mut rng)))
            .collect();
        let mf: Vec<f64> = distribution(1.0).iter().map(|p| 100.0 * p).collect();
        let measured = [MeasuredSpecies {
            species: 0,
            fraction: mf,
            err: None,
        }];
        let pts: Vec<(f64, &Summary)> = grid.iter().copied().zip(sums.iter()).collect();
        let r = tune("k", &pts, &measured, &["d7".into()]).unwrap();
        assert!(r.best.is_none());
        assert!(r.note.contains("extend the values below"), "{}", r.note);
    }

    #[test]
    fn parabola_vertex_and_curvature() {
        // y = 3 (x - 1.5)^2 + 2
        let f = |x: f64| 3.0 * (x - 1.5f64).powi(2) + 2.0;
        let x = [0.0, 1.0, 3.0, 4.5];
        let y: Vec<f64> = x.iter().map(|&x| f(x)).collect();
        let (x0, a, c) = parabola(&x, &y).unwrap();
        assert!((x0 - 1.5).abs() < 1e-12 && (a - 3.0).abs() < 1e-12 && (c - 2.0).abs() < 1e-12);
        // concave: none
        assert!(parabola(&[0.0, 1.0, 2.0], &[0.0, 1.0, 0.0]).is_none());
    }
}
