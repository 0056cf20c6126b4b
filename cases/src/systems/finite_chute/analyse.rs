//! The analysis of the finite chute's realisations: the deposit (mass fraction per bin and
//! species, peak bin and height), the mass balance, the velocity and shear-rate profile in
//! the mid-chute slice, the horizontal separation X_c (Fig. 41), K-S statistics between
//! distributions ([`super::compare`]), and the closed form of eq. 4.9 with the shear rate and U_avg measured in
//! the same run. Rules (documented in docs/validation.md, "Finite chute"):
//!
//! - mass fraction of species s in bin b: the mass of s settled in b over the mass of s
//!   settled in all bins, in % (each species' distribution sums to 100 %, as in Figs. 36-39);
//! - the profile averages the slice samples that hold at least half the largest slice count
//!   (the developed layer, Fig. 38); the layer height H is where the cumulated count reaches
//!   95 %; the shear rate is the count-weighted least-squares slope of u(n) over
//!   `0.2 H <= n <= 0.8 H` (the linear part); U_avg is the mean along-slope velocity of the
//!   spheres in those samples;
//! - each species' full width at half maximum and the degree of mixing R of eq. 4.10, per
//!   replica and its mean ([`super::width`]);
//! - `X_c = (X_c,big - X_c,small) / (0.5 L_plug)` against `(t - t_entry) / (t_exit - t_entry)`
//!   with t_entry, t_exit the first and last sample with a sphere on the chute.

// Bins index several parallel arrays (counts, centres, fractions) at once.
#![allow(clippy::needless_range_loop)]

use super::case::FiniteChuteCase;
use super::compare::{KsResult, ks_tests, read_measured};
use super::record::{PROFILE_BIN, Recorder};
pub use super::width::{SEGREGATED_R, fwhm_bins, mixing_r};
use fitting::stats::mean_std;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;

/// Source's Table 7 parameters of eq. 4.9 (the theory's fit, not measured here).
pub const TABLE7_BETA: f64 = 2.0;
/// Table 7's `alpha`.
pub const TABLE7_ALPHA: f64 = 2.1;
/// The source's DEM critical length (Fig. 40) [m].
pub const SOURCE_L_CRIT_DEM: f64 = 5.4;
/// The source's eq. 4.9 critical length (Table 7) [m].
pub const SOURCE_L_CRIT_THEORY: f64 = 4.0;

/// Why the analysis failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum AnalysisError {
    /// Writing a result failed.
    #[error("writing {path}: {source}")]
    Write {
        /// The file.
        path: std::path::PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The measured distribution could not be read.
    #[error("{path}:{line}: {reason}")]
    Measured {
        /// The file.
        path: std::path::PathBuf,
        /// 1-based line (0: the whole file).
        line: usize,
        /// What is wrong and what is allowed.
        reason: String,
    },
}

/// The deposit of one species.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SpeciesDeposit {
    /// Species name.
    pub name: String,
    /// Mass fraction per bin (bin 1 first), mean over replicas [%].
    pub fraction: Vec<f64>,
    /// Its standard deviation over replicas (0 with one replica) [%].
    pub fraction_std: Vec<f64>,
    /// Peak bin (1-based, the source's numbering) of the mean distribution.
    pub peak_bin: usize,
    /// Peak height of each replica's distribution [%].
    pub peak_heights: Vec<f64>,
    /// Mean peak height over replicas [%].
    pub peak_height: f64,
    /// Standard deviation of the peak height over replicas [%] (0 with one replica).
    pub peak_height_std: f64,
    /// Full width at half maximum of each replica's distribution [m].
    #[serde(default)]
    pub fwhms: Vec<f64>,
    /// Their mean [m].
    #[serde(default)]
    pub fwhm: f64,
    /// Spheres counted in bins (all replicas).
    pub in_bins: u64,
    /// Spheres settled outside the tray (all replicas).
    pub off_tray: u64,
    /// Spheres left at the end: hopper, chute, elsewhere (all replicas).
    pub left: [u64; 3],
    /// Spheres charged (all replicas).
    pub charged: u64,
    /// Whether the mean distribution peaks in an end bin of the tray (bin 1, against the far
    /// wall, or the last): the tray may cut the landing distribution, and then the peak
    /// height and FWHM are those of a pile at the tray's end, not of the deposit.
    #[serde(default)]
    pub peak_at_tray_end: bool,
}

/// The velocity profile across the flowing layer at mid-chute.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Profile {
    /// Slice samples averaged.
    pub samples: usize,
    /// Layer height H (95 % of the spheres below) [m].
    pub layer_height: f64,
    /// Shear rate, slope of u over 0.2 H..0.8 H [1/s].
    pub shear_rate: f64,
    /// Mean along-slope velocity in the slice [m/s].
    pub u_avg: f64,
}

/// The finite chute's result (`summary.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Case name.
    pub name: String,
    /// Chute length [m].
    pub length: f64,
    /// Chute angle [degrees].
    pub angle: f64,
    /// Replicas.
    pub replicas: usize,
    /// Per species.
    pub species: Vec<SpeciesDeposit>,
    /// Index of the smallest species.
    pub small: usize,
    /// Every charged sphere is counted in a bin, off the tray, or reported as left.
    pub mass_balance_ok: bool,
    /// The mid-chute profile (`None` when no developed layer crossed the slice).
    pub profile: Option<Profile>,
    /// Degree of mixing `R = W_large / (W_small + W_large)` (eq. 4.10) of each replica.
    #[serde(default)]
    pub mixing_rs: Vec<f64>,
    /// Its mean over replicas (`None` without a deposit of both species).
    #[serde(default)]
    pub mixing_r: Option<f64>,
    /// Its standard deviation over replicas (0 with one replica).
    #[serde(default)]
    pub mixing_r_std: f64,
    /// Largest |X_c| (Fig. 41) over the run, mean over replicas.
    pub xc_max: Option<f64>,
    /// K-S comparisons.
    pub ks: Vec<KsResult>,
    /// Eq. 4.9, `L_crit = U_avg t_S`, with Table 7's beta and alpha and the measured shear
    /// rate and U_avg [m].
    pub l_crit_eq49: Option<f64>,
    /// (b): the 2D steady solver's L_crit with the periodic-chute fit of `compare.model` on
    /// the same measured flow [m] (`None` without `compare.model`).
    #[serde(default)]
    pub l_crit_2d: Option<f64>,
    /// Its model (effects) and, where the solver could not run, why.
    #[serde(default)]
    pub l_crit_2d_note: Option<String>,
    /// The segregation time of eq. 4.8 with the measured shear rate [s].
    pub t_s: Option<f64>,
    /// Small-species volume fraction `c` and `dbar` used in eq. 4.9.
    pub c_dbar: (f64, f64),
    /// Simulated time of the realisations' ends [s].
    pub end_times: Vec<f64>,
    /// Engine steps of all realisations.
    pub steps: u64,
}

fn write(path: &Path, text: &str) -> Result<(), AnalysisError> {
    crate::fsutil::write_atomic(path, text.as_bytes()).map_err(|source| AnalysisError::Write {
        path: path.to_path_buf(),
        source,
    })
}

/// Mass fraction per bin of species `s` of one recorder [%] (all zero when none settled).
pub fn fractions(case: &FiniteChuteCase, rec: &Recorder, s: usize) -> Vec<f64> {
    let m = case.sphere_mass(s);
    let total: f64 = rec.counts.iter().map(|b| b[s] as f64 * m).sum();
    rec.counts
        .iter()
        .map(|b| {
            if total > 0.0 {
                100.0 * b[s] as f64 * m / total
            } else {
                0.0
            }
        })
        .collect()
}

/// Bin centres (bin 1 first) [m].
pub fn bin_centres(case: &FiniteChuteCase) -> Vec<f64> {
    let wb = case.tray_width / case.bins as f64;
    (0..case.bins)
        .map(|b| case.tray_start + (case.bins - 1 - b) as f64 * wb + 0.5 * wb)
        .collect()
}

/// Rows `(n [m], spheres per sample, u [m/s])` of the mid-chute profile.
pub type ProfileRows = Vec<(f64, f64, f64)>;

/// The mid-chute profile from all replicas' slices: rows `(n, spheres per sample, u)` and the
/// summary numbers.
pub fn profile(recs: &[Recorder]) -> Option<(ProfileRows, Profile)> {
    let slices: Vec<_> = recs.iter().flat_map(|r| r.slices.iter()).collect();
    let total = |s: &&super::record::SliceSample| s.n.iter().map(|&n| n as u64).sum::<u64>();
    let max = slices.iter().map(total).max()?;
    let used: Vec<_> = slices.iter().filter(|s| 2 * total(s) >= max).collect();
    let nb = used.first()?.n.len();
    let mut n = vec![0.0; nb];
    let mut u = vec![0.0; nb];
    for s in &used {
        for b in 0..nb {
            n[b] += s.n[b] as f64;
            u[b] += s.u[b];
        }
    }
    let all: f64 = n.iter().sum();
    if all < 3.0 {
        return None;
    }
    let centre = |b: usize| (b as f64 + 0.5) * PROFILE_BIN;
    let mut cum = 0.0;
    let mut h = centre(nb - 1);
    for b in 0..nb {
        cum += n[b];
        if cum >= 0.95 * all {
            h = (b as f64 + 1.0) * PROFILE_BIN;
            break;
        }
    }
    // weighted least squares of u over 0.2 H..0.8 H
    let (mut sw, mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for b in 0..nb {
        let x = centre(b);
        if n[b] > 0.0 && x >= 0.2 * h && x <= 0.8 * h {
            let w = n[b];
            let y = u[b] / n[b];
            sw += w;
            sx += w * x;
            sy += w * y;
            sxx += w * x * x;
            sxy += w * x * y;
        }
    }
    let den = sw * sxx - sx * sx;
    let shear = if sw > 0.0 && den > 0.0 {
        (sw * sxy - sx * sy) / den
    } else {
        f64::NAN
    };
    let rows = (0..nb)
        .filter(|&b| n[b] > 0.0)
        .map(|b| (centre(b), n[b] / used.len() as f64, u[b] / n[b]))
        .collect();
    Some((
        rows,
        Profile {
            samples: used.len(),
            layer_height: h,
            shear_rate: shear,
            u_avg: u.iter().sum::<f64>() / all,
        },
    ))
}

/// `(t_bar, X_c)` of one recorder (Fig. 41).
pub fn xc_series(rec: &Recorder) -> Vec<(f64, f64)> {
    let Some([t0, t1]) = rec.on_chute else {
        return Vec::new();
    };
    let span = (t1 - t0).max(f64::MIN_POSITIVE);
    rec.centroids
        .iter()
        .filter(|c| c[3] > 0.0)
        .map(|c| ((c[0] - t0) / span, (c[1] - c[2]) / (0.5 * c[3])))
        .collect()
}

/// The analysis of all realisations; writes `mass_fractions.csv`, `profile.csv` and
/// `xc.csv` into `dir`.
pub fn analyse(
    case: &FiniteChuteCase,
    recs: &[Recorder],
    dir: &Path,
) -> Result<Summary, AnalysisError> {
    let ns = case.species.len();
    let centres = bin_centres(case);
    let wb = case.tray_width / case.bins as f64;
    let mut species = Vec::new();
    let mut balance = true;
    for s in 0..ns {
        let per: Vec<Vec<f64>> = recs.iter().map(|r| fractions(case, r, s)).collect();
        let mut fraction = vec![0.0; case.bins];
        let mut fraction_std = vec![0.0; case.bins];
        for b in 0..case.bins {
            let v: Vec<f64> = per.iter().map(|f| f[b]).collect();
            (fraction[b], fraction_std[b]) = mean_std(&v);
        }
        let peak_heights: Vec<f64> = per
            .iter()
            .map(|f| f.iter().copied().fold(0.0, f64::max))
            .collect();
        let (peak_height, peak_height_std) = mean_std(&peak_heights);
        let fwhms: Vec<f64> = per
            .iter()
            .map(|f| fwhm_bins(f).map_or(f64::NAN, |w| w * wb))
            .collect();
        let fwhm = fwhm_bins(&fraction).map_or(f64::NAN, |w| w * wb);
        let peak_bin = (0..case.bins)
            .max_by(|&a, &b| fraction[a].total_cmp(&fraction[b]).then(b.cmp(&a)))
            .map_or(1, |b| b + 1);
        let in_bins: u64 = recs
            .iter()
            .map(|r| r.counts.iter().map(|b| b[s]).sum::<u64>())
            .sum();
        let off_tray: u64 = recs.iter().map(|r| r.off_tray[s]).sum();
        let mut left = [0; 3];
        for r in recs {
            for k in 0..3 {
                left[k] += r.left[s][k];
            }
        }
        let charged = (case.species[s].count * recs.len()) as u64;
        balance &= in_bins + off_tray + left.iter().sum::<u64>() == charged;
        species.push(SpeciesDeposit {
            name: case.species[s].name.clone(),
            fraction,
            fraction_std,
            peak_bin,
            peak_heights,
            peak_height,
            peak_height_std,
            fwhms,
            fwhm,
            in_bins,
            off_tray,
            left,
            charged,
            peak_at_tray_end: in_bins > 0 && (peak_bin == 1 || peak_bin == case.bins),
        });
    }
    let mut csv = String::from(
        "# mass fraction of each species per bin [%] (bin 1: wall side); x_centre [m]\nbin,x_centre_m",
    );
    for sp in &species {
        let _ = write!(csv, ",{0}_percent,{0}_std_percent", sp.name);
    }
    csv.push('\n');
    for b in 0..case.bins {
        let _ = write!(csv, "{},{:.6}", b + 1, centres[b]);
        for sp in &species {
            let _ = write!(csv, ",{:.6},{:.6}", sp.fraction[b], sp.fraction_std[b]);
        }
        csv.push('\n');
    }
    write(&dir.join("mass_fractions.csv"), &csv)?;
    // Fig. 39's view: every distribution against the bin offset from the largest species'
    // peak (negative: towards the wall side, bin 1), so lengths compare on one scale.
    let (big, small) = case.large_small();
    let anchor = species[big].peak_bin as i64;
    let mut rescaled = format!(
        "# mass fraction per bin [%] against the bin offset from the {} peak (bin {anchor}; negative: wall side)\noffset",
        species[big].name
    );
    for sp in &species {
        let _ = write!(rescaled, ",{}_percent", sp.name);
    }
    rescaled.push('\n');
    for b in 0..case.bins {
        let _ = write!(rescaled, "{}", b as i64 + 1 - anchor);
        for sp in &species {
            let _ = write!(rescaled, ",{:.6}", sp.fraction[b]);
        }
        rescaled.push('\n');
    }
    write(&dir.join("mass_fractions_rescaled.csv"), &rescaled)?;
    let prof = profile(recs);
    if let Some((rows, _)) = &prof {
        let mut t = String::from(
            "# mid-chute slice: height above the chute n [m], spheres per sample, mean along-slope velocity u [m/s]\nn_m,spheres,u_m_per_s\n",
        );
        for (n, c, u) in rows {
            let _ = writeln!(t, "{n:.6},{c:.4},{u:.6}");
        }
        write(&dir.join("profile.csv"), &t)?;
    }
    let mut xc = String::from(
        "# replica, normalised time t_bar, X_c = (X_big - X_small) / (0.5 L_plug)\nreplica,t_bar,x_c\n",
    );
    let mut xc_max = Vec::new();
    for (k, r) in recs.iter().enumerate() {
        let series = xc_series(r);
        for (t, x) in &series {
            let _ = writeln!(xc, "{k},{t:.6},{x:.6}");
        }
        if let Some(m) = series.iter().map(|p| p.1.abs()).reduce(f64::max) {
            xc_max.push(m);
        }
    }
    write(&dir.join("xc.csv"), &xc)?;
    let measured = match &case.measured {
        Some(p) => Some(read_measured(case, p)?),
        None => None,
    };
    let ks = ks_tests(case, recs, measured.as_deref());
    let mixing_rs: Vec<f64> = (0..recs.len())
        .filter_map(|k| mixing_r(species[small].fwhms[k], species[big].fwhms[k]))
        .collect();
    let (mixing_r_mean, mixing_r_std) = mean_std(&mixing_rs);
    let v = |s: usize| case.species[s].count as f64 * case.species[s].diameter.powi(3);
    let c = v(small) / (0..ns).map(v).sum::<f64>();
    let dbar = case.species[small].diameter / case.species[big].diameter;
    let (b2d, note2d) = match (&case.periodic_fit, &prof) {
        (Some(fit), Some((rows, p))) => {
            let flow = super::periodic_fit::MeasuredFlow {
                height: p.layer_height,
                shear_rate: p.shear_rate,
                velocity: rows
                    .iter()
                    .filter(|r| r.0 <= p.layer_height)
                    .map(|r| (r.0, r.2))
                    .collect(),
            };
            let d = (case.species[small].diameter, case.species[big].diameter);
            match fit.critical_length(d.0, d.1, c, &flow) {
                Ok(l) => (Some(l), Some(fit.label())),
                Err(e) => (None, Some(format!("{}: {e}", fit.label()))),
            }
        }
        (Some(fit), None) => (
            None,
            Some(format!("{}: no mid-chute velocity profile", fit.label())),
        ),
        (None, _) => (None, None),
    };
    let profile = prof.map(|p| p.1);
    let theory = profile.as_ref().and_then(|p| {
        let th = continuum::theory::ChuteTheory {
            beta: TABLE7_BETA,
            alpha: TABLE7_ALPHA,
            c,
            dbar,
            gamma_dot: p.shear_rate,
        };
        Some((
            th.segregation_time().ok()?,
            th.critical_length_from_velocity(p.u_avg).ok()?,
        ))
    });
    Ok(Summary {
        name: case.name.clone(),
        length: case.length,
        angle: case.angle_deg,
        replicas: recs.len(),
        species,
        small,
        mass_balance_ok: balance,
        profile,
        mixing_r: (!mixing_rs.is_empty()).then_some(mixing_r_mean),
        mixing_r_std: if mixing_rs.is_empty() {
            0.0
        } else {
            mixing_r_std
        },
        mixing_rs,
        xc_max: (!xc_max.is_empty()).then(|| mean_std(&xc_max).0),
        ks,
        l_crit_eq49: theory.map(|t| t.1),
        l_crit_2d: b2d,
        l_crit_2d_note: note2d,
        t_s: theory.map(|t| t.0),
        c_dbar: (c, dbar),
        end_times: recs.iter().filter_map(|r| r.last_t).collect(),
        steps: recs.iter().map(|r| r.steps).sum(),
    })
}

/// The summary in words.
pub fn summary_text(s: &Summary) -> String {
    let mut t = String::new();
    let _ = writeln!(
        t,
        "finite chute {}: L = {} m at {} deg, {} replica(s)",
        s.name, s.length, s.angle, s.replicas
    );
    for sp in &s.species {
        let _ = writeln!(
            t,
            "  {:>6}: peak bin {:2}, peak height {:6.2} +- {:5.2} %; {} in bins, {} off the tray, left {} hopper / {} chute / {} elsewhere (of {})",
            sp.name,
            sp.peak_bin,
            sp.peak_height,
            sp.peak_height_std,
            sp.in_bins,
            sp.off_tray,
            sp.left[0],
            sp.left[1],
            sp.left[2],
            sp.charged
        );
        if sp.peak_at_tray_end {
            let _ = writeln!(
                t,
                "          its distribution peaks in bin {} at the tray's end{}: the tray may cut it \
                 off (move or widen it: tray.start, tray.width), and its peak height and FWHM \
                 are then those of a pile against the end, not of the deposit",
                sp.peak_bin,
                if sp.peak_bin == 1 {
                    " (the far wall)"
                } else {
                    ""
                }
            );
        }
    }
    let _ = writeln!(
        t,
        "  mass balance: {}",
        if s.mass_balance_ok {
            "every sphere accounted for"
        } else {
            "MISMATCH"
        }
    );
    if let Some(p) = &s.profile {
        let _ = writeln!(
            t,
            "  mid-chute: layer H = {:.4} m, shear rate {:.2} 1/s, U_avg {:.3} m/s ({} samples)",
            p.layer_height, p.shear_rate, p.u_avg, p.samples
        );
    }
    for sp in &s.species {
        let _ = writeln!(
            t,
            "  {:>6}: FWHM {:.4} m (mean distribution)",
            sp.name, sp.fwhm
        );
    }
    if let Some(r) = s.mixing_r {
        let _ = writeln!(
            t,
            "  degree of mixing R = W_large / (W_small + W_large) (eq. 4.10): {r:.3} +- {:.3} ({}; 0.5 mixed, <= {SEGREGATED_R} segregated)",
            s.mixing_r_std,
            if r <= SEGREGATED_R {
                "segregated"
            } else {
                "not segregated"
            }
        );
    }
    if let Some(x) = s.xc_max {
        let _ = writeln!(t, "  largest |X_c| on the chute: {x:.3}");
    }
    if let (Some(l), Some(ts)) = (s.l_crit_eq49, s.t_s) {
        let _ = writeln!(
            t,
            "  eq. 4.9 (Table 7 beta, alpha; c = {:.4}, dbar = {:.4}; measured shear, U_avg): t_S = {ts:.3} s, L_crit = {l:.3} m (source: {SOURCE_L_CRIT_THEORY} m)",
            s.c_dbar.0, s.c_dbar.1
        );
    }
    match (s.l_crit_2d, &s.l_crit_2d_note) {
        (Some(l), Some(m)) => {
            let _ = writeln!(
                t,
                "  2D steady solver (periodic-chute fit: {m}; same c, dbar, measured H, shear and u(n)): L_crit = {l:.3} m (IS at {:.0} % of developed)",
                100.0 * super::periodic_fit::FRACTION
            );
        }
        (None, Some(m)) => {
            let _ = writeln!(t, "  2D steady solver: not run ({m})");
        }
        _ => {}
    }
    for k in &s.ks {
        let _ = writeln!(t, "  K-S {}: k = {:.3}, p = {:.3}", k.what, k.k, k.p);
    }
    t
}

#[cfg(test)]
impl Summary {
    /// A summary of one species `name` in one replica, with the mean distribution `fraction`
    /// [%] of `counted` spheres peaking in `peak_bin`: for the tests of what reads summaries
    /// (the tuning, the length sweep).
    pub(super) fn of_one_species(
        name: &str,
        fraction: Vec<f64>,
        counted: u64,
        peak_bin: usize,
        peak_at_tray_end: bool,
    ) -> Summary {
        let peak = fraction.iter().copied().fold(0.0, f64::max);
        Summary {
            name: "t".into(),
            length: 0.25,
            angle: 45.0,
            replicas: 1,
            species: vec![SpeciesDeposit {
                name: name.into(),
                fraction_std: vec![0.0; fraction.len()],
                peak_bin,
                peak_heights: vec![peak],
                peak_height: peak,
                peak_height_std: 0.0,
                fwhms: Vec::new(),
                fwhm: f64::NAN,
                in_bins: counted,
                off_tray: 0,
                left: [0; 3],
                charged: counted,
                peak_at_tray_end,
                fraction,
            }],
            small: 0,
            mass_balance_ok: true,
            profile: None,
            mixing_rs: Vec::new(),
            mixing_r: None,
            mixing_r_std: 0.0,
            xc_max: None,
            ks: vec![],
            l_crit_eq49: None,
            l_crit_2d: None,
            l_crit_2d_note: None,
            t_s: None,
            c_dbar: (1.0, 1.0),
            end_times: vec![],
            steps: 0,
        }
    }
}
