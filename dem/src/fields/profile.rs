//! Depth profiles: coarse-graining of one snapshot along one axis.
//!
//! Every particle is spread over the bins with a weight `w_ib` that is the share of its volume
//! `V_i` given to bin `b`, either by exact binning (the sphere-slab intersection volume) or by
//! a Gaussian kernel (see [`Kernel`]). With bin width `h` and cross-section `A` (the box
//! lengths along the two other axes multiplied), the fields are
//!
//! - solid fraction `phi_b = sum_i w_ib / (A h)` (per species, flowing only; plus walls where
//!   asked),
//! - small-species fraction `c_b = phi_small,b / phi_flow,b` (flowing particles only),
//! - mass-weighted velocity `V_b = sum_i rho_i w_ib v_i / sum_i rho_i w_ib` (flowing only),
//! - granular temperature per direction (eq. 4.2 of the source, `T = <u^2> - <u>^2`):
//!   `T_b,k = sum_i rho_i w_ib (v_ik - U_k(y_i))^2 / M_b - (sum_i rho_i w_ib (v_ik - U_k(y_i)) / M_b)^2`,
//!   the mass-weighted variance of the velocity about the local mean `U(y)`, the piecewise
//!   linear interpolation of the bin means `V_b` at the particle centre `y_i`. Taking the
//!   fluctuation about the local rather than the bin mean removes the spurious
//!   `gamma_dot^2 h^2 / 12` that a mean shear adds to a bin variance.
//!
//! Wall particles (`Snapshot::is_wall`) never enter the velocity, temperature or `c`; they
//! enter the solid fraction only when [`ProfileSpec::walls_in_solid_fraction`] is set (their
//! own share is always reported in [`Profile::wall_fraction`]).
//!
//! Cost: one pass over the particles for the densities and means, one for the temperature;
//! each particle touches `O(2r/h + 1)` bins (exact) or `O(6w/h + 1)` bins (Gaussian): O(N).

use super::error::{FieldsError, Result, out_of_range};
use super::geometry::{Axis, sphere_slab_volume};
use super::snapshot::Snapshot;

/// How a particle is spread over the bins.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kernel {
    /// Exact binning: bin `[z1, z2)` receives the volume of the sphere between the planes
    /// `z1` and `z2`, `V = F(z2 - z) - F(z1 - z)` with the cap formula
    /// `F(s) = pi (r^2 u - u^3/3 + 2 r^3/3)`, `u = clamp(s, -r, r)`
    /// ([`sphere_volume_below`](super::geometry::sphere_volume_below)). The shares of one
    /// sphere sum to its volume exactly (inside the binned range).
    Exact,
    /// Gaussian kernel of width `width` [m] (standard deviation), cut off at `3 width`:
    /// `phi(d) ~ exp(-x^2/2) - exp(-9/2) (1 + (9 - x^2)/2)`, `x = d / w`, for `|x| < 3`
    /// (a Gaussian whose value and slope are brought to zero at the cutoff; a hard cut would
    /// make the weights jump as a particle crosses a cutoff and leave a ripple of about
    /// `5e-4 h/w` in the fields, the smooth cut leaves about `1e-7` at `h = w/8`). Each particle is a point volume at its
    /// centre; the field is sampled at the bin centres `y_b`, and bin `b` receives the share
    /// `V_i phi(y_b - y_i) / sum_k phi(y_k - y_i)`, the sum running over every bin centre
    /// within the cutoff (also those beyond a non-periodic end of the range). This discrete
    /// normalisation makes the shares of a particle sum to its volume exactly; for `h << w`
    /// it equals the continuous normalisation `1 / (sqrt(2 pi) w erf(3/sqrt 2))` times `h`.
    /// Near a non-periodic end the share beyond the end is not counted (the solid fraction
    /// drops there); bins should be at most about `w` wide to resolve the kernel (where no
    /// bin centre lies within `3w` of a particle, it goes whole to the bin holding its
    /// centre).
    Gaussian {
        /// Kernel standard deviation [m], > 0.
        width: f64,
    },
}

/// What to coarse-grain and how.
#[derive(Debug, Clone, PartialEq)]
pub struct ProfileSpec {
    /// The profile axis (bins along it), e.g. the normal to the base of a chute.
    pub axis: Axis,
    /// The streamwise axis: the shear rate is `d V_flow / d y`.
    pub flow_axis: Axis,
    /// Lower end of the binned range along `axis` [m].
    pub lo: f64,
    /// Upper end of the binned range along `axis` [m], > `lo`.
    pub hi: f64,
    /// Number of equal bins tiling `[lo, hi]`, >= 1.
    pub bins: usize,
    /// Exact binning or Gaussian kernel.
    pub kernel: Kernel,
    /// Species counted as "small" in the small-species fraction `c`.
    pub small_species: Vec<u32>,
    /// Whether wall particles count in [`Profile::solid_fraction`] (default false).
    pub walls_in_solid_fraction: bool,
    /// Material density per species index [kg/m^3] for the mass weights; empty (the default)
    /// means one density for all species (then only ratios matter and masses are in units of
    /// that density).
    pub density: Vec<f64>,
}

impl ProfileSpec {
    /// A spec with exact binning, flow along x, no small species and no walls in phi.
    pub fn new(axis: Axis, lo: f64, hi: f64, bins: usize) -> Self {
        ProfileSpec {
            axis,
            flow_axis: Axis::X,
            lo,
            hi,
            bins,
            kernel: Kernel::Exact,
            small_species: Vec::new(),
            walls_in_solid_fraction: false,
            density: Vec::new(),
        }
    }

    /// Checks the ranges of every field.
    pub fn validate(&self) -> Result<()> {
        if !(self.lo.is_finite() && self.hi.is_finite() && self.hi > self.lo) {
            return Err(out_of_range(
                "profile range",
                format!("[{}, {}]", self.lo, self.hi),
                "finite, hi > lo",
            ));
        }
        if self.bins == 0 {
            return Err(out_of_range("bins", 0, ">= 1"));
        }
        if self.flow_axis == self.axis {
            return Err(out_of_range(
                "flow_axis",
                self.flow_axis,
                "an axis other than the profile axis",
            ));
        }
        if let Kernel::Gaussian { width } = self.kernel
            && !(width.is_finite() && width > 0.0)
        {
            return Err(out_of_range("kernel width", width, "finite, > 0"));
        }
        for &d in &self.density {
            if !(d.is_finite() && d > 0.0) {
                return Err(out_of_range("density", d, "finite, > 0 kg/m^3"));
            }
        }
        Ok(())
    }

    /// Bin width `h = (hi - lo) / bins` [m].
    pub fn bin_width(&self) -> f64 {
        (self.hi - self.lo) / self.bins as f64
    }

    /// Bin centres [m].
    pub fn centres(&self) -> Vec<f64> {
        let h = self.bin_width();
        (0..self.bins)
            .map(|b| self.lo + (b as f64 + 0.5) * h)
            .collect()
    }

    fn density_of(&self, species: u32) -> f64 {
        if self.density.is_empty() {
            1.0
        } else {
            self.density
                .get(species as usize)
                .copied()
                .unwrap_or(self.density[self.density.len() - 1])
        }
    }
}

/// The coarse-grained depth profile of one snapshot. Bins without flowing mass hold `NaN`
/// velocities, temperatures and concentrations.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    /// Time of the snapshot [s].
    pub time: f64,
    /// Profile axis.
    pub axis: Axis,
    /// Streamwise axis (for the shear rate).
    pub flow_axis: Axis,
    /// Bin width [m].
    pub bin_width: f64,
    /// Bin centres [m] (in box coordinates).
    pub centres: Vec<f64>,
    /// Cross-section of a bin [m^2] (product of the box lengths along the other two axes).
    pub area: f64,
    /// Whether the bins were wrapped periodically (the range is the whole periodic box).
    pub periodic: bool,
    /// Solid fraction of flowing particles, plus walls if the spec asked for it.
    pub solid_fraction: Vec<f64>,
    /// Solid fraction of wall particles alone.
    pub wall_fraction: Vec<f64>,
    /// Partial solid fraction of flowing particles per species: `species_fraction[s][b]`.
    pub species_fraction: Vec<Vec<f64>>,
    /// Partial solid fraction of the flowing small species (sum over `small_species`).
    pub small_fraction: Vec<f64>,
    /// Flowing mass weight in each bin, `M_b = sum_i rho_i w_ib` [kg with densities in
    /// kg/m^3].
    pub mass: Vec<f64>,
    /// Mass-weighted mean velocity of the flowing particles [m/s].
    pub velocity: Vec<[f64; 3]>,
    /// Granular temperature per direction, `T_xx, T_yy, T_zz` [m^2/s^2].
    pub temperature: Vec<[f64; 3]>,
}

impl Profile {
    /// Number of bins.
    pub fn bins(&self) -> usize {
        self.centres.len()
    }

    /// Solid fraction of all flowing particles (every species, no walls).
    pub fn flow_fraction(&self) -> Vec<f64> {
        (0..self.bins())
            .map(|b| self.species_fraction.iter().map(|s| s[b]).sum())
            .collect()
    }

    /// Small-species fraction `c = phi_small / phi_flow` (`NaN` where no flowing particle).
    pub fn concentration(&self) -> Vec<f64> {
        self.flow_fraction()
            .iter()
            .zip(&self.small_fraction)
            .map(|(&f, &s)| if f > 0.0 { s / f } else { f64::NAN })
            .collect()
    }

    /// Shear rate `d V_flow / d y` [1/s], by the difference scheme of [`derivative`].
    pub fn shear_rate(&self) -> Vec<f64> {
        let k = self.flow_axis.index();
        let v: Vec<f64> = self.velocity.iter().map(|v| v[k]).collect();
        derivative(&v, self.bin_width, self.periodic)
    }

    /// Total granular temperature `T = (T_xx + T_yy + T_zz) / 3` [m^2/s^2].
    pub fn temperature_total(&self) -> Vec<f64> {
        self.temperature
            .iter()
            .map(|t| (t[0] + t[1] + t[2]) / 3.0)
            .collect()
    }
}

/// Derivative of a sampled profile on equal bins of width `h`.
///
/// Interior bins: central difference `(f[b+1] - f[b-1]) / (2h)` (second order); end bins of a
/// non-periodic profile: the second-order one-sided difference
/// `(-3 f[0] + 4 f[1] - f[2]) / (2h)` (mirror at the top). Where a neighbour is `NaN` (an empty
/// bin) the first-order one-sided difference with the other neighbour is used; `NaN` where
/// neither exists. Periodic profiles wrap the neighbours. All three schemes are exact for a
/// linear profile.
pub fn derivative(f: &[f64], h: f64, periodic: bool) -> Vec<f64> {
    let n = f.len();
    let get = |i: isize| -> f64 {
        if periodic {
            f[i.rem_euclid(n as isize) as usize]
        } else if i < 0 || i >= n as isize {
            f64::NAN
        } else {
            f[i as usize]
        }
    };
    (0..n as isize)
        .map(|b| {
            let (fm, f0, fp) = (get(b - 1), get(b), get(b + 1));
            if !f0.is_finite() {
                return f64::NAN;
            }
            match (fm.is_finite(), fp.is_finite()) {
                (true, true) => (fp - fm) / (2.0 * h),
                (false, true) => {
                    let fpp = get(b + 2);
                    if fm.is_nan() && b == 0 && fpp.is_finite() {
                        (-3.0 * f0 + 4.0 * fp - fpp) / (2.0 * h)
                    } else {
                        (fp - f0) / h
                    }
                }
                (true, false) => {
                    let fmm = get(b - 2);
                    if b == n as isize - 1 && fmm.is_finite() {
                        (3.0 * f0 - 4.0 * fm + fmm) / (2.0 * h)
                    } else {
                        (f0 - fm) / h
                    }
                }
                (false, false) => f64::NAN,
            }
        })
        .collect()
}

/// Per-particle bin weights along one axis (shared by profiles and 2D fields).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Binner {
    pub lo: f64,
    pub h: f64,
    pub n: usize,
    pub periodic: bool,
    pub len: f64,
    pub kernel: Kernel,
}

impl Binner {
    /// Calls `f(bin, share)` for every bin that receives part of a sphere of radius `r` and
    /// volume `vol` centred at `s`; the shares are volumes [m^3].
    #[inline]
    pub fn for_each(&self, s: f64, r: f64, vol: f64, mut f: impl FnMut(usize, f64)) {
        let s = if self.periodic {
            self.lo + (s - self.lo).rem_euclid(self.len)
        } else {
            s
        };
        let n = self.n as i64;
        match self.kernel {
            Kernel::Exact => {
                let k0 = ((s - r - self.lo) / self.h).floor() as i64;
                let k1 = ((s + r - self.lo) / self.h).floor() as i64;
                for k in k0..=k1 {
                    let idx = if self.periodic {
                        k.rem_euclid(n)
                    } else if (0..n).contains(&k) {
                        k
                    } else {
                        continue;
                    };
                    let z1 = self.lo + k as f64 * self.h;
                    let v = sphere_slab_volume(r, z1 - s, z1 + self.h - s);
                    if v > 0.0 {
                        f(idx as usize, v);
                    }
                }
            }
            Kernel::Gaussian { width } => {
                let cut = 3.0 * width;
                let k0 = ((s - cut - self.lo) / self.h - 0.5).floor() as i64;
                let k1 = ((s + cut - self.lo) / self.h - 0.5).ceil() as i64;
                // Discrete normalisation over every bin the cutoff reaches (also beyond a
                // non-periodic end), so that the shares of a particle sum to its volume.
                let mut norm = 0.0;
                for k in k0..=k1 {
                    let d = self.lo + (k as f64 + 0.5) * self.h - s;
                    norm += gaussian_c1(d / width);
                }
                if norm <= 0.0 {
                    // Kernel narrower than the bins: no bin centre within the cutoff. The
                    // particle goes whole to the bin holding its centre (volume conserved).
                    let k = ((s - self.lo) / self.h).floor() as i64;
                    let idx = if self.periodic {
                        Some(k.rem_euclid(n))
                    } else {
                        (0..n).contains(&k).then_some(k)
                    };
                    if let Some(idx) = idx {
                        f(idx as usize, vol);
                    }
                    return;
                }
                for k in k0..=k1 {
                    let idx = if self.periodic {
                        k.rem_euclid(n)
                    } else if (0..n).contains(&k) {
                        k
                    } else {
                        continue;
                    };
                    let d = self.lo + (k as f64 + 0.5) * self.h - s;
                    let g = gaussian_c1(d / width);
                    if g > 0.0 {
                        f(idx as usize, vol * g / norm);
                    }
                }
            }
        }
    }
}

/// The Gaussian truncated at `|x| = 3` so that value and slope vanish there (C1):
/// `g(x) = exp(-x^2/2) - exp(-9/2) (1 + (9 - x^2)/2)` for `|x| < 3`, else 0.
#[inline]
pub(crate) fn gaussian_c1(x: f64) -> f64 {
    const E: f64 = 0.011_108_996_538_242_306; // exp(-4.5)
    let x2 = x * x;
    if x2 >= 9.0 {
        0.0
    } else {
        ((-0.5 * x2).exp() - E * (1.0 + 0.5 * (9.0 - x2))).max(0.0)
    }
}

/// Whether a binned range `[lo, hi]` along `axis` is the whole periodic box.
pub(crate) fn range_is_periodic(snap: &Snapshot, axis: Axis, lo: f64, hi: f64) -> bool {
    let k = axis.index();
    let len = snap.box_hi[k] - snap.box_lo[k];
    snap.periodic[k]
        && (lo - snap.box_lo[k]).abs() <= 1e-9 * len
        && (hi - snap.box_hi[k]).abs() <= 1e-9 * len
}

/// Linear interpolation of bin-centre values `v` (with `NaN` gaps) at `s`; constant beyond
/// the first and last valid centre, periodic images where `periodic`.
pub(crate) struct Interp {
    xs: Vec<f64>,
    vs: Vec<[f64; 3]>,
}

impl Interp {
    pub fn new(centres: &[f64], v: &[[f64; 3]], periodic: bool, len: f64) -> Self {
        let mut xs = Vec::new();
        let mut vs = Vec::new();
        let valid: Vec<usize> = (0..centres.len())
            .filter(|&b| v[b][0].is_finite())
            .collect();
        if periodic && !valid.is_empty() {
            let last = *valid.last().unwrap();
            xs.push(centres[last] - len);
            vs.push(v[last]);
        }
        for &b in &valid {
            xs.push(centres[b]);
            vs.push(v[b]);
        }
        if periodic && !valid.is_empty() {
            xs.push(centres[valid[0]] + len);
            vs.push(v[valid[0]]);
        }
        Interp { xs, vs }
    }

    pub fn at(&self, s: f64) -> [f64; 3] {
        let n = self.xs.len();
        if n == 0 {
            return [f64::NAN; 3];
        }
        if s <= self.xs[0] {
            return self.vs[0];
        }
        if s >= self.xs[n - 1] {
            return self.vs[n - 1];
        }
        let j = self.xs.partition_point(|&x| x <= s).clamp(1, n - 1);
        let (x0, x1) = (self.xs[j - 1], self.xs[j]);
        let t = (s - x0) / (x1 - x0);
        let (a, b) = (self.vs[j - 1], self.vs[j]);
        [
            a[0] + t * (b[0] - a[0]),
            a[1] + t * (b[1] - a[1]),
            a[2] + t * (b[2] - a[2]),
        ]
    }
}

/// Coarse-grains one snapshot into a depth profile.
///
/// Errors: an invalid spec ([`ProfileSpec::validate`]) or snapshot
/// ([`Snapshot::validate`]).
pub fn profile(snap: &Snapshot, spec: &ProfileSpec) -> Result<Profile> {
    profile_impl(snap, spec, |_| true, 1.0)
}

/// Coarse-grains one snapshot into `strips` profiles, one per equal strip of the box along
/// `strip_axis` (a particle belongs to the strip holding its centre, wrapped into the box;
/// each strip's cross-section is the box cross-section divided by `strips`). Used for spatial
/// block errors when a window has a single snapshot: along a homogeneous (periodic) direction
/// the strips are nearly independent samples of the same profile.
pub fn profile_strips(
    snap: &Snapshot,
    spec: &ProfileSpec,
    strip_axis: Axis,
    strips: usize,
) -> Result<Vec<Profile>> {
    if strips == 0 {
        return Err(out_of_range("strips", 0, ">= 1"));
    }
    if strip_axis == spec.axis {
        return Err(out_of_range(
            "strip axis",
            strip_axis,
            "an axis other than the profile axis",
        ));
    }
    let k = strip_axis.index();
    let lo = snap.box_lo[k];
    let len = snap.box_length(strip_axis);
    let strip_of = |i: usize| -> usize {
        let x = snap.coordinate(i, strip_axis);
        (((x - lo) / len * strips as f64).floor().max(0.0) as usize).min(strips - 1)
    };
    (0..strips)
        .map(|j| profile_impl(snap, spec, |i| strip_of(i) == j, strips as f64))
        .collect()
}

fn profile_impl(
    snap: &Snapshot,
    spec: &ProfileSpec,
    keep: impl Fn(usize) -> bool,
    area_divisor: f64,
) -> Result<Profile> {
    spec.validate()?;
    snap.validate()?;
    let axis = spec.axis;
    let n = spec.bins;
    let h = spec.bin_width();
    let [o1, o2] = axis.others();
    let area = snap.box_length(o1) * snap.box_length(o2) / area_divisor;
    let periodic = range_is_periodic(snap, axis, spec.lo, spec.hi);
    let binner = Binner {
        lo: spec.lo,
        h,
        n,
        periodic,
        len: snap.box_length(axis),
        kernel: spec.kernel,
    };
    let n_species = snap
        .species
        .iter()
        .copied()
        .chain(spec.small_species.iter().copied())
        .max()
        .map_or(1, |m| m as usize + 1);
    let mut species_vol = vec![vec![0.0; n]; n_species];
    let mut wall_vol = vec![0.0; n];
    let mut mass = vec![0.0; n];
    let mut mom = vec![[0.0; 3]; n];
    let k = axis.index();
    for i in (0..snap.len()).filter(|&i| keep(i)) {
        let s = snap.position[i][k];
        let r = snap.radius[i];
        let vol = snap.volume(i);
        if snap.is_wall[i] {
            binner.for_each(s, r, vol, |b, w| wall_vol[b] += w);
        } else {
            let sp = snap.species[i] as usize;
            let rho = spec.density_of(snap.species[i]);
            let v = snap.velocity[i];
            binner.for_each(s, r, vol, |b, w| {
                species_vol[sp][b] += w;
                let m = w * rho;
                mass[b] += m;
                mom[b][0] += m * v[0];
                mom[b][1] += m * v[1];
                mom[b][2] += m * v[2];
            });
        }
    }
    let velocity: Vec<[f64; 3]> = (0..n)
        .map(|b| {
            if mass[b] > 0.0 {
                [
                    mom[b][0] / mass[b],
                    mom[b][1] / mass[b],
                    mom[b][2] / mass[b],
                ]
            } else {
                [f64::NAN; 3]
            }
        })
        .collect();
    // Second pass: fluctuations about the local (interpolated) mean velocity.
    let centres = spec.centres();
    let interp = Interp::new(&centres, &velocity, periodic, binner.len);
    let mut s1 = vec![[0.0; 3]; n];
    let mut s2 = vec![[0.0; 3]; n];
    for i in (0..snap.len()).filter(|&i| keep(i)) {
        if snap.is_wall[i] {
            continue;
        }
        let s = if periodic {
            snap.coordinate(i, axis)
        } else {
            snap.position[i][k]
        };
        let u = interp.at(s);
        let v = snap.velocity[i];
        let dv = [v[0] - u[0], v[1] - u[1], v[2] - u[2]];
        let rho = spec.density_of(snap.species[i]);
        binner.for_each(s, snap.radius[i], snap.volume(i), |b, w| {
            let m = w * rho;
            for c in 0..3 {
                s1[b][c] += m * dv[c];
                s2[b][c] += m * dv[c] * dv[c];
            }
        });
    }
    let temperature = (0..n)
        .map(|b| {
            if mass[b] > 0.0 {
                let mut t = [0.0; 3];
                for c in 0..3 {
                    let m1 = s1[b][c] / mass[b];
                    t[c] = (s2[b][c] / mass[b] - m1 * m1).max(0.0);
                }
                t
            } else {
                [f64::NAN; 3]
            }
        })
        .collect();
    let bin_vol = area * h;
    let species_fraction: Vec<Vec<f64>> = species_vol
        .iter()
        .map(|v| v.iter().map(|x| x / bin_vol).collect())
        .collect();
    let wall_fraction: Vec<f64> = wall_vol.iter().map(|x| x / bin_vol).collect();
    let mut small_fraction = vec![0.0; n];
    let mut small: Vec<u32> = spec.small_species.clone();
    small.sort_unstable();
    small.dedup();
    for &s in &small {
        for b in 0..n {
            small_fraction[b] += species_fraction[s as usize][b];
        }
    }
    let solid_fraction = (0..n)
        .map(|b| {
            let f: f64 = species_fraction.iter().map(|s| s[b]).sum();
            if spec.walls_in_solid_fraction {
                f + wall_fraction[b]
            } else {
                f
            }
        })
        .collect();
    Ok(Profile {
        time: snap.time,
        axis,
        flow_axis: spec.flow_axis,
        bin_width: h,
        centres,
        area,
        periodic,
        solid_fraction,
        wall_fraction,
        species_fraction,
        small_fraction,
        mass,
        velocity,
        temperature,
    })
}

/// Checks that two profiles share bins (used by averaging).
pub(crate) fn same_bins(a: &Profile, b: &Profile) -> Result<()> {
    if a.centres.len() != b.centres.len()
        || a.axis != b.axis
        || (a.bin_width - b.bin_width).abs() > 1e-12 * a.bin_width.abs()
        || (a.centres[0] - b.centres[0]).abs() > 1e-9 * a.bin_width.abs()
    {
        return Err(FieldsError::Inconsistent(format!(
            "profiles at t = {} and t = {} have different bins",
            a.time, b.time
        )));
    }
    Ok(())
}
