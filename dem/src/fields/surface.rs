//! The free surface of a flowing layer in one snapshot, the rule that the chute recorder and
//! the conversion of dumps into datasets share (so their boundary layers are the same).

use super::error::Result;
use super::geometry::Axis;
use super::profile::{ProfileSpec, profile};
use super::snapshot::Snapshot;

/// Where to look for the free surface: the flowing solid fraction in slices of a quarter
/// small diameter along `axis` from `base` to `2 height + 2 d_large` above it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceSearch {
    /// Depth axis.
    pub axis: Axis,
    /// Flow axis (it sets which velocity component the profile calls the flow).
    pub flow_axis: Axis,
    /// Base of the layer along `axis` [m].
    pub base: f64,
    /// Mean depth of the layer [m] (also the answer for a snapshot with no flowing spheres).
    pub height: f64,
    /// Small diameter [m] (the slices are a quarter of it).
    pub d_small: f64,
    /// Large diameter [m].
    pub d_large: f64,
}

impl SurfaceSearch {
    /// The free surface above the base [m]: the bulk value is the median of the slices above
    /// half the maximum flowing solid fraction; the surface is where the profile last falls
    /// to half the bulk value (linear between slice centres).
    pub fn surface(&self, snap: &Snapshot) -> Result<f64> {
        let slice = 0.25 * self.d_small.max(1e-12);
        let top = 2.0 * self.height + 2.0 * self.d_large;
        let n = ((top / slice).ceil() as usize).clamp(2, 20_000);
        let mut spec = ProfileSpec::new(self.axis, self.base, self.base + n as f64 * slice, n);
        spec.flow_axis = self.flow_axis;
        let p = profile(snap, &spec)?;
        let phi = p.flow_fraction();
        let max = phi.iter().copied().fold(0.0, f64::max);
        let mut dense: Vec<f64> = phi.iter().copied().filter(|&f| f > 0.5 * max).collect();
        if dense.is_empty() {
            return Ok(self.height);
        }
        dense.sort_by(f64::total_cmp);
        let half = 0.5 * dense[dense.len() / 2];
        let j = (0..n).rev().find(|&j| phi[j] >= half).unwrap_or(0);
        let yj = (j as f64 + 0.5) * slice;
        Ok(if j + 1 < n && phi[j] > phi[j + 1] {
            yj + slice * (phi[j] - half) / (phi[j] - phi[j + 1])
        } else {
            yj
        })
    }
}
