//! Per-bin means of a per-particle vector (forces from a dump, ...), on the bins and with
//! the kernel of a [`ProfileSpec`].

use super::error::{FieldsError, Result};
use super::profile::{Binner, ProfileSpec, range_is_periodic};
use super::snapshot::Snapshot;

/// The mean of `values` (one vector per particle of `snap`) in every bin of `spec`, over the
/// particles with `keep(i)` true: each particle weighs with the fraction of its volume the
/// kernel puts in the bin, so a particle wholly inside a bin counts once and one across a
/// bin edge is shared. Bins no kept particle reaches hold NaN. Wall particles are kept or
/// not as `keep` says.
///
/// Errors: an invalid spec or snapshot, or `values` of another length than the snapshot.
pub fn bin_mean_vectors(
    snap: &Snapshot,
    spec: &ProfileSpec,
    values: &[[f64; 3]],
    keep: impl Fn(usize) -> bool,
) -> Result<Vec<[f64; 3]>> {
    spec.validate()?;
    snap.validate()?;
    if values.len() != snap.len() {
        return Err(FieldsError::LengthMismatch {
            field: "values",
            expected: snap.len(),
            found: values.len(),
        });
    }
    let n = spec.bins;
    let binner = Binner {
        lo: spec.lo,
        h: spec.bin_width(),
        n,
        periodic: range_is_periodic(snap, spec.axis, spec.lo, spec.hi),
        len: snap.box_length(spec.axis),
        kernel: spec.kernel,
    };
    let k = spec.axis.index();
    let mut weight = vec![0.0; n];
    let mut sum = vec![[0.0; 3]; n];
    for i in (0..snap.len()).filter(|&i| keep(i)) {
        let vol = snap.volume(i);
        let v = values[i];
        binner.for_each(snap.position[i][k], snap.radius[i], vol, |b, share| {
            let w = share / vol;
            weight[b] += w;
            for c in 0..3 {
                sum[b][c] += w * v[c];
            }
        });
    }
    Ok((0..n)
        .map(|b| {
            if weight[b] > 0.0 {
                [
                    sum[b][0] / weight[b],
                    sum[b][1] / weight[b],
                    sum[b][2] / weight[b],
                ]
            } else {
                [f64::NAN; 3]
            }
        })
        .collect())
}
