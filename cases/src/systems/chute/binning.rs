//! Recording during the run: coarse-grained depth profiles (the dataset), the mixing indices
//! IS, RSD and 1 - M_L against time (Figs. 44-46 of the source) and the shear rate against
//! time (Fig. 42).
//!
//! Profiles. Every `output.sample_interval` the snapshot is coarse-grained by exact binning
//! ([`dem::fields::profile`]) into `output.bins` equal bins on `[z_0, z_0 + H]`, where `z_0` is
//! the top of the rough base and `H` the depth of the settled bed (the height at which the
//! solid fraction of the settled bed falls to half its bulk value). The samples of each
//! `output.profile_interval` are averaged ([`dem::fields::average`]) into one dataset time,
//! labelled with the mean sample time. The error of `c` accounts for the time correlation of
//! the samples ([`apply_error_model`]: detrended series, pooled integrated autocorrelation
//! time). The bins: `output.bins`, or the nearest whole number of bins of `output.bin_width`
//! large diameters. Each frame's free surface is found ([`Binning::surface`]) and each row
//! carries the fraction of its window's frames in which the bin lay in a boundary layer
//! (within `d_large / 2` of the base or the surface; column `boundary`). The initial profile (`t = 0`, one snapshot) carries the counting error
//! of one sample; its `gamma_dot`, `T` (and `vx`) are those of the first window, since the bed
//! is at rest at `t = 0` and the initial row only gives the model its initial condition.
//!
//! Indices (per sample, on the bins' tracer fraction `C_i`, `C = c` for the small tracer,
//! `1 - c` for the large one, `<C>` the bed's tracer volume fraction): `IS` (eq. 2.18),
//! `RSD = IS / <C>` (eq. 2.21) and `1 - M_L` (eq. 2.19) with the binary references for the
//! mean number of spheres per bin.

use super::case::{ChuteCase, Tracer};
use super::rows::RowRec;
use dem::fields::{self, Axis, Profile, ProfileSpec, Snapshot};
use serde::{Deserialize, Serialize};

/// One sample of the time series.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// Time since the start of the flow [s].
    pub t: f64,
    /// Intensity of segregation of the tracer.
    pub is: f64,
    /// Relative standard deviation of the tracer.
    pub rsd: f64,
    /// `1 - M_L` (derived Lacey index).
    pub one_minus_lacey: f64,
    /// Depth-averaged shear rate `gbar = mean_b d vx / dy` [1/s].
    pub gamma_dot: f64,
    /// Mass-weighted mean streamwise velocity of the bed [m/s].
    pub u_mean: f64,
    /// Streamwise velocity in the top bin [m/s].
    pub u_surface: f64,
    /// Flowing solid volume inside the profile range divided by the whole flowing volume.
    pub volume_in_range: f64,
    /// Free surface above the base in this frame [m]: where the flowing solid fraction
    /// (slices of a quarter small diameter) falls to half its bulk value.
    #[serde(default)]
    pub surface: f64,
}

/// What is known about the bed and the coarse-graining.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Binning {
    /// Top of the base, `y = 0` [m].
    pub z0: f64,
    /// Depth of the bed `H` [m].
    pub height: f64,
    /// Number of bins.
    pub bins: usize,
    /// Small species.
    pub small: Vec<u32>,
    /// Density per species (flowing species, then the base) [kg/m^3].
    pub density: Vec<f64>,
    /// Tracer volume fraction of the bed `<C>`.
    pub tracer_mean: f64,
    /// Whether the tracer is the small group.
    pub tracer_small: bool,
    /// Mean number of flowing spheres per bin.
    pub spheres_per_bin: f64,
    /// Total flowing solid volume [m^3].
    pub solid_volume: f64,
    /// Small diameter of the model [m].
    #[serde(default)]
    pub d_small: f64,
    /// Large diameter of the model [m]: the boundary layers are `d_large / 2` thick.
    #[serde(default)]
    pub d_large: f64,
    /// Gravity normal to the base, `g cos(theta)` [m/s^2] (for the pressure).
    #[serde(default)]
    pub g_normal: f64,
}

/// Direct measurements of one frame, per bin.
#[derive(Debug, Clone, PartialEq)]
pub struct Direct {
    /// Overburden pressure at the bin centre [Pa].
    pub p: Vec<f64>,
    /// Normal velocity of the small species minus that of all flowing spheres, sign flipped
    /// (positive: small spheres sink) [m/s]; NaN where a bin holds no small sphere
    /// ([`crate::dataset::direct::segregation_velocity`]).
    pub w_s: Vec<f64>,
    /// Mass-weighted particle density of the bin [kg/m^3].
    pub rho: Vec<f64>,
}

/// Why recording failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RecordError {
    /// Coarse-graining failed.
    #[error("coarse-graining: {0}")]
    Fields(#[from] fields::FieldsError),
    /// Too few samples for the error model.
    #[error(
        "the error model of c needs at least {need} flow samples, the run has {have} \
         (allowed: a longer run.duration or a shorter output.sample_interval)"
    )]
    TooFewSamples {
        /// Samples recorded.
        have: usize,
        /// Samples needed.
        need: usize,
    },
    /// A bin holds no flowing sphere.
    #[error(
        "bin {bin} (y = {y:.4} m) holds no flowing sphere at t = {t:.3} s (allowed: fewer `output.bins`)"
    )]
    EmptyBin {
        /// Bin index.
        bin: usize,
        /// Bin centre above the base [m].
        y: f64,
        /// Time [s].
        t: f64,
    },
}

impl Binning {
    /// Sets up the binning from the settled bed at `t = 0`.
    pub fn from_settled(
        case: &ChuteCase,
        snap: &Snapshot,
        z0: f64,
    ) -> Result<Binning, RecordError> {
        let d_min = case
            .species
            .iter()
            .map(|s| s.diameter)
            .fold(f64::INFINITY, f64::min);
        let d_max = case.species.iter().map(|s| s.diameter).fold(0.0, f64::max);
        let top = snap
            .position
            .iter()
            .zip(&snap.is_wall)
            .filter(|(_, w)| !**w)
            .map(|(p, _)| p[2])
            .fold(z0, f64::max)
            + d_max;
        let h = 0.25 * d_min;
        let nb = ((top - z0) / h).ceil().max(2.0) as usize;
        let mut spec = ProfileSpec::new(Axis::Z, z0, z0 + nb as f64 * h, nb);
        spec.flow_axis = Axis::X;
        let p = fields::profile(snap, &spec)?;
        let phi = p.flow_fraction();
        // bulk: bins from 2 d_max above the base up to 70 % of the flowing volume
        let total: f64 = phi.iter().sum();
        let mut cum = 0.0;
        let (mut s, mut n) = (0.0, 0usize);
        for (b, &f) in phi.iter().enumerate() {
            cum += f;
            let zc = p.centres[b];
            if zc > z0 + 2.0 * d_max && cum <= 0.7 * total {
                s += f;
                n += 1;
            }
        }
        let bulk = if n > 0 {
            s / n as f64
        } else {
            phi.iter().cloned().fold(0.0, f64::max)
        };
        let surface = phi
            .iter()
            .enumerate()
            .filter(|(_, f)| **f >= 0.5 * bulk)
            .map(|(b, _)| p.centres[b])
            .fold(z0, f64::max);
        let height = surface - z0;
        // Bins: as given, else the nearest whole number of bins of `bin_width` large
        // diameters (at least 2).
        let bins = case.bins.unwrap_or_else(|| {
            ((height / (case.bin_width * case.d_large)).round() as usize).max(2)
        });
        let small = case.small_species();
        let mut density: Vec<f64> = case
            .species
            .iter()
            .map(|s| case.materials[s.material].density)
            .collect();
        density.push(case.materials[case.base_material].density);
        let small_frac = case.small_volume_fraction();
        let tracer_small = case.tracer == Tracer::Small;
        Ok(Binning {
            z0,
            height,
            bins,
            small,
            density,
            tracer_mean: if tracer_small {
                small_frac
            } else {
                1.0 - small_frac
            },
            tracer_small,
            spheres_per_bin: case.flowing_count() as f64 / bins as f64,
            solid_volume: case.solid_volume(),
            d_small: case.d_small,
            d_large: case.d_large,
            g_normal: case.gravity * case.angle_deg.to_radians().cos(),
        })
    }

    /// Direct measurements of one frame ([`Direct`]): the pressure from the weight of the
    /// flowing spheres above each bin centre (slices of a quarter small diameter up to
    /// `2 H + 2 d_large`; in a steady periodic chute the normal stress is exactly this
    /// overburden, and during a spin-up the normal acceleration is negligible), and the
    /// small species' normal velocity relative to the mixture.
    pub fn direct(&self, snap: &Snapshot, p: &Profile) -> Result<Direct, RecordError> {
        let slice = 0.25 * self.d_small.max(1e-12);
        let top = 2.0 * self.height + 2.0 * self.d_large;
        let n = ((top / slice).ceil() as usize).clamp(2, 20_000);
        let mut spec = ProfileSpec::new(Axis::Z, self.z0, self.z0 + n as f64 * slice, n);
        spec.flow_axis = Axis::X;
        spec.density = self.density.clone();
        let fine = fields::profile(snap, &spec)?;
        let area = fine.area;
        let w = self.height / self.bins as f64;
        let pressure: Vec<f64> = (0..self.bins)
            .map(|b| {
                let y = (b as f64 + 0.5) * w;
                // Mass above y: whole slices above, part of the slice holding y.
                let k = ((y / slice).floor() as usize).min(n - 1);
                let part = ((k + 1) as f64 * slice - y) / slice;
                let above: f64 = fine.mass[k + 1..].iter().sum::<f64>() + part * fine.mass[k];
                self.g_normal * above / area
            })
            .collect();
        // The definition shared with the coarse-graining of dumps.
        let w_s = crate::dataset::direct::segregation_velocity(snap, &self.spec(), p)?;
        let flow = p.flow_fraction();
        let rho = (0..self.bins)
            .map(|b| p.mass[b] / (flow[b] * p.area * p.bin_width))
            .collect();
        Ok(Direct {
            p: pressure,
            w_s,
            rho,
        })
    }

    /// The same layer cut into `bins` bins.
    pub fn with_bins(&self, bins: usize) -> Binning {
        Binning {
            spheres_per_bin: self.spheres_per_bin * self.bins as f64 / bins as f64,
            bins,
            ..self.clone()
        }
    }

    /// The free surface above the base [m] in one snapshot: the flowing solid fraction in
    /// slices of a quarter small diameter from the base to `2 H + 2 d_large` above it; bulk
    /// value the median of the slices above half the maximum; the surface where the profile
    /// last falls to half the bulk value (linear between slice centres).
    pub fn surface(&self, snap: &Snapshot) -> Result<f64, RecordError> {
        let search = fields::SurfaceSearch {
            axis: Axis::Z,
            flow_axis: Axis::X,
            base: self.z0,
            height: self.height,
            d_small: self.d_small,
            d_large: self.d_large,
        };
        Ok(search.surface(snap)?)
    }

    /// Whether bin `b` lies in a boundary layer of a frame whose free surface is `surface`
    /// above the base. The layer is where a large sphere cannot be centred, within
    /// `d_large / 2` of the base or the surface; the volume of a sphere centred at its edge
    /// reaches `d_large` from the wall, so `c` (a volume fraction) is set by the geometry
    /// within `d_large`: a bin is in the layer when at least half of it lies within
    /// `d_large` of the base or of the surface (a bin that only grazes it is not).
    pub fn in_boundary_layer(&self, b: usize, surface: f64) -> bool {
        let w = self.height / self.bins as f64;
        let (lo, hi) = (b as f64 * w, (b + 1) as f64 * w);
        let delta = self.d_large;
        let base = (hi.min(delta) - lo).max(0.0);
        let top = (hi - lo.max(surface - delta)).max(0.0);
        base + top >= 0.5 * w * (1.0 - 1e-9)
    }

    /// Sets the `boundary` fraction of the flow rows from the frames' free surfaces
    /// (`surfaces[w]`: the frames of window `w`); the initial rows take the first window's.
    pub fn set_boundary(&self, rows: &mut [RowRec], surfaces: &[&[f64]]) {
        let nb = self.bins;
        for (w, frames) in surfaces.iter().enumerate() {
            for b in 0..nb {
                let Some(r) = rows.get_mut(nb + w * nb + b) else {
                    return;
                };
                r.boundary = if frames.is_empty() {
                    f64::NAN
                } else {
                    frames
                        .iter()
                        .filter(|&&s| self.in_boundary_layer(b, s))
                        .count() as f64
                        / frames.len() as f64
                };
            }
        }
        if rows.len() >= 2 * nb {
            for b in 0..nb {
                rows[b].boundary = rows[nb + b].boundary;
            }
        }
    }

    /// Coarse-grains one snapshot into this binning's profile only.
    pub fn profile_only(&self, snap: &Snapshot) -> Result<Profile, RecordError> {
        Ok(fields::profile(snap, &self.spec())?)
    }

    /// The profile specification on `[z0, z0 + H]`.
    pub fn spec(&self) -> ProfileSpec {
        let mut spec = ProfileSpec::new(Axis::Z, self.z0, self.z0 + self.height, self.bins);
        spec.flow_axis = Axis::X;
        spec.small_species = self.small.clone();
        spec.density = self.density.clone();
        spec
    }

    /// Coarse-grains one snapshot and computes its sample of the time series.
    pub fn sample(&self, snap: &Snapshot) -> Result<(Profile, Sample), RecordError> {
        let p = fields::profile(snap, &self.spec())?;
        let c = p.concentration();
        for (b, v) in c.iter().enumerate() {
            if !v.is_finite() {
                return Err(RecordError::EmptyBin {
                    bin: b,
                    y: p.centres[b] - self.z0,
                    t: snap.time,
                });
            }
        }
        let tracer: Vec<f64> = if self.tracer_small {
            c.clone()
        } else {
            c.iter().map(|v| 1.0 - v).collect()
        };
        let is = fields::measures::intensity_of_segregation(&tracer, self.tracer_mean)?;
        let rsd = fields::measures::relative_standard_deviation(&tracer, self.tracer_mean)?;
        let reference = fields::measures::MixingReference::binary(
            self.tracer_mean,
            self.spheres_per_bin.max(1.0),
        )?;
        let oml = fields::measures::one_minus_lacey(is * is, &reference);
        let g = p.shear_rate();
        let gf: Vec<f64> = g.iter().cloned().filter(|v| v.is_finite()).collect();
        let gamma_dot = gf.iter().sum::<f64>() / gf.len().max(1) as f64;
        let (mut mv, mut m) = (0.0, 0.0);
        for (b, v) in p.velocity.iter().enumerate() {
            if v[0].is_finite() {
                mv += p.mass[b] * v[0];
                m += p.mass[b];
            }
        }
        let in_range: f64 =
            p.flow_fraction().iter().sum::<f64>() * p.area * p.bin_width / self.solid_volume;
        let sample = Sample {
            t: snap.time,
            is,
            rsd,
            one_minus_lacey: oml,
            gamma_dot,
            u_mean: mv / m,
            u_surface: p.velocity[p.bins() - 1][0],
            volume_in_range: in_range,
            surface: self.surface(snap)?,
        };
        Ok((p, sample))
    }

    /// Bin centres above the base [m].
    pub fn y(&self) -> Vec<f64> {
        let h = self.height / self.bins as f64;
        (0..self.bins).map(|b| (b as f64 + 0.5) * h).collect()
    }

    /// Counting error of `c` in one bin of one snapshot.
    pub(super) fn counting_error(&self, c: f64) -> f64 {
        (c * (1.0 - c)).max(0.0).sqrt() / self.spheres_per_bin.max(1.0).sqrt()
    }
}
