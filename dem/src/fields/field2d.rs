//! 2D fields: coarse-graining of one snapshot on a rectangular grid of two axes, integrated
//! over the third (e.g. the cross-section of a rotating drum, averaged along its axis).
//!
//! The weights are the 2D analogue of the depth profiles ([`Kernel`]):
//!
//! - exact binning: cell `(i, j)` receives the volume of the sphere inside the rectangular
//!   column `[a_i, a_{i+1}] x [b_j, b_{j+1}]` (unbounded along the third axis),
//!   [`sphere_column_volume`] (exact circular-segment areas integrated by piecewise
//!   Gauss-Legendre quadrature); the columns of each slab `[a_i, a_{i+1}]` are rescaled to sum
//!   to the exact slab volume, so every sphere's shares add up to its volume to rounding;
//! - Gaussian: the product kernel `phi(d_1) h_1 phi(d_2) h_2` with the 1D kernel of
//!   [`Kernel::Gaussian`] (cutoff `3w` along each axis).
//!
//! Fields: solid fraction `phi = sum w / (h_1 h_2 D)` with `D` the box length along the third
//! axis, per-species, small and flowing fractions, mass-weighted velocity (one material
//! density), granular temperature (about the local bilinear mean), velocity gradients
//! ([`Field2d::gradient`]) and vorticity. Walls count only in
//! [`Field2d::wall_fraction`] (and in the solid fraction where asked).

use super::error::{FieldsError, Result, out_of_range};
use super::geometry::{Axis, sphere_column_volume, sphere_slab_volume};
use super::profile::{Binner, Kernel, derivative, range_is_periodic};
use super::snapshot::Snapshot;

/// Grid and options of a 2D field.
#[derive(Debug, Clone, PartialEq)]
pub struct Field2dSpec {
    /// First grid axis (index `i`).
    pub axes: [Axis; 2],
    /// Range `[lo, hi]` along each grid axis [m].
    pub range: [[f64; 2]; 2],
    /// Number of cells along each grid axis (>= 1).
    pub cells: [usize; 2],
    /// Exact binning or Gaussian kernel (same width along both axes).
    pub kernel: Kernel,
    /// Species counted as small.
    pub small_species: Vec<u32>,
    /// Whether wall particles count in the solid fraction.
    pub walls_in_solid_fraction: bool,
}

impl Field2dSpec {
    fn validate(&self) -> Result<()> {
        if self.axes[0] == self.axes[1] {
            return Err(out_of_range("axes", "equal", "two different axes"));
        }
        for k in 0..2 {
            let [lo, hi] = self.range[k];
            if !(lo.is_finite() && hi.is_finite() && hi > lo) {
                return Err(out_of_range(
                    "grid range",
                    format!("[{lo}, {hi}]"),
                    "finite, hi > lo",
                ));
            }
            if self.cells[k] == 0 {
                return Err(out_of_range("cells", 0, ">= 1"));
            }
        }
        if let Kernel::Gaussian { width } = self.kernel
            && !(width.is_finite() && width > 0.0)
        {
            return Err(out_of_range("kernel width", width, "finite, > 0"));
        }
        Ok(())
    }
}

/// A coarse-grained 2D field; arrays are row-major, index `i * cells[1] + j`. Cells without
/// flowing mass hold `NaN` velocities.
#[derive(Debug, Clone, PartialEq)]
pub struct Field2d {
    /// Time [s] (mean time for averaged fields).
    pub time: f64,
    /// The two grid axes.
    pub axes: [Axis; 2],
    /// Cell centres along each axis [m].
    pub centres: [Vec<f64>; 2],
    /// Cell sizes [m].
    pub cell_size: [f64; 2],
    /// Periodic wrapping along each grid axis.
    pub periodic: [bool; 2],
    /// Depth integrated over (box length along the third axis) [m].
    pub depth: f64,
    /// Solid fraction (flowing, plus walls where asked).
    pub solid_fraction: Vec<f64>,
    /// Solid fraction of walls.
    pub wall_fraction: Vec<f64>,
    /// Solid fraction of flowing particles.
    pub flow_fraction: Vec<f64>,
    /// Solid fraction of flowing small particles.
    pub small_fraction: Vec<f64>,
    /// Partial solid fraction of the flowing particles per species, `[species][cell]`.
    pub species_fraction: Vec<Vec<f64>>,
    /// Flowing mass weight per cell.
    pub mass: Vec<f64>,
    /// Mass-weighted velocity [m/s].
    pub velocity: Vec<[f64; 3]>,
    /// Granular temperature per direction [m^2/s^2] (eq. 4.2): mass-weighted variance of the
    /// velocity about the local mean, the bilinear interpolation of the cell means at the
    /// particle centre (the cell mean where that interpolation meets an empty cell).
    pub temperature: Vec<[f64; 3]>,
}

impl Field2d {
    /// Number of cells along each axis.
    pub fn cells(&self) -> [usize; 2] {
        [self.centres[0].len(), self.centres[1].len()]
    }

    /// Small-species fraction `c = phi_small / phi_flow` per cell (`NaN` where empty).
    pub fn concentration(&self) -> Vec<f64> {
        self.small_fraction
            .iter()
            .zip(&self.flow_fraction)
            .map(|(&s, &f)| if f > 0.0 { s / f } else { f64::NAN })
            .collect()
    }

    /// Derivative of the velocity component `component` along grid axis `along` (0 or 1),
    /// e.g. the shear rate `d v_x / d z` of a chute side view with axes `[x, z]` is
    /// `gradient(Axis::X, 1)` [1/s]. Scheme of [`derivative`] along each grid line.
    pub fn gradient(&self, component: Axis, along: usize) -> Vec<f64> {
        let [n1, n2] = self.cells();
        let k = component.index();
        let mut out = vec![f64::NAN; n1 * n2];
        if along == 0 {
            for j in 0..n2 {
                let col: Vec<f64> = (0..n1).map(|i| self.velocity[i * n2 + j][k]).collect();
                for (i, d) in derivative(&col, self.cell_size[0], self.periodic[0])
                    .into_iter()
                    .enumerate()
                {
                    out[i * n2 + j] = d;
                }
            }
        } else {
            for i in 0..n1 {
                let row: Vec<f64> = (0..n2).map(|j| self.velocity[i * n2 + j][k]).collect();
                for (j, d) in derivative(&row, self.cell_size[1], self.periodic[1])
                    .into_iter()
                    .enumerate()
                {
                    out[i * n2 + j] = d;
                }
            }
        }
        out
    }

    /// The vorticity component along `axes[0] x axes[1]`,
    /// `omega = d v_b / d a - d v_a / d b` [1/s] (for axes x, y: the z component of the curl of
    /// the velocity). Derivatives by [`derivative`] along each grid line (central differences,
    /// one-sided at ends and next to empty cells).
    pub fn vorticity(&self) -> Vec<f64> {
        let dvb_da = self.gradient(self.axes[1], 0);
        let dva_db = self.gradient(self.axes[0], 1);
        dvb_da.iter().zip(&dva_db).map(|(p, q)| p - q).collect()
    }

    /// Bilinear interpolation of cell-centre values `v` at the point `(a, b)`; values beyond
    /// the outer cell centres are clamped to them, `NaN` cells propagate.
    pub fn interpolate(&self, v: &[f64], a: f64, b: f64) -> f64 {
        let locate = |c: &[f64], h: f64, x: f64| -> (usize, usize, f64) {
            let n = c.len();
            if n == 1 {
                return (0, 0, 0.0);
            }
            let u = ((x - c[0]) / h).clamp(0.0, (n - 1) as f64);
            let i0 = (u.floor() as usize).min(n - 2);
            (i0, i0 + 1, u - i0 as f64)
        };
        let n2 = self.centres[1].len();
        let (i0, i1, ti) = locate(&self.centres[0], self.cell_size[0], a);
        let (j0, j1, tj) = locate(&self.centres[1], self.cell_size[1], b);
        let f = |i: usize, j: usize| v[i * n2 + j];
        (1.0 - ti) * ((1.0 - tj) * f(i0, j0) + tj * f(i0, j1))
            + ti * ((1.0 - tj) * f(i1, j0) + tj * f(i1, j1))
    }

    /// Time average of fields on the same grid: fractions are plain means, velocities
    /// mass-weighted (`V = sum_s M_s V_s / sum_s M_s`).
    pub fn mean(fields: &[Field2d]) -> Result<Field2d> {
        let first = fields
            .first()
            .ok_or_else(|| FieldsError::NotEnoughData("no field to average".into()))?;
        for f in fields {
            if f.centres != first.centres || f.axes != first.axes {
                return Err(FieldsError::Inconsistent(
                    "2D fields on different grids".into(),
                ));
            }
        }
        let n = first.mass.len();
        let cnt = fields.len() as f64;
        let mean = |sel: &dyn Fn(&Field2d) -> &Vec<f64>| -> Vec<f64> {
            (0..n)
                .map(|c| fields.iter().map(|f| sel(f)[c]).sum::<f64>() / cnt)
                .collect()
        };
        let mass_sum: Vec<f64> = (0..n)
            .map(|c| fields.iter().map(|f| f.mass[c]).sum())
            .collect();
        let velocity: Vec<[f64; 3]> = (0..n)
            .map(|c| {
                if mass_sum[c] <= 0.0 {
                    return [f64::NAN; 3];
                }
                let mut v = [0.0; 3];
                for f in fields.iter().filter(|f| f.mass[c] > 0.0) {
                    for (vk, fk) in v.iter_mut().zip(f.velocity[c]) {
                        *vk += f.mass[c] * fk;
                    }
                }
                v.map(|x| x / mass_sum[c])
            })
            .collect();
        let vel: &Vec<[f64; 3]> = &velocity;
        let temperature = (0..n)
            .map(|c| {
                if mass_sum[c] <= 0.0 {
                    return [f64::NAN; 3];
                }
                let mut t = [0.0; 3];
                for f in fields.iter().filter(|f| f.mass[c] > 0.0) {
                    for (k, tk) in t.iter_mut().enumerate() {
                        let d = f.velocity[c][k] - vel[c][k];
                        *tk += f.mass[c] * (f.temperature[c][k] + d * d);
                    }
                }
                t.map(|x| x / mass_sum[c])
            })
            .collect();
        let n_species = fields
            .iter()
            .map(|f| f.species_fraction.len())
            .max()
            .unwrap_or(0);
        let species_fraction = (0..n_species)
            .map(|sp| {
                (0..n)
                    .map(|c| {
                        fields
                            .iter()
                            .map(|f| f.species_fraction.get(sp).map_or(0.0, |v| v[c]))
                            .sum::<f64>()
                            / cnt
                    })
                    .collect()
            })
            .collect();
        Ok(Field2d {
            time: fields.iter().map(|f| f.time).sum::<f64>() / cnt,
            axes: first.axes,
            centres: first.centres.clone(),
            cell_size: first.cell_size,
            periodic: first.periodic,
            depth: first.depth,
            solid_fraction: mean(&|f| &f.solid_fraction),
            wall_fraction: mean(&|f| &f.wall_fraction),
            flow_fraction: mean(&|f| &f.flow_fraction),
            small_fraction: mean(&|f| &f.small_fraction),
            species_fraction,
            mass: mass_sum.iter().map(|m| m / cnt).collect(),
            velocity,
            temperature,
        })
    }
}

/// Coarse-grains one snapshot onto a 2D grid.
pub fn field2d(snap: &Snapshot, spec: &Field2dSpec) -> Result<Field2d> {
    spec.validate()?;
    snap.validate()?;
    let [a, b] = spec.axes;
    let third = Axis::from_index(3 - a.index() - b.index()).expect("two distinct axes");
    let depth = snap.box_length(third);
    let [n1, n2] = spec.cells;
    let h = [
        (spec.range[0][1] - spec.range[0][0]) / n1 as f64,
        (spec.range[1][1] - spec.range[1][0]) / n2 as f64,
    ];
    let periodic = [
        range_is_periodic(snap, a, spec.range[0][0], spec.range[0][1]),
        range_is_periodic(snap, b, spec.range[1][0], spec.range[1][1]),
    ];
    let binners = [0, 1].map(|k| Binner {
        lo: spec.range[k][0],
        h: h[k],
        n: spec.cells[k],
        periodic: periodic[k],
        len: snap.box_length(spec.axes[k]),
        kernel: spec.kernel,
    });
    let nc = n1 * n2;
    let mut wall = vec![0.0; nc];
    let mut flow = vec![0.0; nc];
    let mut small = vec![0.0; nc];
    let mut mass = vec![0.0; nc];
    let mut mom = vec![[0.0; 3]; nc];
    let n_species = snap
        .species
        .iter()
        .copied()
        .chain(spec.small_species.iter().copied())
        .max()
        .map_or(1, |m| m as usize + 1);
    let mut species = vec![vec![0.0; nc]; n_species];
    let is_small = |s: u32| spec.small_species.contains(&s);
    // Shares of every flowing particle, kept for the temperature pass: (particle, start, end).
    let mut all_shares: Vec<(usize, f64)> = Vec::new();
    let mut spans: Vec<(usize, usize, usize)> = Vec::new();
    let mut shares: Vec<(usize, f64)> = Vec::new();
    for p in 0..snap.len() {
        shares.clear();
        let r = snap.radius[p];
        let vol = snap.volume(p);
        let sa = snap.position[p][a.index()];
        let sb = snap.position[p][b.index()];
        match spec.kernel {
            Kernel::Exact => exact_columns(&binners, sa, sb, r, &mut shares),
            Kernel::Gaussian { .. } => {
                let mut wa: Vec<(usize, f64)> = Vec::new();
                binners[0].for_each(sa, r, 1.0, |i, w| wa.push((i, w)));
                let mut wb: Vec<(usize, f64)> = Vec::new();
                binners[1].for_each(sb, r, 1.0, |j, w| wb.push((j, w)));
                for &(i, x) in &wa {
                    for &(j, y) in &wb {
                        shares.push((i * n2 + j, vol * x * y));
                    }
                }
            }
        }
        if snap.is_wall[p] {
            for &(c, w) in &shares {
                wall[c] += w;
            }
        } else {
            let v = snap.velocity[p];
            let sm = is_small(snap.species[p]);
            let sp = snap.species[p] as usize;
            spans.push((p, all_shares.len(), all_shares.len() + shares.len()));
            all_shares.extend_from_slice(&shares);
            for &(c, w) in &shares {
                flow[c] += w;
                species[sp][c] += w;
                if sm {
                    small[c] += w;
                }
                mass[c] += w;
                for k in 0..3 {
                    mom[c][k] += w * v[k];
                }
            }
        }
    }
    let cell_vol = h[0] * h[1] * depth;
    let velocity: Vec<[f64; 3]> = (0..nc)
        .map(|c| {
            if mass[c] > 0.0 {
                mom[c].map(|x| x / mass[c])
            } else {
                [f64::NAN; 3]
            }
        })
        .collect();
    let to_frac = |v: &[f64]| v.iter().map(|x| x / cell_vol).collect::<Vec<f64>>();
    let flow_fraction = to_frac(&flow);
    let wall_fraction = to_frac(&wall);
    let solid_fraction = if spec.walls_in_solid_fraction {
        flow_fraction
            .iter()
            .zip(&wall_fraction)
            .map(|(f, w)| f + w)
            .collect()
    } else {
        flow_fraction.clone()
    };
    let mut field = Field2d {
        time: snap.time,
        axes: spec.axes,
        centres: [0, 1].map(|k| {
            (0..spec.cells[k])
                .map(|i| spec.range[k][0] + (i as f64 + 0.5) * h[k])
                .collect()
        }),
        cell_size: h,
        periodic,
        depth,
        solid_fraction,
        wall_fraction,
        flow_fraction,
        small_fraction: to_frac(&small),
        species_fraction: species.iter().map(|v| to_frac(v)).collect(),
        mass,
        velocity,
        temperature: vec![[f64::NAN; 3]; nc],
    };
    // Temperature: fluctuations about the local (bilinear) mean velocity.
    let comps: Vec<Vec<f64>> = (0..3)
        .map(|k| field.velocity.iter().map(|v| v[k]).collect())
        .collect();
    let mut s1 = vec![[0.0; 3]; nc];
    let mut s2 = vec![[0.0; 3]; nc];
    for &(p, lo, hi) in &spans {
        let pa = snap.coordinate(p, a);
        let pb = snap.coordinate(p, b);
        let u: [f64; 3] = [0, 1, 2].map(|k| field.interpolate(&comps[k], pa, pb));
        let v = snap.velocity[p];
        for &(c, w) in &all_shares[lo..hi] {
            for k in 0..3 {
                let uk = if u[k].is_finite() {
                    u[k]
                } else {
                    field.velocity[c][k]
                };
                let d = v[k] - uk;
                s1[c][k] += w * d;
                s2[c][k] += w * d * d;
            }
        }
    }
    for c in 0..nc {
        if field.mass[c] > 0.0 {
            field.temperature[c] = [0, 1, 2].map(|k| {
                let m1 = s1[c][k] / field.mass[c];
                (s2[c][k] / field.mass[c] - m1 * m1).max(0.0)
            });
        }
    }
    Ok(field)
}

/// Exact column shares of a sphere at `(sa, sb)` of radius `r` (see the module docs).
fn exact_columns(bn: &[Binner; 2], sa: f64, sb: f64, r: f64, out: &mut Vec<(usize, f64)>) {
    let wrap = |b: &Binner, s: f64| {
        if b.periodic {
            b.lo + (s - b.lo).rem_euclid(b.len)
        } else {
            s
        }
    };
    let (sa, sb) = (wrap(&bn[0], sa), wrap(&bn[1], sb));
    let range = |b: &Binner, s: f64| {
        (
            ((s - r - b.lo) / b.h).floor() as i64,
            ((s + r - b.lo) / b.h).floor() as i64,
        )
    };
    let (i0, i1) = range(&bn[0], sa);
    let (j0, j1) = range(&bn[1], sb);
    let index = |b: &Binner, k: i64| -> Option<usize> {
        let n = b.n as i64;
        if b.periodic {
            Some(k.rem_euclid(n) as usize)
        } else if (0..n).contains(&k) {
            Some(k as usize)
        } else {
            None
        }
    };
    let n2 = bn[1].n;
    let mut row: Vec<(Option<usize>, f64)> = Vec::new();
    for i in i0..=i1 {
        let a1 = bn[0].lo + i as f64 * bn[0].h - sa;
        let a2 = a1 + bn[0].h;
        let slab = sphere_slab_volume(r, a1, a2);
        let Some(ii) = index(&bn[0], i) else { continue };
        if slab <= 0.0 {
            continue;
        }
        row.clear();
        let mut sum = 0.0;
        for j in j0..=j1 {
            let b1 = bn[1].lo + j as f64 * bn[1].h - sb;
            let v = sphere_column_volume(r, a1, a2, b1, b1 + bn[1].h);
            sum += v;
            row.push((index(&bn[1], j), v));
        }
        if sum <= 0.0 {
            continue;
        }
        let scale = slab / sum;
        for &(jj, v) in &row {
            if let Some(jj) = jj
                && v > 0.0
            {
                out.push((ii * n2 + jj, v * scale));
            }
        }
    }
}
