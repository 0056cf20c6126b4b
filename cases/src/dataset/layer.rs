//! The flowing layer in the snapshots (steps 1, 2, 3 and 5 of the module docs): base and
//! height, the time windows, the free surface of one frame and the boundary-layer rule.

use super::*;

/// The flowing layer found in the snapshots.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LayerGeometry {
    /// Base height `y = 0` (box coordinate) [m].
    pub base: f64,
    /// Flowing-layer depth `H` [m].
    pub height: f64,
    /// Bulk solid fraction of the flowing particles (median of the dense slices).
    pub phi_bulk: f64,
}

/// Most half-diameter slices the layer search allocates.
const MAX_SLICES: f64 = 1.0e7;

/// Base and height of the flowing layer (steps 1 and 2 of the module docs).
pub fn layer_geometry(
    snaps: &[Snapshot],
    opts: &DatasetOptions,
) -> Result<LayerGeometry, DatasetError> {
    validate(opts, snaps)?;
    let k = opts.axis.index();
    let first = &snaps[0];
    let mut flow_z: Vec<f64> = (0..first.len())
        .filter(|&i| !first.is_wall[i])
        .map(|i| first.position[i][k])
        .collect();
    if flow_z.is_empty() {
        return Err(DatasetError::Data(
            "no flowing particle in the first snapshot".into(),
        ));
    }
    flow_z.sort_by(f64::total_cmp);
    let low = flow_z[flow_z.len() / 20];
    let base = match opts.base {
        Some(b) => b,
        None => {
            let tops: Vec<f64> = (0..first.len())
                .filter(|&i| first.is_wall[i] && first.position[i][k] < low)
                .map(|i| first.position[i][k] + first.radius[i])
                .collect();
            if tops.is_empty() {
                first.box_lo[k]
            } else {
                tops.iter().sum::<f64>() / tops.len() as f64
            }
        }
    };
    let r_small = small_radius(first, &opts.small_species)?;
    let top = first.box_hi[k];
    if top.is_nan() || top <= base {
        return Err(DatasetError::Data(format!(
            "the base at {base} m is not below the box top {top} m"
        )));
    }
    let slice = r_small; // half a small diameter
    let slices = ((top - base) / slice).ceil();
    // Bounded before the slices are allocated (a box height read from a file can be anything).
    if slices > MAX_SLICES {
        return Err(DatasetError::Data(format!(
            "the box top at {top} m is {slices:e} half small diameters above the base at {base} m \
             (allowed: at most {MAX_SLICES:e}); give the layer height (--height) or check the box"
        )));
    }
    let n = (slices as usize).max(1);
    let mut spec = ProfileSpec::new(opts.axis, base, base + n as f64 * slice, n);
    spec.flow_axis = opts.flow_axis;
    let mut phi = vec![0.0; n];
    for s in snaps {
        let p = profile(s, &spec)?;
        for (acc, f) in phi.iter_mut().zip(p.flow_fraction()) {
            *acc += f / snaps.len() as f64;
        }
    }
    let max = phi.iter().copied().fold(0.0, f64::max);
    let mut dense: Vec<f64> = phi.iter().copied().filter(|&f| f > 0.5 * max).collect();
    dense.sort_by(f64::total_cmp);
    let phi_bulk = dense[dense.len() / 2];
    let half = 0.5 * phi_bulk;
    let height = match opts.height {
        Some(h) => h,
        None => {
            let j = (0..n)
                .rev()
                .find(|&j| phi[j] >= half)
                .expect("the maximum is above half the bulk value");
            // Crossing between slice centres j and j + 1.
            let yj = (j as f64 + 0.5) * slice;
            if j + 1 < n {
                yj + slice * (phi[j] - half) / (phi[j] - phi[j + 1])
            } else {
                yj
            }
        }
    };
    if !(height > 0.0 && height.is_finite()) {
        return Err(bad("height", height, "finite, > 0 m"));
    }
    Ok(LayerGeometry {
        base,
        height,
        phi_bulk,
    })
}

pub(super) fn small_radius(s: &Snapshot, small: &[u32]) -> Result<f64, DatasetError> {
    let r: Vec<f64> = (0..s.len())
        .filter(|&i| !s.is_wall[i] && small.contains(&s.species[i]))
        .map(|i| s.radius[i])
        .collect();
    if r.is_empty() {
        return Err(DatasetError::Data(format!(
            "no flowing particle of the small species {small:?} in the first snapshot (t = {})",
            s.time
        )));
    }
    Ok(r.iter().sum::<f64>() / r.len() as f64)
}

/// Groups snapshot times into windows (step 3 of the module docs).
pub fn windows(times: &[f64], window: Option<f64>) -> Vec<std::ops::Range<usize>> {
    let Some(w) = window else {
        return (0..times.len()).map(|i| i..i + 1).collect();
    };
    let mut out = Vec::new();
    let mut start = 0;
    for i in 1..times.len() {
        if times[i] - times[start] > w * (1.0 + 1e-12) {
            out.push(start..i);
            start = i;
        }
    }
    if !times.is_empty() {
        out.push(start..times.len());
    }
    out
}

/// The free surface of one snapshot, height above `base` [m]: the flowing solid fraction in
/// slices of a quarter small diameter from the base to `2 H + 2 d_large` above it; bulk value
/// the median of the slices above half the maximum; the surface where the profile last falls
/// to half the bulk value (linear between slice centres). `H` itself where nothing flows.
/// The chute recorder's definition (`chute::record::Binning::surface`) along any axis.
pub fn frame_surface(
    snap: &Snapshot,
    opts: &DatasetOptions,
    geometry: &LayerGeometry,
    d_small: f64,
    d_large: f64,
) -> Result<f64, DatasetError> {
    let search = dem::fields::SurfaceSearch {
        axis: opts.axis,
        flow_axis: opts.flow_axis,
        base: geometry.base,
        height: geometry.height,
        d_small,
        d_large,
    };
    Ok(search.surface(snap)?)
}

/// Whether bin `b` of `bins` equal bins tiling `[0, height]` lies in a boundary layer of a
/// frame whose free surface is `surface` above the base: at least half of it within
/// `d_large` of the base or of the surface (the chute recorder's
/// `chute::record::Binning::in_boundary_layer`).
pub fn in_boundary_layer(b: usize, bins: usize, height: f64, d_large: f64, surface: f64) -> bool {
    let w = height / bins as f64;
    let (lo, hi) = (b as f64 * w, (b + 1) as f64 * w);
    let base = (hi.min(d_large) - lo).max(0.0);
    let top = (hi - lo.max(surface - d_large)).max(0.0);
    base + top >= 0.5 * w * (1.0 - 1e-9)
}
