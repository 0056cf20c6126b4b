//! Direct measurements from particle data (the cross-check of Fan et al. 2014 and Schlick et
//! al. 2015): the segregation velocity `w_s` from per-species velocity profiles and the
//! diffusivity `D_msd` from mean-square displacements. The chute recorder
//! (`chute::binning`, `chute::rows`) and the coarse-graining of dumps
//! ([`super::dataset_from_snapshots`]) both call the definitions here, so the dataset columns
//! `w_s` and `D_msd` mean the same thing whichever path wrote them.
//!
//! **`w_s`** of one frame and bin ([`segregation_velocity`]): the velocity along the profile
//! axis of the flowing small spheres minus that of all flowing spheres, sign flipped
//! (positive: the small spheres sink), both coarse-grained with the same kernel and bins as
//! `c` (the mixture velocity is the mass-weighted one of [`dem::fields::profile`], which is
//! the volume-weighted one where every species has the same density); `NaN` where the bin
//! holds no small sphere. A row's `w_s` is the mean over the frames of its window.
//!
//! **`D_msd`** ([`msd_profile`]): each flowing particle, tracked by `id` from a frame to the
//! frame one lag `tau` later, gives a displacement `dz` along the profile axis
//! ([`Displacement`]), filed under its mean height over the lag (the mean of its heights at
//! the two ends, [`Displacement::new`]; binning by the start height would let the particles
//! of the lowest bin only move up and those of the top bin only down). Per bin
//! `D = (<dz^2> - <dz>^2) / (2 tau)`: the mean drift of the bin (segregation, dilation) is
//! removed. Its error treats particles as independent and the displacements of one particle
//! (overlapping lags) as one cluster: `sqrt(sum_p (S_p - n_p q)^2 (P / (P - 1))) / (N 2 tau)`,
//! `q_i = (dz_i - <dz>)^2`, `S_p` the sum and `n_p` the count of particle `p`'s `q`, `q` their
//! mean, `N` the displacements and `P` the particles of the bin. Neighbouring particles move
//! together a little, which this error does not count.

use super::{DatasetError, errors::correlated_errors};
use dem::fields::{
    FieldsError, Profile, ProfileSpec, Snapshot, block_ranges, default_blocks, profile,
};
use std::collections::{BTreeMap, HashMap};
use std::ops::Range;

/// `w_s` of one frame per bin (module docs): `-(V_small - V_mixture)` along the profile axis
/// of `spec`; `mixture` is the profile of `snap` with `spec`. `NaN` where no small sphere.
pub fn segregation_velocity(
    snap: &Snapshot,
    spec: &ProfileSpec,
    mixture: &Profile,
) -> Result<Vec<f64>, FieldsError> {
    // Small spheres only: the others made walls (walls never enter velocities).
    let mut small = snap.clone();
    for i in 0..small.len() {
        if !small.is_wall[i] && !spec.small_species.contains(&small.species[i]) {
            small.is_wall[i] = true;
        }
    }
    let mut sspec = spec.clone();
    sspec.walls_in_solid_fraction = false;
    let ps = profile(&small, &sspec)?;
    let k = spec.axis.index();
    Ok((0..mixture.bins().min(ps.bins()))
        .map(|b| {
            if ps.mass[b] > 0.0 {
                -(ps.velocity[b][k] - mixture.velocity[b][k])
            } else {
                f64::NAN
            }
        })
        .collect())
}

/// One particle's displacement along the profile axis over one lag.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Displacement {
    /// Particle id.
    pub id: u64,
    /// Mean height above the base over the lag (of the two ends) [m]: the bin it is filed in.
    pub y: f64,
    /// Displacement along the profile axis [m].
    pub dz: f64,
}

impl Displacement {
    /// From the heights above the base at the start and the end of the lag.
    pub fn new(id: u64, y_start: f64, y_end: f64) -> Displacement {
        Displacement {
            id,
            y: 0.5 * (y_start + y_end),
            dz: y_end - y_start,
        }
    }
}

/// The displacements along `axis` (0 = x, 1 = y, 2 = z) of the flowing particles present in
/// both snapshots (by id), heights above `base`; a periodic axis takes the nearest image.
pub fn displacements(
    start: &Snapshot,
    end: &Snapshot,
    axis: usize,
    base: f64,
) -> Vec<Displacement> {
    let index: HashMap<u64, usize> = (0..end.len())
        .filter(|&i| !end.is_wall[i])
        .map(|i| (end.id[i], i))
        .collect();
    let period = if start.periodic[axis] {
        start.box_hi[axis] - start.box_lo[axis]
    } else {
        0.0
    };
    (0..start.len())
        .filter(|&i| !start.is_wall[i])
        .filter_map(|i| {
            let &j = index.get(&start.id[i])?;
            let z0 = start.position[i][axis];
            let mut dz = end.position[j][axis] - z0;
            if period > 0.0 {
                dz -= period * (dz / period).round();
            }
            let y0 = z0 - base;
            Some(Displacement::new(start.id[i], y0, y0 + dz))
        })
        .collect()
}

/// `D_msd` per bin of `[0, height]` cut into `bins` equal bins (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct MsdProfile {
    /// The lag [s].
    pub lag: f64,
    /// Diffusivity [m^2/s]; `NaN` where a bin has fewer than 2 particles.
    pub d: Vec<f64>,
    /// Its standard error [m^2/s].
    pub err: Vec<f64>,
    /// Displacements per bin.
    pub samples: Vec<usize>,
    /// Distinct particles per bin.
    pub particles: Vec<usize>,
}

/// `D_msd` of the displacements over one lag `lag` [s] (module docs). Displacements whose
/// mean height lies outside `[0, height)` are left out.
pub fn msd_profile(samples: &[Displacement], height: f64, bins: usize, lag: f64) -> MsdProfile {
    let nb = bins.max(1);
    let w = height / nb as f64;
    let bin_of = |y: f64| {
        if y >= 0.0 && y < height && w > 0.0 {
            Some(((y / w) as usize).min(nb - 1))
        } else {
            None
        }
    };
    let mut s1 = vec![0.0; nb];
    let mut n = vec![0usize; nb];
    for s in samples {
        if let Some(b) = bin_of(s.y) {
            s1[b] += s.dz;
            n[b] += 1;
        }
    }
    let mean: Vec<f64> = (0..nb)
        .map(|b| if n[b] > 0 { s1[b] / n[b] as f64 } else { 0.0 })
        .collect();
    // Sum and count of q per (bin, particle): an ordered map, so that the sums do not depend
    // on a hash order.
    let mut per: BTreeMap<(usize, u64), (f64, usize)> = BTreeMap::new();
    let mut q_sum = vec![0.0; nb];
    for s in samples {
        if let Some(b) = bin_of(s.y) {
            let q = (s.dz - mean[b]).powi(2);
            q_sum[b] += q;
            let e = per.entry((b, s.id)).or_insert((0.0, 0));
            e.0 += q;
            e.1 += 1;
        }
    }
    let q_mean: Vec<f64> = (0..nb)
        .map(|b| {
            if n[b] > 0 {
                q_sum[b] / n[b] as f64
            } else {
                0.0
            }
        })
        .collect();
    let mut dev = vec![0.0; nb];
    let mut particles = vec![0usize; nb];
    for (&(b, _), &(s, c)) in &per {
        dev[b] += (s - c as f64 * q_mean[b]).powi(2);
        particles[b] += 1;
    }
    let ok = |b: usize| particles[b] >= 2 && lag > 0.0 && lag.is_finite();
    MsdProfile {
        lag,
        d: (0..nb)
            .map(|b| {
                if ok(b) {
                    q_mean[b] / (2.0 * lag)
                } else {
                    f64::NAN
                }
            })
            .collect(),
        err: (0..nb)
            .map(|b| {
                if ok(b) {
                    let p = particles[b] as f64;
                    (dev[b] * p / (p - 1.0)).sqrt() / (n[b] as f64 * 2.0 * lag)
                } else {
                    f64::NAN
                }
            })
            .collect(),
        samples: n,
        particles,
    }
}

/// What the coarse-graining needs to measure `w_s` and `D_msd` of a series.
#[derive(Debug, Clone)]
pub(super) struct DirectInput<'a> {
    /// The flow snapshots (time order).
    pub flow: &'a [Snapshot],
    /// Their windows.
    pub ranges: &'a [Range<usize>],
    /// The dataset's profile specification (bins on `[base, base + height]`).
    pub spec: &'a ProfileSpec,
    /// Base height (box coordinate) [m].
    pub base: f64,
    /// Flowing-layer depth [m].
    pub height: f64,
    /// Whether `c` has the time-correlated errors (then `w_s` too), else block errors.
    pub correlated: bool,
    /// Median snapshot interval [s].
    pub interval: f64,
    /// Time blocks per window for block errors.
    pub blocks: Option<usize>,
    /// The lag of `D_msd` [s]; `None`: the windows' span.
    pub msd_lag: Option<f64>,
}

/// `w_s` and `D_msd` of every window, where they can be measured; `notes` says why a column
/// is absent or incomplete.
#[derive(Debug, Clone, Default)]
pub struct DirectColumns {
    /// `w_s[w][b]` [m/s, positive: small spheres sink]; `NaN` where the bin holds no small
    /// sphere in any snapshot of the window.
    pub w_s: Option<Vec<Vec<f64>>>,
    /// Its standard error, `NaN` where it cannot be estimated (a window of one snapshot with
    /// block errors).
    pub w_s_err: Option<Vec<Vec<f64>>>,
    /// `D_msd` per window (`NaN` in a bin with fewer than 2 tracked particles).
    pub msd: Option<Vec<MsdProfile>>,
    /// The lag of `D_msd` [snapshots].
    pub lag_snapshots: Option<usize>,
    /// Why a column is absent.
    pub notes: Vec<String>,
}

impl DirectColumns {
    /// Whether `w_s` is measured in every window and bin (then it is a dataset column).
    pub fn w_s_complete(&self) -> bool {
        self.w_s
            .as_ref()
            .is_some_and(|w| w.iter().flatten().all(|x| x.is_finite()))
    }

    /// Whether the error of `w_s` is known in every window and bin (then `w_s_err` is a
    /// dataset column beside `w_s`).
    pub fn w_s_err_complete(&self) -> bool {
        self.w_s_complete()
            && self
                .w_s_err
                .as_ref()
                .is_some_and(|w| w.iter().flatten().all(|x| x.is_finite() && *x >= 0.0))
    }

    /// Whether the error of `D_msd` is known in every window and bin (then `D_msd_err` is a
    /// dataset column beside `D_msd`).
    pub fn msd_err_complete(&self) -> bool {
        self.msd_complete()
            && self.msd.as_ref().is_some_and(|m| {
                m.iter()
                    .all(|p| p.err.iter().all(|x| x.is_finite() && *x >= 0.0))
            })
    }

    /// Whether `D_msd` is measured in every window and bin (then it is a dataset column).
    pub fn msd_complete(&self) -> bool {
        self.msd
            .as_ref()
            .is_some_and(|m| m.iter().all(|p| p.d.iter().all(|x| x.is_finite())))
    }
}

/// Measures `w_s` and `D_msd` per window (module docs). `w_s` of a window is the mean of its
/// frames' values, its error from the error model of `c` ([`correlated_errors`], a frame
/// without a small sphere in a bin taking the window mean there; or the time blocks). The
/// lags of `D_msd` start at every flow snapshot whose snapshot one lag later exists (lags
/// overlap; the clustered error counts each particle once) and go to the window holding
/// the lag's mid-time (a window holding none, at the ends of the series or shorter than the
/// lag, takes the lag whose mid-time is nearest its mean time); a lag that is not within 1 %
/// of `k` snapshot intervals is skipped.
pub(super) fn measure(inp: &DirectInput<'_>) -> Result<DirectColumns, DatasetError> {
    let mut out = DirectColumns::default();
    let (flow, ranges, spec) = (inp.flow, inp.ranges, inp.spec);
    let nb = spec.bins;
    if flow.is_empty() || ranges.is_empty() {
        out.notes
            .push("w_s, D_msd: no flow snapshot to measure them on".into());
        return Ok(out);
    }
    let mut series: Vec<Vec<f64>> = Vec::with_capacity(flow.len());
    for s in flow {
        let p = profile(s, spec)?;
        series.push(segregation_velocity(s, spec, &p)?);
    }
    let mut means = Vec::with_capacity(ranges.len());
    let (mut missing, mut first_missing) = (0usize, None);
    for r in ranges {
        let m: Vec<f64> = (0..nb)
            .map(|b| {
                let v: Vec<f64> = series[r.clone()]
                    .iter()
                    .map(|s| s[b])
                    .filter(|x| x.is_finite())
                    .collect();
                if v.is_empty() {
                    f64::NAN
                } else {
                    v.iter().sum::<f64>() / v.len() as f64
                }
            })
            .collect();
        for (b, x) in m.iter().enumerate() {
            if !x.is_finite() {
                missing += 1;
                first_missing.get_or_insert((b, flow[r.start].time));
            }
        }
        means.push(m);
    }
    if let Some((b, t)) = first_missing {
        out.notes.push(format!(
            "w_s: {missing} bin(s) of the {} windows hold no small sphere in any snapshot (the \
             first at y = {:.6} m in the window starting at t = {t} s, before the time offset), \
             so w_s is left out of profiles.csv (a column is on every row or none); direct.csv \
             has it, blank there",
            ranges.len(),
            (b as f64 + 0.5) * inp.height / nb as f64
        ));
    }
    // The value a frame without a small sphere in a bin takes in the error series: its
    // window's mean, else the nearest window's of that bin (0 where the bin never has one).
    let fill: Vec<Vec<f64>> = (0..ranges.len())
        .map(|w| {
            (0..nb)
                .map(|b| {
                    (0..ranges.len())
                        .filter(|&v| means[v][b].is_finite())
                        .min_by_key(|&v| v.abs_diff(w))
                        .map_or(0.0, |v| means[v][b])
                })
                .collect()
        })
        .collect();
    let mut errs: Vec<Vec<f64>> = if inp.correlated {
        let filled: Vec<Vec<f64>> = ranges
            .iter()
            .enumerate()
            .flat_map(|(w, r)| {
                let fill = &fill;
                series[r.clone()].iter().map(move |s| {
                    (0..nb)
                        .map(|b| if s[b].is_finite() { s[b] } else { fill[w][b] })
                        .collect()
                })
            })
            .collect();
        correlated_errors(&filled, ranges, inp.interval).0
    } else {
        ranges
            .iter()
            .map(|r| block_errors(&series[r.clone()], nb, inp.blocks))
            .collect()
    };
    for (e, m) in errs.iter_mut().zip(&means) {
        for (e, m) in e.iter_mut().zip(m) {
            if !m.is_finite() {
                *e = f64::NAN;
            }
        }
    }
    out.w_s = Some(means);
    out.w_s_err = Some(errs);
    // D_msd.
    if flow.len() < 2 || !(inp.interval > 0.0 && inp.interval.is_finite()) {
        out.notes.push(format!(
            "D_msd: needs at least 2 flow snapshots at distinct times (the series has {})",
            flow.len()
        ));
        return Ok(out);
    }
    let k = match inp.msd_lag {
        Some(l) => (l / inp.interval).round().max(0.0) as usize,
        None => {
            let mut lens: Vec<usize> = ranges.iter().map(|r| r.len()).collect();
            lens.sort_unstable();
            lens[lens.len() / 2].saturating_sub(1)
        }
    };
    if k == 0 {
        out.notes.push(match inp.msd_lag {
            Some(l) => format!(
                "D_msd: the lag {l} s is shorter than half the snapshot interval {} s",
                inp.interval
            ),
            None => "D_msd: every window is one snapshot, so the default lag (a window's span) \
                     is zero; give --window or --msd-lag"
                .into(),
        });
        return Ok(out);
    }
    if k >= flow.len() {
        out.notes.push(format!(
            "D_msd: the lag ({k} snapshot intervals) is not shorter than the series ({} flow \
             snapshots)",
            flow.len()
        ));
        return Ok(out);
    }
    let tau = k as f64 * inp.interval;
    let starts: Vec<f64> = ranges.iter().map(|r| flow[r.start].time).collect();
    // The lags (start snapshot, mid-time) and the window of each.
    let lags: Vec<(usize, f64)> = (0..flow.len() - k)
        .filter(|&i| ((flow[i + k].time - flow[i].time) - tau).abs() <= 0.01 * tau)
        .map(|i| (i, 0.5 * (flow[i].time + flow[i + k].time)))
        .collect();
    if lags.is_empty() {
        out.notes.push(format!(
            "D_msd: no pair of snapshots is {k} intervals ({tau} s) apart within 1 %: the \
             snapshots are unevenly spaced"
        ));
        return Ok(out);
    }
    let mut of_window: Vec<Vec<usize>> = vec![Vec::new(); ranges.len()];
    for &(i, mid) in &lags {
        let w = starts.partition_point(|&t| t <= mid).saturating_sub(1);
        of_window[w].push(i);
    }
    // A window holding no lag's mid-time (at the ends of the series, or windows shorter
    // than the lag) takes the lag whose mid-time is nearest its own mean time.
    for (w, r) in ranges.iter().enumerate() {
        if of_window[w].is_empty() {
            let centre = flow[r.clone()].iter().map(|s| s.time).sum::<f64>() / r.len() as f64;
            let nearest = lags
                .iter()
                .min_by(|a, b| (a.1 - centre).abs().total_cmp(&(b.1 - centre).abs()))
                .map(|l| l.0);
            of_window[w].extend(nearest);
        }
    }
    let axis = spec.axis.index();
    let per_window: Vec<Vec<Displacement>> = of_window
        .iter()
        .map(|starts| {
            starts
                .iter()
                .flat_map(|&i| displacements(&flow[i], &flow[i + k], axis, inp.base))
                .collect()
        })
        .collect();
    let msd: Vec<MsdProfile> = per_window
        .iter()
        .map(|s| msd_profile(s, inp.height, nb, tau))
        .collect();
    let bad = msd.iter().enumerate().find_map(|(w, m)| {
        m.d.iter()
            .position(|d| !d.is_finite())
            .map(|b| (w, b, m.particles[b]))
    });
    out.lag_snapshots = Some(k);
    if let Some((w, b, np)) = bad {
        out.notes.push(format!(
            "D_msd: the bin at y = {:.6} m of the window starting at t = {} s (before the time \
             offset) has {np} tracked particle(s) over lags of {tau} s (needs 2), so D_msd is \
             left out of profiles.csv; direct.csv has it, blank there (use fewer bins, a \
             shorter --msd-lag or longer windows)",
            (b as f64 + 0.5) * inp.height / nb as f64,
            starts[w]
        ));
    }
    out.msd = Some(msd);
    Ok(out)
}

/// Standard error of a window mean from time blocks of its frames (`frames[s][b]`), `NaN`
/// with fewer than 2 blocks.
fn block_errors(frames: &[Vec<f64>], nb: usize, blocks: Option<usize>) -> Vec<f64> {
    let k = blocks
        .unwrap_or_else(|| default_blocks(frames.len()))
        .min(frames.len());
    let ranges = block_ranges(frames.len(), k);
    (0..nb)
        .map(|b| {
            let m: Vec<f64> = ranges
                .iter()
                .filter_map(|r| {
                    let v: Vec<f64> = frames[r.clone()]
                        .iter()
                        .map(|f| f[b])
                        .filter(|x| x.is_finite())
                        .collect();
                    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
                })
                .collect();
            if m.len() < 2 {
                return f64::NAN;
            }
            // the standard error of the mean of the block means
            fitting::stats::mean_std(&m).1 / (m.len() as f64).sqrt()
        })
        .collect()
}

/// The direct measurements with their errors as CSV text (`direct.csv` next to the dataset):
/// one line per dataset row, `t,y` as in `profiles.csv`, then `w_s,w_s_err` and
/// `D_msd,D_msd_err,msd_particles` where measured (an error that cannot be estimated is an
/// empty field); the initial profile's rows repeat the first window's values, as its rows
/// in `profiles.csv` do. `None` when neither was measured.
pub fn direct_csv(conv: &super::Conversion) -> Option<String> {
    use std::fmt::Write;
    let d = &conv.direct;
    let windows = match (&d.w_s, &d.msd) {
        (Some(w), _) => w.len(),
        (None, Some(m)) => m.len(),
        (None, None) => return None,
    };
    let nb = conv.profiles.first().map_or(0, |p| p.centres.len());
    if nb == 0 {
        return None;
    }
    let offset = conv.profiles.len().saturating_sub(windows);
    let num = |x: f64| {
        if x.is_finite() {
            x.to_string()
        } else {
            String::new()
        }
    };
    let mut s = String::from("t,y");
    if d.w_s.is_some() {
        s.push_str(",w_s,w_s_err");
    }
    if d.msd.is_some() {
        s.push_str(",D_msd,D_msd_err,msd_particles");
    }
    s.push('\n');
    for (r, row) in conv.dataset.rows.iter().enumerate() {
        let w = (r / nb).saturating_sub(offset).min(windows - 1);
        let b = r % nb;
        let _ = write!(s, "{},{}", row.t, row.y);
        if let (Some(ws), Some(we)) = (&d.w_s, &d.w_s_err) {
            let _ = write!(s, ",{},{}", num(ws[w][b]), num(we[w][b]));
        }
        if let Some(m) = &d.msd {
            let _ = write!(
                s,
                ",{},{},{}",
                num(m[w].d[b]),
                num(m[w].err[b]),
                m[w].particles[b]
            );
        }
        s.push('\n');
    }
    Some(s)
}
