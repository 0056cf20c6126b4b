//! Layer passes per rotation from a vorticity look-up table (section 3.4.4 of the source).
//!
//! Method of the source: (1) the velocity field, averaged over many revolutions at identical
//! drum configurations (phases of the rotation), is mapped onto a grid; (2) its vorticity
//! (curl, the component normal to the drum cross-section) is stored per phase as a look-up
//! table; (3) in each later snapshot the vorticity of the table of the same phase is
//! interpolated (bilinearly) at every particle; a particle whose `|omega|` exceeds a cut-off
//! is in a shearing (flowing) layer; (4) the entries into a layer (out -> in between two
//! consecutive snapshots) are counted per particle and divided by the number of rotations
//! spanned, `(t_last - t_first) / period`. The source uses a cut-off of 0.3 (1/s) and
//! revolutions 3 to 10.
//!
//! A particle already in a layer in the first snapshot is not counted as a pass there; the
//! snapshot interval must be short against the time spent in a layer, or passes are missed.

use super::error::{FieldsError, Result, out_of_range};
use super::field2d::{Field2d, Field2dSpec, field2d};
use super::snapshot::Snapshot;

/// Phase-resolved vorticity look-up table over one rotation.
#[derive(Debug, Clone, PartialEq)]
pub struct VorticityTable {
    /// Rotation period [s].
    pub period: f64,
    /// Phase-averaged fields; entry `k` is the phase `k / phases` of a rotation (phase 0 at
    /// `t mod period = 0`).
    pub fields: Vec<Field2d>,
    /// Vorticity of each phase field [1/s] (row-major like the field).
    pub vorticity: Vec<Vec<f64>>,
}

impl VorticityTable {
    /// A table from phase-averaged fields (equally spaced phases over one `period`).
    pub fn from_fields(period: f64, fields: Vec<Field2d>) -> Result<Self> {
        if !(period > 0.0 && period.is_finite()) {
            return Err(out_of_range("rotation period", period, "finite, > 0 s"));
        }
        if fields.is_empty() {
            return Err(FieldsError::NotEnoughData(
                "a vorticity table needs at least one phase".into(),
            ));
        }
        let vorticity = fields.iter().map(Field2d::vorticity).collect();
        Ok(VorticityTable {
            period,
            fields,
            vorticity,
        })
    }

    /// Builds the table from snapshots: each snapshot goes to the nearest of `phases` equally
    /// spaced phases, the fields of a phase are averaged ([`Field2d::mean`]). Every phase
    /// needs at least one snapshot.
    pub fn build(
        snapshots: &[Snapshot],
        spec: &Field2dSpec,
        period: f64,
        phases: usize,
    ) -> Result<Self> {
        if phases == 0 {
            return Err(out_of_range("phases", 0, ">= 1"));
        }
        if !(period > 0.0 && period.is_finite()) {
            return Err(out_of_range("rotation period", period, "finite, > 0 s"));
        }
        let mut groups: Vec<Vec<Field2d>> = vec![Vec::new(); phases];
        for s in snapshots {
            groups[phase_index(s.time, period, phases)].push(field2d(s, spec)?);
        }
        let mut fields = Vec::with_capacity(phases);
        for (k, g) in groups.iter().enumerate() {
            if g.is_empty() {
                return Err(FieldsError::NotEnoughData(format!(
                    "no snapshot at phase {k} of {phases}"
                )));
            }
            fields.push(Field2d::mean(g)?);
        }
        Self::from_fields(period, fields)
    }

    /// Phase index of time `t`.
    pub fn phase(&self, t: f64) -> usize {
        phase_index(t, self.period, self.fields.len())
    }

    /// Vorticity [1/s] interpolated at `(a, b)` (grid axes) at time `t`.
    pub fn vorticity_at(&self, t: f64, a: f64, b: f64) -> f64 {
        let k = self.phase(t);
        self.fields[k].interpolate(&self.vorticity[k], a, b)
    }
}

fn phase_index(t: f64, period: f64, phases: usize) -> usize {
    let x = (t / period).rem_euclid(1.0) * phases as f64;
    (x.round() as usize) % phases
}

/// Layer passes of every particle.
#[derive(Debug, Clone, PartialEq)]
pub struct LayerPasses {
    /// Particle ids (sorted).
    pub ids: Vec<u64>,
    /// Entries into a shearing layer per particle.
    pub passes: Vec<u32>,
    /// Rotations spanned by the snapshots, `(t_last - t_first) / period`.
    pub rotations: f64,
}

impl LayerPasses {
    /// Passes per rotation of every particle.
    pub fn per_rotation(&self) -> Vec<f64> {
        self.passes
            .iter()
            .map(|&p| p as f64 / self.rotations)
            .collect()
    }

    /// Probability distribution of passes per rotation over bins of width `width`
    /// (starting at 0): (bin centres, probabilities summing to 1).
    pub fn distribution(&self, width: f64) -> Result<(Vec<f64>, Vec<f64>)> {
        if width.is_nan() || width <= 0.0 {
            return Err(out_of_range("bin width", width, "> 0"));
        }
        let pr = self.per_rotation();
        let max = pr.iter().copied().fold(0.0, f64::max);
        let nb = (max / width).floor() as usize + 1;
        let mut counts = vec![0.0; nb];
        for x in &pr {
            counts[((x / width).floor() as usize).min(nb - 1)] += 1.0;
        }
        let n = pr.len().max(1) as f64;
        Ok((
            (0..nb).map(|k| (k as f64 + 0.5) * width).collect(),
            counts.iter().map(|c| c / n).collect(),
        ))
    }
}

/// Counts layer passes of the flowing particles over `snapshots` (time order) with the
/// look-up `table` and the vorticity cut-off `cutoff` [1/s].
pub fn count_layer_passes(
    snapshots: &[Snapshot],
    table: &VorticityTable,
    cutoff: f64,
) -> Result<LayerPasses> {
    if snapshots.len() < 2 {
        return Err(FieldsError::NotEnoughData(
            "layer passes need at least 2 snapshots".into(),
        ));
    }
    if !(cutoff >= 0.0 && cutoff.is_finite()) {
        return Err(out_of_range("vorticity cut-off", cutoff, "finite, >= 0"));
    }
    let [a, b] = table.fields[0].axes;
    let mut state: std::collections::BTreeMap<u64, (bool, u32)> = Default::default();
    let mut t_prev = f64::NEG_INFINITY;
    for (s_idx, s) in snapshots.iter().enumerate() {
        if s.time < t_prev {
            return Err(FieldsError::Inconsistent(format!(
                "snapshots not in time order (t = {} after {})",
                s.time, t_prev
            )));
        }
        t_prev = s.time;
        s.validate()?;
        for i in 0..s.len() {
            if s.is_wall[i] {
                continue;
            }
            let w = table.vorticity_at(s.time, s.coordinate(i, a), s.coordinate(i, b));
            let inside = w.abs() > cutoff;
            let e = state.entry(s.id[i]).or_insert((inside, 0));
            if s_idx > 0 && inside && !e.0 {
                e.1 += 1;
            }
            e.0 = inside;
        }
    }
    let rotations = (snapshots[snapshots.len() - 1].time - snapshots[0].time) / table.period;
    if rotations.is_nan() || rotations <= 0.0 {
        return Err(FieldsError::NotEnoughData(
            "the snapshots span no time".into(),
        ));
    }
    Ok(LayerPasses {
        ids: state.keys().copied().collect(),
        passes: state.values().map(|v| v.1).collect(),
        rotations,
    })
}
