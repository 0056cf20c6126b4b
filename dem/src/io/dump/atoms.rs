//! The `ITEM: ATOMS` header (columns found by name) and the atom lines of one snapshot.

use super::parse::{FrameHeader, Lines, parse_f64, short};
use super::{DumpError, DumpFrame, ReadOptions};
use std::path::Path;

/// Where each quantity is in an atom line.
pub(super) struct Columns {
    id: usize,
    atom_type: usize,
    /// Per axis: the column and whether it is scaled (`xs`); `None`: not in the dump.
    position: [Option<(usize, bool)>; 3],
    velocity: [usize; 3],
    /// The radius (or diameter, `true`) column.
    radius: Option<(usize, bool)>,
    omega: Option<[usize; 3]>,
    force: Option<[usize; 3]>,
}

impl Columns {
    pub(super) fn find(columns: &[String], path: &Path, line: usize) -> Result<Self, DumpError> {
        let find = |names: &[&str]| {
            names
                .iter()
                .find_map(|n| columns.iter().position(|c| c == n))
        };
        let missing = |column: &'static str| DumpError::MissingColumn {
            path: path.to_path_buf(),
            line,
            column,
            found: columns.join(" "),
        };
        let id = find(&["id"]).ok_or_else(|| missing("id"))?;
        let atom_type = find(&["type"]).ok_or_else(|| missing("type"))?;
        // Position columns: plain, unwrapped, or scaled; an axis may be absent (LIGGGHTS'
        // averaging output has `id type z vx vy vz`), but not all three.
        let mut position = [None; 3];
        for (a, (plain, unwrapped, sc)) in [("x", "xu", "xs"), ("y", "yu", "ys"), ("z", "zu", "zs")]
            .into_iter()
            .enumerate()
        {
            position[a] = if let Some(c) = find(&[plain, unwrapped]) {
                Some((c, false))
            } else {
                find(&[sc]).map(|c| (c, true))
            };
        }
        if position.iter().all(Option::is_none) {
            return Err(missing("a position (x y z, xu yu zu or xs ys zs)"));
        }
        let velocity = [
            find(&["vx"]).ok_or_else(|| missing("vx"))?,
            find(&["vy"]).ok_or_else(|| missing("vy"))?,
            find(&["vz"]).ok_or_else(|| missing("vz"))?,
        ];
        let radius = match (find(&["radius"]), find(&["diameter"])) {
            (Some(c), _) => Some((c, false)),
            (None, Some(c)) => Some((c, true)),
            (None, None) => None,
        };
        let omega = match (find(&["omegax"]), find(&["omegay"]), find(&["omegaz"])) {
            (Some(a), Some(b), Some(c)) => Some([a, b, c]),
            _ => None,
        };
        // Forces: all three or none (a lone `fz` is a dump the user cut short).
        let force = match (find(&["fx"]), find(&["fy"]), find(&["fz"])) {
            (Some(a), Some(b), Some(c)) => Some([a, b, c]),
            (None, None, None) => None,
            (a, b, _) => {
                return Err(missing(if a.is_none() {
                    "fx (fy or fz is present: forces need all three)"
                } else if b.is_none() {
                    "fy (fx or fz is present: forces need all three)"
                } else {
                    "fz (fx or fy is present: forces need all three)"
                }));
            }
        };
        Ok(Self {
            id,
            atom_type,
            position,
            velocity,
            radius,
            omega,
            force,
        })
    }
}

pub(super) fn read_atoms(
    ln: &mut Lines<'_>,
    line: usize,
    time: Option<f64>,
    h: &FrameHeader,
    columns: Vec<String>,
    cols: &Columns,
    opts: &ReadOptions,
) -> Result<DumpFrame, DumpError> {
    let (natoms, timestep) = (h.natoms, h.timestep);
    let ncols = columns.len();
    let box_max = (0..3)
        .map(|a| h.box_hi[a] - h.box_lo[a])
        .fold(0.0, f64::max);
    let mut f = DumpFrame {
        source: ln.path.to_path_buf(),
        line,
        timestep,
        time,
        box_lo: h.box_lo,
        box_hi: h.box_hi,
        periodic: h.periodic,
        has_position: cols.position.map(|p| p.is_some()),
        radius_column: cols.radius.map(|(c, _)| columns[c].clone()),
        id: Vec::with_capacity(natoms),
        atom_type: Vec::with_capacity(natoms),
        position: Vec::with_capacity(natoms),
        velocity: Vec::with_capacity(natoms),
        angular_velocity: Vec::with_capacity(natoms),
        radius: Vec::with_capacity(natoms),
        force: cols.force.map(|_| Vec::with_capacity(natoms)),
        columns: Vec::new(),
    };
    let mut vals: Vec<&str> = Vec::with_capacity(ncols);
    for n_read in 0..natoms {
        let Some((k, l)) = ln.next() else {
            return Err(ln.err(
                ln.last + 1,
                format!(
                    "unexpected end of file after {n_read} of {natoms} atoms (timestep {timestep})"
                ),
            ));
        };
        vals.clear();
        vals.extend(l.split_ascii_whitespace());
        if vals.len() != ncols {
            return Err(ln.err(
                k,
                format!(
                    "atom line has {} values, the ITEM: ATOMS header names {} columns{}",
                    vals.len(),
                    ncols,
                    if l.starts_with("ITEM:") {
                        " (fewer atoms than NUMBER OF ATOMS?)"
                    } else {
                        ""
                    }
                ),
            ));
        }
        let num = |c: usize| -> Result<f64, DumpError> { parse_f64(vals[c], ln, k, &columns[c]) };
        let id: u64 = vals[cols.id].parse().map_err(|_| {
            ln.err(
                k,
                format!(
                    "id `{}` is not a non-negative integer",
                    short(vals[cols.id])
                ),
            )
        })?;
        let ty: u32 = vals[cols.atom_type]
            .parse()
            .ok()
            .filter(|&t| t >= 1)
            .ok_or_else(|| {
                ln.err(
                    k,
                    format!(
                        "type `{}` is not an integer >= 1",
                        short(vals[cols.atom_type])
                    ),
                )
            })?;
        let mut p = [0.0; 3];
        for (a, pa) in p.iter_mut().enumerate() {
            *pa = match cols.position[a] {
                Some((c, false)) => num(c)?,
                Some((c, true)) => h.box_lo[a] + num(c)? * (h.box_hi[a] - h.box_lo[a]),
                // Not in the dump: the box mid-plane (see `DumpFrame::has_position`).
                None => 0.5 * (h.box_lo[a] + h.box_hi[a]),
            };
        }
        let v = [
            num(cols.velocity[0])?,
            num(cols.velocity[1])?,
            num(cols.velocity[2])?,
        ];
        let (r, what) = match cols.radius {
            Some((c, is_diameter)) => {
                let x = num(c)?;
                if x.is_nan() || x <= 0.0 {
                    return Err(ln.err(k, format!("{} = {} (allowed: > 0)", columns[c], vals[c])));
                }
                (
                    if is_diameter { 0.5 * x } else { x },
                    format!("{} = {}", columns[c], vals[c]),
                )
            }
            None => match opts.radius_of_type.get(&ty) {
                Some(&r) => (r, format!("the radius {r} m of type {ty}")),
                None => {
                    return Err(DumpError::NoRadius {
                        path: ln.path.to_path_buf(),
                        line: k,
                        atom_type: ty,
                        known: opts
                            .radius_of_type
                            .keys()
                            .map(u32::to_string)
                            .collect::<Vec<_>>()
                            .join(", "),
                    });
                }
            },
        };
        // A sphere larger than the whole box is no particle of it (and its periodic images
        // would be counted without end).
        if r > box_max {
            return Err(ln.err(
                k,
                format!(
                    "{what} is larger than the box ({box_max} m) (allowed: a radius up to the \
                     largest box length)"
                ),
            ));
        }
        let w = match cols.omega {
            Some(oc) => [num(oc[0])?, num(oc[1])?, num(oc[2])?],
            None => [0.0; 3],
        };
        if let (Some(fc), Some(force)) = (cols.force, f.force.as_mut()) {
            force.push([num(fc[0])?, num(fc[1])?, num(fc[2])?]);
        }
        f.id.push(id);
        f.atom_type.push(ty);
        f.position.push(p);
        f.velocity.push(v);
        f.angular_velocity.push(w);
        f.radius.push(r);
    }
    f.columns = columns;
    Ok(f)
}
