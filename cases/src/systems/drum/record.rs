//! What the drum keeps of every sample, by stage of the run (revolutions from t = 0):
//!
//! - always: IS, Lacey and RSD on the grid of square cells (section 3.3: `C_i` the number
//!   fraction of species 0 in cell `i`, `<C>` the mean of the counted cells, cells with at
//!   least `min_particles` particles), [`MixSample`];
//! - from `settle_revolutions` for `table_revolutions`: the velocity field on the grid
//!   ([`dem::fields::field2d`]), summed per phase of the revolution ([`PhaseSums`]);
//! - then: the phase-averaged fields become the vorticity look-up table
//!   ([`dem::fields::layer_pass::VorticityTable`]) and the layer passes of every particle are
//!   counted between consecutive samples to the end ([`dem::fields::layer_pass::count_layer_passes`]),
//!   with the interval between consecutive entries of each particle (in rotations) binned:
//!   the per-particle ratio rotations / passes of the source is quantised over a short
//!   count (over 1.5 rotations it takes only the values 0.75, 0.5, 0.375, ...), the
//!   intervals are not.
//!
//! The vorticity of the table is the curl of the velocity relative to the drum, the lab
//! curl less `2 omega` (a bed in solid-body rotation has a lab curl of `2 omega`, which is
//! above the source's cut-off of 0.3 1/s at 6 RPM and would put the whole bed "in the
//! layer"). Cells without particles next to filled ones take the mean vorticity of their
//! filled neighbours, so that particles at the free surface are not lost to the bilinear
//! interpolation's `NaN`. After a resume the first sample starts a new pair (the previous
//! snapshot is not checkpointed): at most one entry per particle is missed.

use super::case::DrumCase;
use crate::framework::checkpoint::{nan_null, nan_null_vec};
use dem::fields::layer_pass::{VorticityTable, count_layer_passes};
use dem::fields::measures::{MixingReference, intensity_of_segregation, lacey};
use dem::fields::{Axis, Field2d, Field2dSpec, Kernel, Snapshot, field2d};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// IS, Lacey and RSD of one sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MixSample {
    /// Time (s).
    pub t: f64,
    /// Intensity of segregation, eq. 2.18.
    #[serde(with = "nan_null")]
    pub is: f64,
    /// Lacey index, eq. 2.19 (NaN for one species).
    #[serde(with = "nan_null")]
    pub lacey: f64,
    /// Relative standard deviation, eq. 2.21.
    #[serde(with = "nan_null")]
    pub rsd: f64,
    /// Cells counted.
    pub cells: usize,
    /// Particles in the layer (fraction of all), once the table is built; else NaN.
    #[serde(with = "nan_null")]
    pub in_layer: f64,
}

/// Sums of the velocity field over the samples of one phase.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct PhaseSums {
    /// Samples added.
    pub count: u64,
    /// Flowing mass weight per cell.
    pub mass: Vec<f64>,
    /// Mass times velocity (x, y) per cell.
    pub momentum: Vec<[f64; 2]>,
    /// Solid fraction of the flowing particles per cell.
    pub flow_fraction: Vec<f64>,
}

/// The record of one realisation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DrumRecorder {
    /// Mixing measures, one per sample.
    pub series: Vec<MixSample>,
    /// Velocity sums per phase.
    pub phases: Vec<PhaseSums>,
    /// Free-particle ids (stable order).
    pub ids: Vec<u64>,
    /// Their species.
    pub species: Vec<u32>,
    /// Layer entries counted per particle.
    pub passes: Vec<u32>,
    /// Time spanned by the counted pairs of samples (s).
    pub counted_time: f64,
    /// Time of each particle's last entry into a layer (s; NaN before the first).
    #[serde(with = "nan_null_vec")]
    pub last_entry: Vec<f64>,
    /// Histogram of the intervals between consecutive entries of a particle, in rotations,
    /// bins of `analysis.bin_width` from 0 (the last bin holds everything beyond).
    pub intervals: Vec<u64>,
    /// VTK frames written: (time, file name) of the species series.
    pub vtk: Vec<(f64, String)>,
    /// The same frames with the in-layer flag.
    pub vtk_layer: Vec<(f64, String)>,
    /// Free particles and wall particles.
    pub counts: (usize, usize),
    /// Engine steps at the end.
    pub steps: u64,
    /// The look-up table, rebuilt from `phases` (not checkpointed).
    #[serde(skip)]
    pub table: Option<VorticityTable>,
    /// The previous sample's free particles (not checkpointed).
    #[serde(skip)]
    pub prev: Option<Snapshot>,
}

/// Bins of the entry-interval histogram.
pub const INTERVAL_BINS: usize = 200;

/// The velocity grid of the case.
pub fn grid(case: &DrumCase) -> Field2dSpec {
    let r = case.radius;
    Field2dSpec {
        axes: [Axis::X, Axis::Y],
        range: [[-r, r], [-r, r]],
        cells: [case.grid_cells; 2],
        kernel: Kernel::Exact,
        small_species: vec![0],
        walls_in_solid_fraction: false,
    }
}

fn phase_of(t: f64, period: f64, phases: usize) -> usize {
    let x = (t / period).rem_euclid(1.0) * phases as f64;
    (x.round() as usize) % phases
}

/// The free particles of a snapshot.
pub fn free(s: &Snapshot) -> Snapshot {
    s.filtered(|i| !s.is_wall[i])
}

/// Mixing measures of one snapshot of free particles on the case's cells.
pub fn mixing(case: &DrumCase, s: &Snapshot) -> MixSample {
    let h = case.cell_size;
    let n = (2.0 * case.radius / h).ceil() as usize;
    let mut tot = vec![0usize; n * n];
    let mut tracer = vec![0usize; n * n];
    for i in 0..s.len() {
        let [x, y, _] = s.position[i];
        let a = (((x + case.radius) / h).floor().max(0.0) as usize).min(n - 1);
        let b = (((y + case.radius) / h).floor().max(0.0) as usize).min(n - 1);
        tot[a * n + b] += 1;
        if s.species[i] == 0 {
            tracer[a * n + b] += 1;
        }
    }
    let mut c = Vec::new();
    let mut np = 0usize;
    for (t, k) in tot.iter().zip(&tracer) {
        if *t >= case.min_particles {
            c.push(*k as f64 / *t as f64);
            np += t;
        }
    }
    let nan = MixSample {
        t: s.time,
        is: f64::NAN,
        lacey: f64::NAN,
        rsd: f64::NAN,
        cells: c.len(),
        in_layer: f64::NAN,
    };
    if c.len() < 2 {
        return nan;
    }
    let mean = c.iter().sum::<f64>() / c.len() as f64;
    let is = intensity_of_segregation(&c, mean).unwrap_or(f64::NAN);
    // Lacey's variance is about the bed's tracer fraction p (eq. 2.19), not the mean of the
    // counted cells (which IS of section 3.3 uses; with the cells' mean a segregated bed of
    // unequal sizes can give sigma^2 > p (1 - p) and a negative index).
    let p = s.species.iter().filter(|&&k| k == 0).count() as f64 / s.len().max(1) as f64;
    let la = match (
        MixingReference::binary(p, np as f64 / c.len() as f64),
        intensity_of_segregation(&c, p),
    ) {
        (Ok(r), Ok(sd)) => lacey(sd * sd, &r),
        _ => f64::NAN,
    };
    MixSample {
        t: s.time,
        is,
        lacey: la,
        rsd: if mean > 0.0 { is / mean } else { f64::NAN },
        cells: c.len(),
        in_layer: f64::NAN,
    }
}

impl DrumRecorder {
    /// An empty record for a built system.
    pub fn new(case: &DrumCase, sys: &dem::System) -> Self {
        let s = free(&sys.snapshot());
        let n = s.len();
        let cells = case.grid_cells * case.grid_cells;
        DrumRecorder {
            series: Vec::new(),
            phases: vec![
                PhaseSums {
                    count: 0,
                    mass: vec![0.0; cells],
                    momentum: vec![[0.0; 2]; cells],
                    flow_fraction: vec![0.0; cells],
                };
                case.phases
            ],
            ids: s.id.clone(),
            species: s.species.clone(),
            passes: vec![0; n],
            counted_time: 0.0,
            last_entry: vec![f64::NAN; n],
            intervals: vec![0; INTERVAL_BINS],
            vtk: Vec::new(),
            vtk_layer: Vec::new(),
            counts: (n, sys.particles().len() - n),
            steps: 0,
            table: None,
            prev: None,
        }
    }

    /// Whether the table's revolutions are over at time `t`.
    fn table_done(case: &DrumCase, t: f64) -> bool {
        t >= (case.settle_revolutions + case.table_revolutions) * case.period()
            - 1e-9 * case.period()
    }

    /// Restores the table (after build or resume).
    pub fn begin(&mut self, case: &DrumCase, sys: &dem::System) {
        self.prev = None;
        self.table = if Self::table_done(case, sys.time()) {
            phase_fields(case, &self.phases, &free(&sys.snapshot()))
                .ok()
                .map(|f| relative_table(case, f))
        } else {
            None
        };
    }

    /// Records one sample.
    pub fn sample(
        &mut self,
        case: &DrumCase,
        sys: &dem::System,
        dir: &Path,
        index: u64,
    ) -> Result<(), super::DrumError> {
        let all = sys.snapshot();
        let s = free(&all);
        let mut m = mixing(case, &s);
        let t = s.time;
        let period = case.period();
        let rev = t / period;
        if self.table.is_none() {
            if rev >= case.settle_revolutions - 1e-9 && !Self::table_done(case, t) {
                let f = field2d(&s, &grid(case))?;
                let k = phase_of(t, period, case.phases);
                let p = &mut self.phases[k];
                p.count += 1;
                for c in 0..f.mass.len() {
                    if f.mass[c] > 0.0 {
                        p.mass[c] += f.mass[c];
                        p.momentum[c][0] += f.mass[c] * f.velocity[c][0];
                        p.momentum[c][1] += f.mass[c] * f.velocity[c][1];
                    }
                    p.flow_fraction[c] += f.flow_fraction[c];
                }
            } else if Self::table_done(case, t) {
                self.table = Some(relative_table(case, phase_fields(case, &self.phases, &s)?));
            }
        }
        let mut flags = None;
        if let Some(table) = &self.table {
            let inside: Vec<bool> = (0..s.len())
                .map(|i| {
                    table
                        .vorticity_at(t, s.position[i][0], s.position[i][1])
                        .abs()
                        > case.cutoff
                })
                .collect();
            m.in_layer = inside.iter().filter(|&&b| b).count() as f64 / s.len().max(1) as f64;
            if let Some(prev) = &self.prev {
                let lp = count_layer_passes(&[prev.clone(), s.clone()], table, case.cutoff)?;
                if lp.ids != self.ids {
                    return Err(super::DrumError::Inconsistent(
                        "the free particles changed during the run".into(),
                    ));
                }
                for (i, (a, b)) in self.passes.iter_mut().zip(&lp.passes).enumerate() {
                    *a += b;
                    if *b > 0 {
                        let last = self.last_entry[i];
                        if last.is_finite() {
                            let k = (((t - last) / period) / case.bin_width).floor() as usize;
                            self.intervals[k.min(INTERVAL_BINS - 1)] += 1;
                        }
                        self.last_entry[i] = t;
                    }
                }
                self.counted_time += t - prev.time;
            }
            self.prev = Some(s.clone());
            flags = Some(inside);
        }
        self.series.push(m);
        if case.vtk_every > 0 && index.is_multiple_of(case.vtk_every as u64) {
            self.write_vtk(&all, flags.as_deref(), dir)?;
        }
        Ok(())
    }

    fn write_vtk(
        &mut self,
        all: &Snapshot,
        inside: Option<&[bool]>,
        dir: &Path,
    ) -> Result<(), super::DrumError> {
        let vdir = dir.join("vtk");
        let k = self.vtk.len();
        dem::io::vtk::write_frame(
            &vdir,
            "drum",
            &mut self.vtk,
            all,
            dem::io::vtk::VtkEncoding::Binary,
        )?;
        if let Some(inside) = inside {
            // The in-layer series: the `species` array holds 0 (bed), 1 (in a layer), 2 (wall).
            let mut s = all.clone();
            let mut j = 0;
            for i in 0..s.len() {
                if s.is_wall[i] {
                    s.species[i] = 2;
                } else {
                    s.species[i] = u32::from(inside[j]);
                    j += 1;
                }
            }
            let name = format!("layer_{k:06}.vtp");
            dem::io::vtk::write_vtp_with(&vdir.join(&name), &s, dem::io::vtk::VtkEncoding::Binary)?;
            self.vtk_layer.push((all.time, name));
        }
        for (base, list) in [("drum", &self.vtk), ("layer", &self.vtk_layer)] {
            if !list.is_empty() {
                let p = vdir.join(format!("{base}.pvd"));
                crate::fsutil::write_atomic(&p, dem::io::vtk::pvd_string(list).as_bytes())
                    .map_err(|source| super::DrumError::Write { path: p, source })?;
            }
        }
        Ok(())
    }
}

/// The phase-averaged fields from the sums, on the grid of `template` (any snapshot of the
/// case): mass-weighted velocities and plain means of the flowing solid fraction, as
/// [`Field2d::mean`] forms them; the other fractions are the template's.
pub fn phase_fields(
    case: &DrumCase,
    sums: &[PhaseSums],
    template: &Snapshot,
) -> Result<Vec<Field2d>, super::DrumError> {
    let base = field2d(template, &grid(case))?;
    sums.iter()
        .enumerate()
        .map(|(k, p)| {
            if p.count == 0 {
                return Err(super::DrumError::Inconsistent(format!(
                    "no sample at phase {k} of {} in the table's revolutions (raise \
                     analysis.table_revolutions or run.samples_per_revolution)",
                    sums.len()
                )));
            }
            let cnt = p.count as f64;
            let mut f = base.clone();
            f.time = k as f64 / sums.len() as f64 * case.period();
            f.mass = p.mass.iter().map(|m| m / cnt).collect();
            f.velocity = p
                .mass
                .iter()
                .zip(&p.momentum)
                .map(|(m, q)| {
                    if *m > 0.0 {
                        [q[0] / m, q[1] / m, 0.0]
                    } else {
                        [f64::NAN; 3]
                    }
                })
                .collect();
            f.flow_fraction = p.flow_fraction.iter().map(|v| v / cnt).collect();
            f.solid_fraction = f.flow_fraction.clone();
            Ok(f)
        })
        .collect()
}

/// The look-up table of the phase fields, vorticity relative to the drum (lab curl less
/// `2 omega`), empty cells next to filled ones given the mean of their filled neighbours.
pub fn relative_table(case: &DrumCase, fields: Vec<Field2d>) -> VorticityTable {
    let mut t = VorticityTable::from_fields(case.period(), fields)
        .expect("a table of at least one phase and a positive period");
    let n = case.grid_cells;
    for w in &mut t.vorticity {
        for v in w.iter_mut() {
            *v -= 2.0 * case.omega;
        }
        let src = w.clone();
        for i in 0..n {
            for j in 0..n {
                if !src[i * n + j].is_nan() {
                    continue;
                }
                let mut s = 0.0;
                let mut c = 0.0;
                for (di, dj) in [
                    (-1i64, 0i64),
                    (1, 0),
                    (0, -1),
                    (0, 1),
                    (-1, -1),
                    (-1, 1),
                    (1, -1),
                    (1, 1),
                ] {
                    let (a, b) = (i as i64 + di, j as i64 + dj);
                    if a >= 0 && b >= 0 && (a as usize) < n && (b as usize) < n {
                        let v = src[a as usize * n + b as usize];
                        if !v.is_nan() {
                            s += v;
                            c += 1.0;
                        }
                    }
                }
                if c > 0.0 {
                    w[i * n + j] = s / c;
                }
            }
        }
    }
    t
}
