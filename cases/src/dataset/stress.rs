//! Pressure and inertial number from per-atom contact stress (`compute stress/atom` columns
//! of a dump).
//!
//! LIGGGHTS/LAMMPS `compute stress/atom` gives per atom the stress tensor times the atom's
//! volume, `s_i = -(m v v + sum_j r_ij f_ij / 2)` (Pa m^3, negative in compression; kinetic
//! and pair parts; the forces of fixed walls such as a flat `zplane` are not in it). The bin
//! pressure is minus a third of the trace of the stress in the bin:
//!
//! ```text
//! p_b = -sum_i f_ib (s_xx + s_yy + s_zz)_i / (3 V_b)          (Pa)
//! ```
//!
//! with `f_ib` the fraction of sphere `i`'s volume inside bin `b` (exact sphere-slab volumes,
//! whatever the kernel of `c`), `V_b` the bin volume (the box cross-section normal to the
//! profile axis times the bin width), and the sum over every sphere, wall spheres included
//! (the frozen base carries contact stress like the flowing spheres; its kinetic part is
//! zero).
//!
//! The kinetic part of `compute stress/atom` is `-m v v` of the full velocity, mean flow
//! included: on a chute the streaming part `rho phi u^2 / 3` is most of the measured trace
//! near the surface (measured on the LIGGGHTS chute: 230 of 250 Pa in the top bin). It is
//! no pressure, so it is removed: for every flowing sphere the trace gets
//! `m_i (|v_i|^2 - |v_i - U(y_i)|^2)` added, `U` the mass-weighted mean velocity of the
//! bins interpolated linearly at the centre (the local mean of the granular temperature,
//! `dem::fields::profile`), `m_i = rho_i V_i`. That needs the densities (`--density`), so
//! without them `p` is not written. What stays is the contact part plus the kinetic part of
//! the velocity fluctuations (`rho phi T`, the kinetic pressure of kinetic theory).
//!
//! A window's `p` is the mean over its snapshots; its error follows the error model of
//! `c` (time-correlated: the same detrending and pooled integrated autocorrelation time,
//! computed on the pressure series; blocks: the standard error of the snapshots' values;
//! unknown with one snapshot per window).
//!
//! With a density per atom type the inertial number is `I = gamma_dot d_mix / sqrt(p / rho)`,
//! `d_mix = c d_small + (1 - c) d_large` and `rho = c rho_small + (1 - c) rho_large` (the
//! definition of the chute recorder, `cases::systems::chute`).

use dem::fields::{ProfileSpec, Snapshot, sphere_slab_volume};
use dem::io::dump::{DumpFrame, dump_text, gunzip_if_gzip};
use std::collections::{BTreeMap, HashMap};
use std::path::Path;

/// The three diagonal stress columns of a dump header: `--stress-columns` when given, else
/// the first `c_NAME[1] c_NAME[2] c_NAME[3]` triple of the header (one compute's first three
/// components, `xx yy zz` of `compute stress/atom`). `None` when the header has none.
pub fn detect_columns(columns: &[String]) -> Option<[String; 3]> {
    for c in columns {
        if let Some(stem) = c.strip_suffix("[1]")
            && stem.starts_with("c_")
        {
            let two = format!("{stem}[2]");
            let three = format!("{stem}[3]");
            if columns.contains(&two) && columns.contains(&three) {
                return Some([c.clone(), two, three]);
            }
        }
    }
    None
}

/// Reads the diagonal stress-volume `[s_xx, s_yy, s_zz]` (Pa m^3) of every atom of every
/// frame, in the frame's atom order, from the frames' source files. Errors name the file, the
/// line and the column.
pub fn read_stress(
    frames: &[DumpFrame],
    names: &[String; 3],
) -> anyhow::Result<Vec<Vec<[f64; 3]>>> {
    let mut by_file: BTreeMap<&Path, Vec<usize>> = BTreeMap::new();
    for (i, f) in frames.iter().enumerate() {
        by_file.entry(f.source.as_path()).or_default().push(i);
    }
    let mut out: Vec<Vec<[f64; 3]>> = vec![Vec::new(); frames.len()];
    for (path, idx) in by_file {
        let bytes = std::fs::read(path)
            .map_err(|e| anyhow::anyhow!("{}: {e} (reading the stress columns)", path.display()))?;
        let bytes = gunzip_if_gzip(bytes, path)?;
        let text = dump_text(&bytes, path)?;
        let lines: Vec<&str> = text.lines().collect();
        for i in idx {
            out[i] = frame_stress(&frames[i], &lines, names)?;
        }
    }
    Ok(out)
}

/// The stress columns of one frame: from its `ITEM: TIMESTEP` line to its atoms.
fn frame_stress(
    frame: &DumpFrame,
    lines: &[&str],
    names: &[String; 3],
) -> anyhow::Result<Vec<[f64; 3]>> {
    let file = frame.source.display();
    let start = frame.line.saturating_sub(1);
    let header = (start..lines.len())
        .find(|&k| lines[k].starts_with("ITEM: ATOMS"))
        .ok_or_else(|| {
            anyhow::anyhow!(
                "{file}, line {}: no `ITEM: ATOMS` after the timestep {}",
                frame.line,
                frame.timestep
            )
        })?;
    let cols: Vec<&str> = lines[header]["ITEM: ATOMS".len()..]
        .split_whitespace()
        .collect();
    let find = |name: &str| {
        cols.iter().position(|c| *c == name).ok_or_else(|| {
            anyhow::anyhow!(
                "{file}, line {}: no column `{name}` in the atoms header (columns: {}); the \
                 stress columns must be in every dump of the series",
                header + 1,
                cols.join(" ")
            )
        })
    };
    let id_col = find("id")?;
    let k = [find(&names[0])?, find(&names[1])?, find(&names[2])?];
    let n = frame.len();
    let mut by_id: HashMap<u64, [f64; 3]> = HashMap::with_capacity(n);
    for a in 0..n {
        let ln = header + 1 + a;
        let line = lines.get(ln).ok_or_else(|| {
            anyhow::anyhow!(
                "{file}, line {}: the frame of timestep {} ends after {a} of {n} atoms",
                ln + 1,
                frame.timestep
            )
        })?;
        let f: Vec<&str> = line.split_whitespace().collect();
        let get = |c: usize, name: &str| -> anyhow::Result<f64> {
            let v: f64 = f.get(c).and_then(|s| s.parse().ok()).ok_or_else(|| {
                anyhow::anyhow!(
                    "{file}, line {}, column `{name}`: not a number (`{}`)",
                    ln + 1,
                    f.get(c).copied().unwrap_or("")
                )
            })?;
            if !v.is_finite() {
                anyhow::bail!(
                    "{file}, line {}, column `{name}`: {v} (allowed: finite, Pa m^3)",
                    ln + 1
                );
            }
            Ok(v)
        };
        let id = get(id_col, "id")? as u64;
        let s = [
            get(k[0], &names[0])?,
            get(k[1], &names[1])?,
            get(k[2], &names[2])?,
        ];
        by_id.insert(id, s);
    }
    frame
        .id
        .iter()
        .map(|id| {
            by_id.get(id).copied().ok_or_else(|| {
                anyhow::anyhow!(
                    "{file}, timestep {}: atom {id} has no stress values",
                    frame.timestep
                )
            })
        })
        .collect()
}

/// The pressure of every bin of `spec` in one snapshot (Pa; module docs). With `mass` (kg
/// per atom, in the snapshot's order; walls ignored) the streaming part of the kinetic
/// stress is removed first.
pub fn pressure_profile(
    snap: &Snapshot,
    stress: &[[f64; 3]],
    spec: &ProfileSpec,
    mass: Option<&[f64]>,
) -> Result<Vec<f64>, dem::fields::FieldsError> {
    let k = spec.axis.index();
    // The local mean velocity U(y) of the flowing spheres (bins without flowing mass take
    // the nearest bin's).
    let mean = match mass {
        Some(_) => {
            let p = dem::fields::profile(snap, spec)?;
            let nb = p.bins();
            let ok: Vec<usize> = (0..nb)
                .filter(|&b| p.velocity[b].iter().all(|v| v.is_finite()))
                .collect();
            if ok.is_empty() {
                None
            } else {
                let xs: Vec<f64> = ok.iter().map(|&b| p.centres[b]).collect();
                let vs: Vec<[f64; 3]> = ok.iter().map(|&b| p.velocity[b]).collect();
                Some((xs, vs))
            }
        }
        None => None,
    };
    let local_mean = |z: f64| -> [f64; 3] {
        let (xs, vs) = mean.as_ref().expect("only called with a mean");
        let n = xs.len();
        if z <= xs[0] {
            return vs[0];
        }
        if z >= xs[n - 1] {
            return vs[n - 1];
        }
        let i = xs.partition_point(|&x| x <= z);
        let s = (z - xs[i - 1]) / (xs[i] - xs[i - 1]);
        [0, 1, 2].map(|c| vs[i - 1][c] + s * (vs[i][c] - vs[i - 1][c]))
    };
    let area: f64 = (0..3)
        .filter(|&a| a != k)
        .map(|a| snap.box_hi[a] - snap.box_lo[a])
        .product();
    let nb = spec.bins;
    let w = (spec.hi - spec.lo) / nb as f64;
    let mut trace = vec![0.0; nb];
    for i in 0..snap.len() {
        let r = snap.radius[i];
        let z = snap.position[i][k];
        let mut tr = stress[i][0] + stress[i][1] + stress[i][2];
        if let (Some(m), Some(_)) = (mass, &mean)
            && !snap.is_wall[i]
        {
            let v = snap.velocity[i];
            let u = local_mean(z);
            let v2: f64 = v.iter().map(|x| x * x).sum();
            let f2: f64 = (0..3).map(|c| (v[c] - u[c]).powi(2)).sum();
            tr += m[i] * (v2 - f2);
        }
        if tr == 0.0 {
            continue;
        }
        let v = 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
        let first = (((z - r - spec.lo) / w).floor().max(0.0)) as usize;
        let last = (((z + r - spec.lo) / w).floor()).min(nb as f64 - 1.0);
        if last < 0.0 {
            continue;
        }
        for (b, t) in trace
            .iter_mut()
            .enumerate()
            .take(last as usize + 1)
            .skip(first)
        {
            let lo = spec.lo + b as f64 * w - z;
            let frac = sphere_slab_volume(r, lo, lo + w) / v;
            *t += frac * tr;
        }
    }
    Ok(trace.iter().map(|t| -t / (3.0 * area * w)).collect())
}

/// Densities of the two species for the inertial number (kg/m^3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeciesDensity {
    /// Density of the small species.
    pub small: f64,
    /// Density of the large species.
    pub large: f64,
}

/// What [`add_pressure`] wrote.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PressureColumns {
    /// Where `p` comes from: `stress` (the per-atom stress columns) or `overburden` (the
    /// weight of the measured bed above each bin, [`add_overburden`]).
    pub source: String,
    /// The stress columns read (stress), or the inputs of the overburden (`angle_deg=..`,
    /// `gravity=..`).
    pub columns: Vec<String>,
    /// Whether `p` is a dataset column.
    pub p: bool,
    /// Whether `p_err` is a dataset column.
    pub p_err: bool,
    /// Whether `I` is a dataset column.
    pub inertial: bool,
    /// Why a column is absent.
    pub notes: Vec<String>,
}

/// Adds the columns `p`, `p_err` and (with densities) `I` to the rows of a conversion made
/// from `snaps` with `opts` (module docs). `stress[s]` is the stress of snapshot `s`, in its
/// atom order. A column that cannot be given on every row is left out with a note.
pub fn add_pressure(
    conv: &mut super::Conversion,
    snaps: &[Snapshot],
    stress: &[Vec<[f64; 3]>],
    opts: &super::DatasetOptions,
    columns: [String; 3],
    density: Option<SpeciesDensity>,
) -> PressureColumns {
    let mut out = PressureColumns {
        source: "stress".into(),
        columns: columns.to_vec(),
        p: false,
        p_err: false,
        inertial: false,
        notes: Vec::new(),
    };
    let mut spec = layer_bins(conv, opts);
    spec.small_species = opts.small_species.clone();
    if let Some(rho) = density {
        let species = snaps
            .iter()
            .flat_map(|s| s.species.iter().copied())
            .max()
            .map_or(0, |m| m as usize + 1);
        spec.density = (0..species as u32)
            .map(|s| {
                if opts.small_species.contains(&s) {
                    rho.small
                } else {
                    rho.large
                }
            })
            .collect();
    }
    let Some(rho) = density else {
        out.notes.push(
            "p, I: need the particle densities (--density TYPE=KG_PER_M3) to remove the \
             streaming part m v v of the kinetic stress"
                .into(),
        );
        return out;
    };
    let first_flow = usize::from(opts.initial_snapshot);
    let flow = &snaps[first_flow..];
    let mut series: Vec<Vec<f64>> = Vec::with_capacity(flow.len());
    for (sn, st) in flow.iter().zip(&stress[first_flow..]) {
        let mass: Vec<f64> = (0..sn.len())
            .map(|i| {
                let r = if opts.small_species.contains(&sn.species[i]) {
                    rho.small
                } else {
                    rho.large
                };
                r * sn.volume(i)
            })
            .collect();
        match pressure_profile(sn, st, &spec, Some(&mass)) {
            Ok(p) => series.push(p),
            Err(e) => {
                out.notes.push(format!("p: {e}"));
                return out;
            }
        }
    }
    let times: Vec<f64> = flow.iter().map(|s| s.time).collect();
    write_pressure(conv, opts, &times, &series, rho, out)
}

/// The window means (and errors, by the error model of `c`) of a per-snapshot pressure
/// series `series[snapshot][bin]` (Pa) at `times`, added to the conversion's rows as `p`,
/// `p_err` and `I` (module docs); a window with a tensile (negative) mean leaves the columns
/// out with a note.
fn write_pressure(
    conv: &mut super::Conversion,
    opts: &super::DatasetOptions,
    times: &[f64],
    series: &[Vec<f64>],
    rho: SpeciesDensity,
    mut out: PressureColumns,
) -> PressureColumns {
    let nb = conv.bins;
    let first_flow = usize::from(opts.initial_snapshot);
    let ranges = super::windows(times, opts.window);
    let mean: Vec<Vec<f64>> = ranges
        .iter()
        .map(|r| {
            (0..nb)
                .map(|b| series[r.clone()].iter().map(|p| p[b]).sum::<f64>() / r.len() as f64)
                .collect()
        })
        .collect();
    let err: Option<Vec<Vec<f64>>> = if conv.correlated.is_some() {
        let interval = super::errors::median_interval(times);
        Some(super::correlated_errors(series, &ranges, interval).0)
    } else if ranges.iter().all(|r| r.len() >= 2) {
        Some(
            ranges
                .iter()
                .zip(&mean)
                .map(|(r, m)| {
                    let n = r.len() as f64;
                    (0..nb)
                        .map(|b| {
                            let ss: f64 = series[r.clone()]
                                .iter()
                                .map(|p| (p[b] - m[b]).powi(2))
                                .sum();
                            (ss / (n - 1.0) / n).sqrt()
                        })
                        .collect()
                })
                .collect(),
        )
    } else {
        out.notes.push(
            "p_err: windows of one snapshot without the time-correlated error model (give \
             --window)"
                .into(),
        );
        None
    };
    if let Some((w, b)) = (0..mean.len())
        .flat_map(|w| (0..nb).map(move |b| (w, b)))
        .find(|&(w, b)| !(mean[w][b] >= 0.0 && mean[w][b].is_finite()))
    {
        out.notes.push(format!(
            "p: the window mean of bin {b} in window {w} is {:.4e} Pa (a tensile bin: the \
             column needs p >= 0), so p and I are left out",
            mean[w][b]
        ));
        return out;
    }
    let (ds, dl) = (conv.dataset.d_small, conv.dataset.d_large);
    let rows = &mut conv.dataset.rows;
    let windows_in_rows = rows.len() / nb.max(1);
    for (ri, row) in rows.iter_mut().enumerate() {
        let (wi, b) = (ri / nb, ri % nb);
        // The initial profile takes the first window's values (as its flow columns do).
        let w = if opts.initial_snapshot {
            wi.saturating_sub(1)
        } else {
            wi
        };
        let p = mean[w][b];
        row.extra.insert("p".into(), p);
        if let Some(e) = &err {
            row.extra.insert("p_err".into(), e[w][b]);
        }
        let c = row.c.clamp(0.0, 1.0);
        let d = c * ds + (1.0 - c) * dl;
        let r = c * rho.small + (1.0 - c) * rho.large;
        let i = if p > 0.0 {
            row.gamma_dot * d / (p / r).sqrt()
        } else {
            0.0
        };
        row.extra.insert("I".into(), i);
    }
    debug_assert_eq!(windows_in_rows, mean.len() + first_flow);
    out.p = true;
    out.p_err = err.is_some();
    out.inertial = true;
    out
}

/// The overburden of the measured bed per bin and snapshot (Pa): the weight normal to the
/// base of the flowing spheres above each bin centre per unit area,
/// `p(y) = g_n / A sum_i m_i V_i(above y) / V_i`, `g_n = g cos(theta)`, `A` the box
/// cross-section, `V_i(above y)` the exact part of sphere `i` above the plane (walls left
/// out). With equal densities this is `rho_s g cos(theta) int_y^inf phi(y') dy'` with the
/// solid fraction of exact sphere-slab volumes: in a steady periodic chute the y-momentum
/// balance makes it the normal stress `sigma_yy` exactly (the mean pressure `tr(sigma)/3`
/// differs from it by the normal-stress differences).
pub fn overburden_profile(
    snap: &Snapshot,
    spec: &ProfileSpec,
    mass: &[f64],
    g_normal: f64,
) -> Vec<f64> {
    let k = spec.axis.index();
    let area: f64 = (0..3)
        .filter(|&a| a != k)
        .map(|a| snap.box_hi[a] - snap.box_lo[a])
        .product();
    let nb = spec.bins;
    let w = (spec.hi - spec.lo) / nb as f64;
    let mut above = vec![0.0; nb];
    for (i, &m) in mass.iter().enumerate().take(snap.len()) {
        if snap.is_wall[i] {
            continue;
        }
        let r = snap.radius[i];
        let z = snap.position[i][k];
        let v = snap.volume(i);
        for (b, a) in above.iter_mut().enumerate() {
            let y = spec.lo + (b as f64 + 0.5) * w;
            if z + r <= y {
                continue;
            }
            let frac = if z - r >= y {
                1.0
            } else {
                sphere_slab_volume(r, y - z, r) / v
            };
            *a += frac * m;
        }
    }
    above.iter().map(|m| g_normal * m / area).collect()
}

/// Adds `p` (the overburden of the measured bed, [`overburden_profile`]), `p_err` (its
/// window errors by the error model of `c`, from the scatter of the bed above each bin) and
/// `I` to the rows of a conversion made from `snaps` with `opts`, for dumps without stress
/// columns. `angle_deg` is the chute's inclination, `gravity` the acceleration (m/s^2).
pub fn add_overburden(
    conv: &mut super::Conversion,
    snaps: &[Snapshot],
    opts: &super::DatasetOptions,
    rho: SpeciesDensity,
    angle_deg: f64,
    gravity: f64,
) -> PressureColumns {
    let out = PressureColumns {
        source: "overburden".into(),
        columns: vec![
            format!("angle_deg={angle_deg}"),
            format!("gravity={gravity}"),
        ],
        p: false,
        p_err: false,
        inertial: false,
        notes: Vec::new(),
    };
    let spec = layer_bins(conv, opts);
    let g_normal = gravity * angle_deg.to_radians().cos();
    let first_flow = usize::from(opts.initial_snapshot);
    let flow = &snaps[first_flow..];
    let series: Vec<Vec<f64>> = flow
        .iter()
        .map(|sn| {
            let mass: Vec<f64> = (0..sn.len())
                .map(|i| {
                    let r = if opts.small_species.contains(&sn.species[i]) {
                        rho.small
                    } else {
                        rho.large
                    };
                    r * sn.volume(i)
                })
                .collect();
            overburden_profile(sn, &spec, &mass, g_normal)
        })
        .collect();
    let times: Vec<f64> = flow.iter().map(|s| s.time).collect();
    write_pressure(conv, opts, &times, &series, rho, out)
}

/// The bins of the layer the concentration columns use (base to surface, `conv.bins`).
pub(crate) fn layer_bins(conv: &super::Conversion, opts: &super::DatasetOptions) -> ProfileSpec {
    let mut spec = ProfileSpec::new(
        opts.axis,
        conv.geometry.base,
        conv.geometry.base + conv.geometry.height,
        conv.bins,
    );
    spec.flow_axis = opts.flow_axis;
    spec
}

#[cfg(test)]
mod tests {
    use super::*;
    use dem::fields::Axis;

    #[test]
    fn detects_the_first_component_triple() {
        let cols: Vec<String> = [
            "id", "type", "x", "c_f[1]", "c_str[1]", "c_str[2]", "c_str[3]",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let d = detect_columns(&cols).unwrap();
        assert_eq!(d, ["c_str[1]", "c_str[2]", "c_str[3]"].map(String::from));
        assert!(detect_columns(&cols[..4]).is_none());
    }

    #[test]
    fn pressure_of_spheres_split_between_bins() {
        // Two spheres of radius 1 mm in a 10 x 10 mm box: one inside bin 0, one centred on
        // the face between bins 1 and 2 (half of it in each).
        let snap = Snapshot {
            time: 0.0,
            id: vec![1, 2],
            position: vec![[0.005, 0.005, 0.002], [0.005, 0.005, 0.008]],
            velocity: vec![[0.0; 3]; 2],
            angular_velocity: vec![[0.0; 3]; 2],
            radius: vec![0.001; 2],
            species: vec![0, 0],
            is_wall: vec![false; 2],
            box_lo: [0.0; 3],
            box_hi: [0.01, 0.01, 0.02],
            periodic: [true, true, false],
        };
        let stress = vec![[-3e-6, -3e-6, -3e-6], [-6e-6, 0.0, -6e-6]];
        let spec = ProfileSpec::new(Axis::Z, 0.0, 0.016, 4);
        let p = pressure_profile(&snap, &stress, &spec, None).unwrap();
        let vb = 0.01 * 0.01 * 0.004;
        let want = [9e-6 / (3.0 * vb), 6e-6 / (3.0 * vb), 6e-6 / (3.0 * vb), 0.0];
        for (a, b) in p.iter().zip(want) {
            assert!((a - b).abs() < 1e-9 * b.abs().max(1.0), "{p:?} vs {want:?}");
        }
    }
}
