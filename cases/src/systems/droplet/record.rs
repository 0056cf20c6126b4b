//! What the droplet case keeps of every sample: the droplet's gyration tensor and the shape
//! descriptors taken from it, a cubic descriptor the gyration tensor cannot see, the kinetic
//! temperature and where the stabilisers are; VTK frames of the droplet and stabiliser beads.
//!
//! The droplet's centre in the periodic box is the circular mean of its beads on each axis
//! (Bai and Breen 2008), refined by one mean of the minimum-image offsets; every bead is then
//! taken at its minimum image from that centre. With `S` the gyration tensor
//! `S = <d d^T>` (`d` a droplet bead's offset from the droplet's centre of mass) and
//! `l1 >= l2 >= l3` its eigenvalues:
//!
//! - `rg = sqrt(l1 + l2 + l3)`, the radius of gyration (a uniform sphere: `sqrt(3/5) R`);
//! - asphericity `b = l1 - (l2 + l3)/2` and acylindricity `c = l2 - l3` (length^2);
//! - relative shape anisotropy `kappa2 = 1 - 3 (l1 l2 + l2 l3 + l3 l1)/(l1 + l2 + l3)^2`,
//!   0 for a sphere (and any shape of cubic symmetry), 1 for a rod;
//! - `cubic = <dx^4 + dy^4 + dz^4>/<|d|^4> - 3/5` in the box axes (the cube of the
//!   stabilisers): 0 for an isotropic shape, < 0 when the droplet bulges towards the cube's
//!   corners (body diagonals, down to -4/15), > 0 towards its faces (up to 2/5). Eight
//!   stabilisers at the corners of a cube act with cubic symmetry, which leaves the gyration
//!   tensor isotropic: `kappa2` sees only the part of the deformation that breaks it.
//!
//! Files of a replica:
//!
//! ```text
//! shape.csv                        t, rg, l1..l3, b, kappa2, c, cubic, kT, stabiliser distance
//! vtk/droplet_*.vtp, droplet.pvd   droplet (species 0) and stabiliser (species 2) beads
//! ```

use super::build::{DROPLET, STABILISER};
use super::case::DropletCase;
use crate::fsutil::write_atomic;
use dem::dpd::DpdSystem;
use dem::dpd::cells::min_image;
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;

/// The shape of the droplet at one moment.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Shape {
    /// Time (DPD units).
    pub t: f64,
    /// Radius of gyration [r_c].
    pub rg: f64,
    /// Eigenvalues of the gyration tensor, descending [r_c^2].
    pub lambda: [f64; 3],
    /// Asphericity `b` [r_c^2].
    pub asphericity: f64,
    /// Relative shape anisotropy `kappa^2`.
    pub kappa2: f64,
    /// Acylindricity `c` [r_c^2].
    pub acylindricity: f64,
    /// Cubic descriptor.
    pub cubic: f64,
    /// Kinetic temperature [k_B T].
    pub kt: f64,
    /// Mean distance of the stabilisers from the droplet's centre, in droplet radii.
    pub stabiliser_distance: f64,
}

/// The record of one replica.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DropletRecorder {
    /// Replica.
    pub replica: usize,
    /// Its seed.
    pub seed: u64,
    /// One shape per sample, the first at t = 0.
    pub shapes: Vec<Shape>,
    /// VTK frames written: (time, file name).
    pub vtk: Vec<(f64, String)>,
    /// Steps done at the end.
    pub steps: u64,
}

/// The droplet's centre in the periodic box and the minimum-image offsets of its beads.
pub fn offsets(pos: &[Vector3<f64>], l: &Vector3<f64>) -> (Vector3<f64>, Vec<Vector3<f64>>) {
    let tau = std::f64::consts::TAU;
    let mut c = Vector3::zeros();
    for k in 0..3 {
        let (mut s, mut co) = (0.0, 0.0);
        for p in pos {
            let a = tau * p[k] / l[k];
            s += a.sin();
            co += a.cos();
        }
        c[k] = (s.atan2(co) / tau).rem_euclid(1.0) * l[k];
    }
    let d: Vec<Vector3<f64>> = pos.iter().map(|p| min_image(p - c, l)).collect();
    let mean = d.iter().sum::<Vector3<f64>>() / d.len() as f64;
    let c = c + mean;
    let d = pos.iter().map(|p| min_image(p - c, l)).collect();
    (c, d)
}

/// The shape descriptors of points `d` about their mean (see the module documentation).
pub fn shape_of(d: &[Vector3<f64>]) -> (f64, [f64; 3], f64, f64, f64, f64) {
    let n = d.len() as f64;
    let mean = d.iter().sum::<Vector3<f64>>() / n;
    let mut s = Matrix3::zeros();
    let (mut q4, mut r4) = (0.0, 0.0);
    for p in d {
        let x = p - mean;
        s += x * x.transpose();
        q4 += x.x.powi(4) + x.y.powi(4) + x.z.powi(4);
        r4 += x.norm_squared().powi(2);
    }
    s /= n;
    let mut l: Vec<f64> = s.symmetric_eigenvalues().iter().copied().collect();
    l.sort_by(|a, b| b.total_cmp(a));
    let (l1, l2, l3) = (l[0], l[1], l[2]);
    let tr = l1 + l2 + l3;
    let kappa2 = 1.0 - 3.0 * (l1 * l2 + l2 * l3 + l3 * l1) / (tr * tr);
    (
        tr.sqrt(),
        [l1, l2, l3],
        l1 - 0.5 * (l2 + l3),
        kappa2,
        l2 - l3,
        q4 / r4 - 0.6,
    )
}

/// The shape of the droplet of `sys` now.
pub fn measure(case: &DropletCase, sys: &DpdSystem) -> Shape {
    let l = sys.lengths();
    let ty = sys.types();
    let drop: Vec<Vector3<f64>> = sys
        .positions()
        .iter()
        .zip(ty)
        .filter(|&(_, &t)| t == DROPLET)
        .map(|(p, _)| *p)
        .collect();
    let (c, d) = offsets(&drop, &l);
    let (rg, lambda, asphericity, kappa2, acylindricity, cubic) = shape_of(&d);
    let stab: Vec<f64> = sys
        .positions()
        .iter()
        .zip(ty)
        .filter(|&(_, &t)| t == STABILISER)
        .map(|(p, _)| min_image(p - c, &l).norm())
        .collect();
    Shape {
        t: sys.time(),
        rg,
        lambda,
        asphericity,
        kappa2,
        acylindricity,
        cubic,
        kt: sys.kinetic_temperature(),
        stabiliser_distance: stab.iter().sum::<f64>() / stab.len().max(1) as f64 / case.radius,
    }
}

impl DropletRecorder {
    /// An empty record of replica `replica`.
    pub fn new(replica: usize, seed: u64) -> Self {
        Self {
            replica,
            seed,
            shapes: Vec::new(),
            vtk: Vec::new(),
            steps: 0,
        }
    }

    /// Records one sample (and a VTK frame when due).
    pub fn sample(
        &mut self,
        case: &DropletCase,
        sys: &DpdSystem,
        dir: &Path,
    ) -> Result<(), dem::io::vtk::VtkError> {
        self.shapes.push(measure(case, sys));
        let n = (self.shapes.len() - 1) as u64;
        if case.vtk_every > 0 && n.is_multiple_of(case.vtk_every) {
            self.write_vtk(case, sys, dir)?;
        }
        Ok(())
    }

    /// Writes a VTK frame of the droplet and stabiliser beads into `dir/vtk/` (radius `r_c/2`
    /// for the glyphs, species = bead type, positions wrapped into the box).
    pub fn write_vtk(
        &mut self,
        case: &DropletCase,
        sys: &DpdSystem,
        dir: &Path,
    ) -> Result<(), dem::io::vtk::VtkError> {
        let keep: Vec<usize> = (0..sys.len())
            .filter(|&i| sys.types()[i] != super::build::SOLVENT)
            .collect();
        let l = sys.lengths();
        let snap = dem::fields::Snapshot {
            time: sys.time(),
            id: keep.iter().map(|&i| i as u64).collect(),
            position: keep.iter().map(|&i| sys.positions()[i].into()).collect(),
            velocity: keep.iter().map(|&i| sys.velocities()[i].into()).collect(),
            angular_velocity: vec![[0.0; 3]; keep.len()],
            radius: vec![0.5; keep.len()],
            species: keep.iter().map(|&i| sys.types()[i] as u32).collect(),
            is_wall: vec![false; keep.len()],
            box_lo: [0.0; 3],
            box_hi: [l[0], l[1], l[2]],
            periodic: [true; 3],
        };
        let enc = if case.vtk_binary {
            dem::io::vtk::VtkEncoding::Binary
        } else {
            dem::io::vtk::VtkEncoding::Ascii
        };
        dem::io::vtk::write_frame(&dir.join("vtk"), "droplet", &mut self.vtk, &snap, enc)
            .map(|_| ())
    }

    /// `shape.csv`: a header line of names with units, one row per sample.
    pub fn shape_csv(&self) -> String {
        let mut s = String::from(
            "t,rg_rc,lambda1_rc2,lambda2_rc2,lambda3_rc2,asphericity_rc2,kappa2,\
             acylindricity_rc2,cubic,kT,stabiliser_distance_R\n",
        );
        for x in &self.shapes {
            let _ = writeln!(
                s,
                "{},{},{},{},{},{},{},{},{},{},{}",
                x.t,
                x.rg,
                x.lambda[0],
                x.lambda[1],
                x.lambda[2],
                x.asphericity,
                x.kappa2,
                x.acylindricity,
                x.cubic,
                x.kt,
                x.stabiliser_distance
            );
        }
        s
    }

    /// Writes the replica's files into `dir`.
    pub fn write(&self, dir: &Path) -> Result<(), super::DropletError> {
        let write = |name: &str, bytes: &[u8]| {
            let p = dir.join(name);
            write_atomic(&p, bytes).map_err(|source| super::DropletError::Write { path: p, source })
        };
        write("shape.csv", self.shape_csv().as_bytes())?;
        if !self.vtk.is_empty() {
            std::fs::create_dir_all(dir.join("vtk")).map_err(|source| {
                super::DropletError::Write {
                    path: dir.join("vtk"),
                    source,
                }
            })?;
            write(
                "vtk/droplet.pvd",
                dem::io::vtk::pvd_string(&self.vtk).as_bytes(),
            )?;
        }
        Ok(())
    }
}

/// A recorder with every field filled, for the checkpoint's layout fingerprint.
pub fn layout_sample() -> DropletRecorder {
    DropletRecorder {
        replica: 1,
        seed: 1,
        shapes: vec![Shape {
            t: 0.5,
            rg: 0.5,
            lambda: [0.5; 3],
            asphericity: 0.5,
            kappa2: 0.5,
            acylindricity: 0.5,
            cubic: 0.5,
            kt: 0.5,
            stabiliser_distance: 0.5,
        }],
        vtk: vec![(0.5, "a".into())],
        steps: 1,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn descriptors_of_known_shapes() {
        // a cubic lattice block: isotropic gyration tensor, kappa2 = 0
        let mut cube = Vec::new();
        for i in -5..=5 {
            for j in -5..=5 {
                for k in -5..=5 {
                    cube.push(Vector3::new(i as f64, j as f64, k as f64));
                }
            }
        }
        let (_, l, b, k2, c, q) = shape_of(&cube);
        assert!((l[0] - l[2]).abs() < 1e-9 && b.abs() < 1e-9 && k2.abs() < 1e-12 && c.abs() < 1e-9);
        // a cube has its mass towards the corners: cubic < 0
        assert!(q < -0.05, "{q}");
        // a rod along x: kappa2 -> 1
        let rod: Vec<Vector3<f64>> = (0..101).map(|i| Vector3::new(i as f64, 0.0, 0.0)).collect();
        let (_, _, _, k2, _, q) = shape_of(&rod);
        assert!((k2 - 1.0).abs() < 1e-12);
        assert!((q - 0.4).abs() < 1e-12, "{q}");
        // a prolate ellipsoid shell (2:1:1): kappa2 between
        let mut e = Vec::new();
        for i in 0..40 {
            for j in 0..40 {
                let th = std::f64::consts::PI * (i as f64 + 0.5) / 40.0;
                let ph = std::f64::consts::TAU * j as f64 / 40.0;
                e.push(Vector3::new(
                    2.0 * th.cos(),
                    th.sin() * ph.cos(),
                    th.sin() * ph.sin(),
                ));
            }
        }
        let (_, l, _, k2, c, _) = shape_of(&e);
        assert!(k2 > 0.1 && k2 < 0.5, "{k2}");
        assert!(c.abs() < 1e-9 * l[0]);
    }

    #[test]
    fn centre_across_the_periodic_boundary() {
        let l = Vector3::new(10.0, 10.0, 10.0);
        // a blob straddling x = 0
        let pts: Vec<Vector3<f64>> = [-0.5, -0.25, 0.0, 0.25, 0.5]
            .iter()
            .map(|&x: &f64| Vector3::new(x.rem_euclid(10.0), 5.0, 5.0))
            .collect();
        let (c, d) = offsets(&pts, &l);
        assert!(min_image(c - Vector3::new(0.0, 5.0, 5.0), &l).norm() < 1e-12);
        assert!((d.iter().map(|x| x.x).fold(f64::MIN, f64::max) - 0.5).abs() < 1e-12);
    }
}
