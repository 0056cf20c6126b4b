//! What one realisation records at each sample: the gate opening, the spheres that settled
//! in the bins (counted per bin and species, their landing x kept, then removed from the
//! engine), the velocity profile across the flowing layer in the mid-chute slice, and the
//! centroids of the largest and smallest species on the chute (X_c of Fig. 41).

use super::build::Geometry;
use super::case::FiniteChuteCase;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Width of the normal bins of the mid-chute velocity profile [m].
pub const PROFILE_BIN: f64 = 0.002;
/// Height above the chute of the profile and of "on the chute" [m].
pub const LAYER_MAX: f64 = 0.1;

/// The mid-chute slice at one sample: per normal bin, spheres and the sum of their
/// along-slope velocities.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SliceSample {
    /// Time [s].
    pub t: f64,
    /// Spheres per normal bin.
    pub n: Vec<u32>,
    /// Sum of the along-slope velocities per normal bin [m/s].
    pub u: Vec<f64>,
}

/// The recorder of one realisation (checkpointed as JSON).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Recorder {
    /// Ids and counts of the build.
    pub geo: Geometry,
    /// When the gate was removed [s] (`None`: still closed).
    pub t_open: Option<f64>,
    /// Settled spheres per bin (bin 1 of the source, the wall side, first) and species.
    pub counts: Vec<Vec<u64>>,
    /// Settled on the floor outside the tray, per species.
    pub off_tray: Vec<u64>,
    /// Landing x of every counted sphere, per species [m].
    pub landed_x: Vec<Vec<f64>>,
    /// Mid-chute slice samples (only those with spheres in the slice).
    pub slices: Vec<SliceSample>,
    /// `(t, X_c big, X_c small, L_plug)` on the chute, while both species are on it [s, m].
    pub centroids: Vec<[f64; 4]>,
    /// First and last sample time with a sphere on the chute [s].
    pub on_chute: Option<[f64; 2]>,
    /// Spheres left at the end, per species: in the hopper, on the chute, elsewhere.
    pub left: Vec<[u64; 3]>,
    /// Time of the last sample [s].
    pub last_t: Option<f64>,
    /// VTK frames written `(t, file)`.
    pub vtk: Vec<(f64, String)>,
    /// Engine steps at the end.
    pub steps: u64,
}

impl Recorder {
    /// An empty recorder for a built system.
    pub fn new(case: &FiniteChuteCase, geo: Geometry) -> Self {
        let ns = case.species.len();
        Recorder {
            geo,
            t_open: None,
            counts: vec![vec![0; ns]; case.bins],
            off_tray: vec![0; ns],
            landed_x: vec![Vec::new(); ns],
            slices: Vec::new(),
            centroids: Vec::new(),
            on_chute: None,
            left: vec![[0; 3]; ns],
            last_t: None,
            vtk: Vec::new(),
            steps: 0,
        }
    }

    /// Spheres counted so far (bins and off the tray).
    pub fn counted(&self) -> u64 {
        self.counts.iter().flatten().sum::<u64>() + self.off_tray.iter().sum::<u64>()
    }

    /// Writes a VTK frame of the system.
    pub fn write_vtk(
        &mut self,
        sys: &dem::System,
        dir: &Path,
    ) -> Result<(), dem::io::vtk::VtkError> {
        dem::io::vtk::write_frame(
            &dir.join("vtk"),
            "particles",
            &mut self.vtk,
            &sys.snapshot(),
            dem::io::vtk::VtkEncoding::Ascii,
        )
        .map(|_| ())
    }

    /// One sample: opens the gate when due, counts and removes the settled spheres, records
    /// the slice and the centroids. Returns whether the realisation is over (gate open, no
    /// flowing sphere left).
    pub fn sample(
        &mut self,
        case: &FiniteChuteCase,
        sys: &mut dem::System,
    ) -> Result<bool, dem::DemError> {
        let t = sys.time();
        self.last_t = Some(t);
        if self.t_open.is_none() && t + 1e-12 >= case.gate_open {
            sys.remove_particles(&self.geo.gate)?;
            self.t_open = Some(t);
        }
        let th = case.angle();
        let (c, s) = (th.cos(), th.sin());
        // settled: slow and below the chute exit (validated to lie above the bin rim): a
        // sphere at rest on a divider or on a heap above the rim counts by its x too
        let rim = case.exit().1 - case.d_max();
        let wb = case.tray_width / case.bins as f64;
        let nbins = (LAYER_MAX / PROFILE_BIN).round() as usize;
        let mut slice = SliceSample {
            t,
            n: vec![0; nbins],
            u: vec![0.0; nbins],
        };
        let (big, small) = case.large_small();
        // (mass, mass * s) of big and small on the chute; extent of the plug
        let mut cen = [[0.0f64; 2]; 2];
        let (mut s_lo, mut s_hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let mut settled = Vec::new();
        let mut free = 0usize;
        let p = sys.particles();
        for k in 0..p.len() {
            if p.is_wall(k) {
                continue;
            }
            free += 1;
            let (x, z) = (p.position[k][0], p.position[k][2]);
            let v = p.velocity[k];
            let sp = p.species[k] as usize;
            // the speed in the x-z plane: across a periodic width a sphere on the floor can
            // roll on for ever (no rolling resistance), in the same bin
            if z < rim && v[0].hypot(v[2]) < case.settle_speed {
                settled.push((p.id[k], sp, x));
                continue;
            }
            let along = x * c - z * s;
            let normal = x * s + z * c;
            if (0.0..=case.length).contains(&along) && (0.0..LAYER_MAX).contains(&normal) {
                let m = p.mass[k];
                s_lo = s_lo.min(along);
                s_hi = s_hi.max(along);
                for (slot, want) in [(0, big), (1, small)] {
                    if sp == want {
                        cen[slot][0] += m;
                        cen[slot][1] += m * along;
                    }
                }
                if (along - 0.5 * case.length).abs() < 0.5 * case.slice_width {
                    let b = ((normal / PROFILE_BIN) as usize).min(nbins - 1);
                    slice.n[b] += 1;
                    slice.u[b] += v[0] * c - v[2] * s;
                }
            }
        }
        if s_hi >= s_lo && self.t_open.is_some() {
            let oc = self.on_chute.get_or_insert([t, t]);
            oc[1] = t;
            if cen[0][0] > 0.0 && cen[1][0] > 0.0 {
                self.centroids
                    .push([t, cen[0][1] / cen[0][0], cen[1][1] / cen[1][0], s_hi - s_lo]);
            }
        }
        if slice.n.iter().any(|&n| n > 0) && self.t_open.is_some() {
            self.slices.push(slice);
        }
        let mut ids = Vec::with_capacity(settled.len());
        for (id, sp, x) in settled {
            let u = (x - case.tray_start) / wb;
            if u >= 0.0 && u < case.bins as f64 {
                // the source numbers bins from the wall side (far from the chute)
                let b = case.bins - 1 - (u as usize).min(case.bins - 1);
                self.counts[b][sp] += 1;
                self.landed_x[sp].push(x);
            } else {
                self.off_tray[sp] += 1;
            }
            ids.push(id);
        }
        let done = self.t_open.is_some() && free == ids.len();
        if !ids.is_empty() {
            // the wall spheres stay, so the system never becomes empty
            sys.remove_particles(&ids)?;
        }
        Ok(done)
    }

    /// The spheres left in the system at the end, by place (hopper, chute, elsewhere).
    pub fn finish(&mut self, case: &FiniteChuteCase, sys: &dem::System) {
        self.steps = sys.step_count();
        let th = case.angle();
        let p = sys.particles();
        self.left = vec![[0; 3]; case.species.len()];
        for k in 0..p.len() {
            if p.is_wall(k) {
                continue;
            }
            let (x, z) = (p.position[k][0], p.position[k][2]);
            let along = x * th.cos() - z * th.sin();
            let normal = x * th.sin() + z * th.cos();
            let in_hopper = x >= case.hopper_offset
                && x <= case.hopper_offset + case.hopper_width
                && z >= case.hopper_bottom.min(case.gate_height) - case.d_max();
            let slot = if in_hopper {
                0
            } else if (0.0..=case.length).contains(&along) && (0.0..LAYER_MAX).contains(&normal) {
                1
            } else {
                2
            };
            self.left[p.species[k] as usize][slot] += 1;
        }
    }
}
