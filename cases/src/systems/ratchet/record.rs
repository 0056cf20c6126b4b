//! What a ratchet realisation records: at every sample (a whole number of vibration
//! periods apart, so always at the same phase of the base), the mean displacement along the
//! device of each species from its start, unwrapped across the periodic boundary
//! ([`dem::System::unwrapped_position`]), and its mean height; every
//! `output.distribution_interval` the number of spheres of each species in bins along the
//! device; VTK frames every `output.vtk_interval`.
//!
//! Files of a realisation (in its folder, rewritten at each checkpoint and at its end):
//!
//! ```text
//! displacement.csv    t_s, then per species: mean displacement [m], the same over L, mean height [m]
//! distribution.csv    t_s, bin, x_lo_m, x_hi_m, then the count of each species in the bin
//! vtk/particles_*.vtp frames for ParaView (free and wall spheres), vtk/particles.pvd
//! ```

use super::case::{Bounds, RatchetCase};
use crate::fsutil::write_atomic;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;

/// One sample.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// Simulated time [s].
    pub t: f64,
    /// Mean displacement along the device of each species since `t = 0` [m].
    pub dx: Vec<f64>,
    /// Mean height of each species [m].
    pub z: Vec<f64>,
}

/// One spatial distribution along the device.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Distribution {
    /// Simulated time [s].
    pub t: f64,
    /// `counts[species][bin]`.
    pub counts: Vec<Vec<u32>>,
}

/// The record of one realisation (checkpointed as JSON).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RatchetRecorder {
    /// Unwrapped `x` at `t = 0` of each free sphere, by stable id [m].
    pub x0: Vec<f64>,
    /// Species of each free sphere, by stable id.
    pub species: Vec<u32>,
    /// Spheres of each species.
    pub counts: Vec<usize>,
    /// The samples, the first at `t = 0`.
    pub samples: Vec<Sample>,
    /// The spatial distributions, the first at `t = 0`.
    pub distributions: Vec<Distribution>,
    /// VTK frames written: (time, file name).
    pub vtk: Vec<(f64, String)>,
    /// Wall spheres of the base.
    pub wall_spheres: usize,
    /// Time step [s].
    pub dt: f64,
    /// Engine steps at the end.
    pub steps: u64,
}

impl RatchetRecorder {
    /// The recorder of a system just built, with its sample at `t = 0`.
    pub fn new(case: &RatchetCase, sys: &dem::System, wall_spheres: usize) -> Self {
        let p = sys.particles();
        let n = case.particle_count();
        let mut x0 = vec![0.0; n];
        let mut species = vec![0u32; n];
        for k in 0..p.len() {
            if !p.is_wall(k) {
                let id = p.id[k] as usize;
                x0[id] = sys.unwrapped_position(k).x;
                species[id] = p.species[k];
            }
        }
        let mut counts = vec![0usize; case.species.len()];
        for &s in &species {
            counts[s as usize] += 1;
        }
        let mut rec = RatchetRecorder {
            x0,
            species,
            counts,
            samples: Vec::new(),
            distributions: Vec::new(),
            vtk: Vec::new(),
            wall_spheres,
            dt: sys.dt(),
            steps: 0,
        };
        rec.samples.push(rec.measure(case, sys));
        if case.distribution_every > 0 {
            rec.distributions.push(rec.distribution(case, sys));
        }
        rec
    }

    /// The sample of the system's state now.
    pub fn measure(&self, case: &RatchetCase, sys: &dem::System) -> Sample {
        let p = sys.particles();
        let ns = case.species.len();
        let (mut dx, mut z) = (vec![0.0; ns], vec![0.0; ns]);
        // sums in stable-id order, whatever the engine's internal order
        let mut by_id = vec![[0.0; 2]; self.x0.len()];
        for k in 0..p.len() {
            if !p.is_wall(k) {
                let u = sys.unwrapped_position(k);
                by_id[p.id[k] as usize] = [u.x, u.z];
            }
        }
        for (id, v) in by_id.iter().enumerate() {
            let s = self.species[id] as usize;
            dx[s] += v[0] - self.x0[id];
            z[s] += v[1];
        }
        for s in 0..ns {
            dx[s] /= self.counts[s] as f64;
            z[s] /= self.counts[s] as f64;
        }
        Sample {
            t: sys.time(),
            dx,
            z,
        }
    }

    /// The spatial distribution now.
    pub fn distribution(&self, case: &RatchetCase, sys: &dem::System) -> Distribution {
        let p = sys.particles();
        let mut counts = vec![vec![0u32; case.bins]; case.species.len()];
        let width = case.length / case.bins as f64;
        for k in 0..p.len() {
            if !p.is_wall(k) {
                let x = match case.ends {
                    Bounds::Periodic => p.position[k].x.rem_euclid(case.length),
                    Bounds::Walls => p.position[k].x,
                };
                let b = ((x / width).floor().max(0.0) as usize).min(case.bins - 1);
                counts[p.species[k] as usize][b] += 1;
            }
        }
        Distribution {
            t: sys.time(),
            counts,
        }
    }

    /// Records one sample (and a distribution or VTK frame when due).
    pub fn sample(
        &mut self,
        case: &RatchetCase,
        sys: &dem::System,
        dir: &Path,
    ) -> Result<(), dem::io::vtk::VtkError> {
        self.samples.push(self.measure(case, sys));
        let n = (self.samples.len() - 1) as u64;
        if case.distribution_every > 0 && n.is_multiple_of(case.distribution_every) {
            self.distributions.push(self.distribution(case, sys));
        }
        if case.vtk_every > 0 && n.is_multiple_of(case.vtk_every) {
            self.write_vtk(case, sys, dir)?;
        }
        Ok(())
    }

    /// Writes a VTK frame of the system now into `dir/vtk/`.
    pub fn write_vtk(
        &mut self,
        case: &RatchetCase,
        sys: &dem::System,
        dir: &Path,
    ) -> Result<(), dem::io::vtk::VtkError> {
        let enc = if case.vtk_binary {
            dem::io::vtk::VtkEncoding::Binary
        } else {
            dem::io::vtk::VtkEncoding::Ascii
        };
        dem::io::vtk::write_frame(
            &dir.join("vtk"),
            "particles",
            &mut self.vtk,
            &sys.snapshot(),
            enc,
        )
        .map(|_| ())
    }

    /// `displacement.csv`.
    pub fn displacement_csv(&self, case: &RatchetCase) -> String {
        let mut s = String::from("t_s");
        for sp in &case.species {
            let n = &sp.name;
            let _ = write!(s, ",{n}_dx_m,{n}_dx_over_L,{n}_z_m");
        }
        s.push('\n');
        for smp in &self.samples {
            let _ = write!(s, "{}", smp.t);
            for k in 0..case.species.len() {
                let _ = write!(s, ",{},{},{}", smp.dx[k], smp.dx[k] / case.length, smp.z[k]);
            }
            s.push('\n');
        }
        s
    }

    /// `distribution.csv`.
    pub fn distribution_csv(&self, case: &RatchetCase) -> String {
        let mut s = String::from("t_s,bin,x_lo_m,x_hi_m");
        for sp in &case.species {
            let _ = write!(s, ",{}_count", sp.name);
        }
        s.push('\n');
        let w = case.length / case.bins as f64;
        for d in &self.distributions {
            for b in 0..case.bins {
                let _ = write!(s, "{},{b},{},{}", d.t, b as f64 * w, (b + 1) as f64 * w);
                for c in &d.counts {
                    let _ = write!(s, ",{}", c[b]);
                }
                s.push('\n');
            }
        }
        s
    }

    /// Writes the realisation's files into `dir`.
    pub fn write(&self, case: &RatchetCase, dir: &Path) -> Result<(), super::RatchetError> {
        let write = |name: &str, bytes: &[u8]| {
            let p = dir.join(name);
            write_atomic(&p, bytes).map_err(|source| super::RatchetError::Write { path: p, source })
        };
        write("displacement.csv", self.displacement_csv(case).as_bytes())?;
        if !self.distributions.is_empty() {
            write("distribution.csv", self.distribution_csv(case).as_bytes())?;
        }
        if !self.vtk.is_empty() {
            std::fs::create_dir_all(dir.join("vtk")).map_err(|source| {
                super::RatchetError::Write {
                    path: dir.join("vtk"),
                    source,
                }
            })?;
            write(
                "vtk/particles.pvd",
                dem::io::vtk::pvd_string(&self.vtk).as_bytes(),
            )?;
        }
        Ok(())
    }
}

/// A recorder with every field filled, for the checkpoint's layout fingerprint.
pub fn layout_sample() -> RatchetRecorder {
    RatchetRecorder {
        x0: vec![0.5],
        species: vec![1],
        counts: vec![1],
        samples: vec![Sample {
            t: 0.5,
            dx: vec![0.5],
            z: vec![0.5],
        }],
        distributions: vec![Distribution {
            t: 0.5,
            counts: vec![vec![1]],
        }],
        vtk: vec![(0.5, "a".into())],
        wall_spheres: 1,
        dt: 0.5,
        steps: 1,
    }
}
