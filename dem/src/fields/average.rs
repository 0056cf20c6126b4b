//! Time averaging of profiles over a window, with standard errors from block averaging.
//!
//! The snapshots of a window (in the order given, which must be time order) are cut into `K`
//! contiguous blocks of as equal length as possible (lengths differ by at most one). Every
//! quantity is computed once from all snapshots (the estimate) and once per block; the
//! standard error is that of the mean of the `K` block values,
//!
//! `SE = sqrt( sum_k (q_k - qbar)^2 / (K (K - 1)) )`, `qbar = (1/K) sum_k q_k`.
//!
//! Blocks must be longer than the correlation time of the quantity for the error to be
//! honest; the default ([`default_blocks`]) makes every snapshot its own block for short
//! windows and uses 10 blocks for long ones. With fewer than two blocks holding a value the
//! error is `NaN`.
//!
//! Pooling over a set of snapshots: solid fractions are plain means; `c` is the ratio of the
//! mean small and mean flowing solid fractions (a volume-weighted average); velocities are
//! mass-weighted, `V = sum_s M_s V_s / sum_s M_s`; the temperature follows eq. 4.2 with the
//! angle brackets taken over time and bin together, by the law of total variance
//! `T = sum_s M_s (T_s + (V_s - V)^2) / sum_s M_s`; the shear rate is the derivative
//! ([`derivative`]) of the pooled velocity profile.

use super::error::{FieldsError, Result};
use super::geometry::Axis;
use super::profile::{Profile, derivative, same_bins};

/// A mean and its standard error (`NaN` where it cannot be estimated).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// The estimate from all snapshots of the window.
    pub mean: f64,
    /// Standard error from block averaging.
    pub err: f64,
}

/// A time-averaged depth profile.
#[derive(Debug, Clone, PartialEq)]
pub struct AveragedProfile {
    /// Mean of the distinct snapshot times of the window [s].
    pub time: f64,
    /// Time of the first snapshot [s].
    pub t_first: f64,
    /// Time of the last snapshot [s].
    pub t_last: f64,
    /// Number of distinct snapshot times averaged.
    pub snapshots: usize,
    /// Number of blocks used for the errors.
    pub blocks: usize,
    /// Profile axis.
    pub axis: Axis,
    /// Streamwise axis.
    pub flow_axis: Axis,
    /// Bin centres [m] (box coordinates).
    pub centres: Vec<f64>,
    /// Bin width [m].
    pub bin_width: f64,
    /// Solid fraction (flowing, plus walls if the spec asked).
    pub solid_fraction: Vec<Estimate>,
    /// Solid fraction of the flowing particles.
    pub flow_fraction: Vec<Estimate>,
    /// Solid fraction of wall particles.
    pub wall_fraction: Vec<Estimate>,
    /// Partial solid fraction per species `[species][bin]` (flowing).
    pub species_fraction: Vec<Vec<Estimate>>,
    /// Small-species fraction `c` among flowing solids.
    pub concentration: Vec<Estimate>,
    /// Mass-weighted velocity per component [m/s].
    pub velocity: Vec<[Estimate; 3]>,
    /// Shear rate `d V_flow / d y` [1/s].
    pub shear_rate: Vec<Estimate>,
    /// Granular temperature per direction [m^2/s^2].
    pub temperature: Vec<[Estimate; 3]>,
    /// Total granular temperature `(T_xx + T_yy + T_zz) / 3` [m^2/s^2].
    pub temperature_total: Vec<Estimate>,
}

/// Default number of blocks for `n` snapshots: `n` when `n <= 10` (every snapshot a block),
/// else 10.
pub fn default_blocks(n: usize) -> usize {
    n.min(10)
}

/// Plain pooled values of a set of profiles.
struct Pooled {
    solid: Vec<f64>,
    flow: Vec<f64>,
    wall: Vec<f64>,
    species: Vec<Vec<f64>>,
    conc: Vec<f64>,
    vel: Vec<[f64; 3]>,
    gamma: Vec<f64>,
    temp: Vec<[f64; 3]>,
    ttot: Vec<f64>,
}

fn pool(ps: &[Profile], n_species: usize) -> Pooled {
    let n = ps[0].bins();
    let cnt = ps.len() as f64;
    let mean_of = |f: &dyn Fn(&Profile, usize) -> f64| -> Vec<f64> {
        (0..n)
            .map(|b| ps.iter().map(|p| f(p, b)).sum::<f64>() / cnt)
            .collect()
    };
    let solid = mean_of(&|p, b| p.solid_fraction[b]);
    let wall = mean_of(&|p, b| p.wall_fraction[b]);
    let species: Vec<Vec<f64>> = (0..n_species)
        .map(|s| mean_of(&|p, b| p.species_fraction.get(s).map_or(0.0, |v| v[b])))
        .collect();
    let flow: Vec<f64> = (0..n).map(|b| species.iter().map(|s| s[b]).sum()).collect();
    let small = mean_of(&|p, b| p.small_fraction[b]);
    let conc = (0..n)
        .map(|b| {
            if flow[b] > 0.0 {
                small[b] / flow[b]
            } else {
                f64::NAN
            }
        })
        .collect();
    let mut vel = vec![[f64::NAN; 3]; n];
    let mut temp = vec![[f64::NAN; 3]; n];
    for b in 0..n {
        let m: f64 = ps.iter().map(|p| p.mass[b]).sum();
        if m <= 0.0 {
            continue;
        }
        for c in 0..3 {
            let v = ps
                .iter()
                .filter(|p| p.mass[b] > 0.0)
                .map(|p| p.mass[b] * p.velocity[b][c])
                .sum::<f64>()
                / m;
            let t = ps
                .iter()
                .filter(|p| p.mass[b] > 0.0)
                .map(|p| {
                    let d = p.velocity[b][c] - v;
                    p.mass[b] * (p.temperature[b][c] + d * d)
                })
                .sum::<f64>()
                / m;
            vel[b][c] = v;
            temp[b][c] = t;
        }
    }
    let k = ps[0].flow_axis.index();
    let vf: Vec<f64> = vel.iter().map(|v| v[k]).collect();
    let gamma = derivative(&vf, ps[0].bin_width, ps[0].periodic);
    let ttot = temp.iter().map(|t| (t[0] + t[1] + t[2]) / 3.0).collect();
    Pooled {
        solid,
        flow,
        wall,
        species,
        conc,
        vel,
        gamma,
        temp,
        ttot,
    }
}

/// Standard error of the mean of the finite values among `q` (`NaN` with fewer than two).
pub fn block_standard_error(q: &[f64]) -> f64 {
    let v: Vec<f64> = q.iter().copied().filter(|x| x.is_finite()).collect();
    let k = v.len();
    if k < 2 {
        return f64::NAN;
    }
    let m = v.iter().sum::<f64>() / k as f64;
    let ss: f64 = v.iter().map(|x| (x - m) * (x - m)).sum();
    (ss / (k as f64 * (k as f64 - 1.0))).sqrt()
}

/// Contiguous blocks: `n` items into `k` blocks whose lengths differ by at most one.
pub fn block_ranges(n: usize, k: usize) -> Vec<std::ops::Range<usize>> {
    let k = k.clamp(1, n.max(1));
    let base = n / k;
    let extra = n % k;
    let mut out = Vec::with_capacity(k);
    let mut start = 0;
    for j in 0..k {
        let len = base + usize::from(j < extra);
        out.push(start..start + len);
        start += len;
    }
    out
}

/// Averages the profiles of one window (time order) with errors from `blocks` contiguous
/// blocks of snapshots.
///
/// Errors: no profile, `blocks` of 0 or more than the number of profiles, profiles with
/// different bins.
pub fn average(profiles: &[Profile], blocks: usize) -> Result<AveragedProfile> {
    if blocks == 0 || blocks > profiles.len().max(1) {
        return Err(FieldsError::OutOfRange {
            field: "blocks",
            value: blocks.to_string(),
            allowed: "1 ..= number of snapshots in the window",
        });
    }
    let groups: Vec<Vec<Profile>> = block_ranges(profiles.len(), blocks)
        .into_iter()
        .map(|r| profiles[r].to_vec())
        .collect();
    average_blocks(&groups)
}

/// Averages profiles given already cut into blocks: the estimate pools every profile of every
/// block, the error comes from the spread of the block values (see the module docs). With
/// blocks made of spatial strips ([`profile_strips`](super::profile_strips)), each block
/// holding one strip over all snapshots of a window, the error is a spatial block error;
/// the strips have equal areas, so pooling them gives the whole-cell estimate.
pub fn average_blocks(blocks: &[Vec<Profile>]) -> Result<AveragedProfile> {
    let profiles: Vec<Profile> = blocks.iter().flatten().cloned().collect();
    let first = profiles
        .first()
        .ok_or_else(|| FieldsError::NotEnoughData("no profile to average".into()))?;
    if blocks.iter().any(Vec::is_empty) {
        return Err(FieldsError::NotEnoughData("an empty block".into()));
    }
    for p in &profiles[1..] {
        same_bins(first, p)?;
    }
    let n_species = profiles
        .iter()
        .map(|p| p.species_fraction.len())
        .max()
        .unwrap_or(1);
    let all = pool(&profiles, n_species);
    let parts: Vec<Pooled> = blocks.iter().map(|b| pool(b, n_species)).collect();
    let n = first.bins();
    let est = |sel: &dyn Fn(&Pooled, usize) -> f64| -> Vec<Estimate> {
        (0..n)
            .map(|b| {
                let q: Vec<f64> = parts.iter().map(|p| sel(p, b)).collect();
                Estimate {
                    mean: sel(&all, b),
                    err: block_standard_error(&q),
                }
            })
            .collect()
    };
    let est3 = |sel: &dyn Fn(&Pooled, usize, usize) -> f64| -> Vec<[Estimate; 3]> {
        let cs: Vec<Vec<Estimate>> = (0..3).map(|c| est(&|p, b| sel(p, b, c))).collect();
        (0..n).map(|b| [cs[0][b], cs[1][b], cs[2][b]]).collect()
    };
    let mut times: Vec<f64> = profiles.iter().map(|p| p.time).collect();
    times.sort_by(f64::total_cmp);
    times.dedup();
    Ok(AveragedProfile {
        time: times.iter().sum::<f64>() / times.len() as f64,
        t_first: times[0],
        t_last: times[times.len() - 1],
        snapshots: times.len(),
        blocks: parts.len(),
        axis: first.axis,
        flow_axis: first.flow_axis,
        centres: first.centres.clone(),
        bin_width: first.bin_width,
        solid_fraction: est(&|p, b| p.solid[b]),
        flow_fraction: est(&|p, b| p.flow[b]),
        wall_fraction: est(&|p, b| p.wall[b]),
        species_fraction: (0..n_species)
            .map(|s| est(&|p, b| p.species[s][b]))
            .collect(),
        concentration: est(&|p, b| p.conc[b]),
        velocity: est3(&|p, b, c| p.vel[b][c]),
        shear_rate: est(&|p, b| p.gamma[b]),
        temperature: est3(&|p, b, c| p.temp[b][c]),
        temperature_total: est(&|p, b| p.ttot[b]),
    })
}
