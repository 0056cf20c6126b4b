//! `initial.from_data`: the periodic chute started from a LAMMPS/LIGGGHTS data file
//! (`write_data`) instead of the random placement and settling.
//!
//! - Atom types: `initial.species_types[k]` is the type of the case's k-th species (default
//!   1, 2, ...); the types in `initial.wall_types` are the rough base (frozen wall particles,
//!   as a LIGGGHTS `fix freeze` group, at rest whatever the file's velocities). An atom of any
//!   other type is an error.
//! - Each species' atoms must have its diameter and its material's density (relative 1e-6)
//!   and their number must be the species' `count`; base atoms keep their own diameters and
//!   take the base material.
//! - The box: x and y must be the case's `box.length` and `box.width` with the lower corner
//!   at the origin (the floor plane is `z = 0`); the height is the file's `zhi`, which must
//!   equal `box.height` when the case gives one.
//! - The flowing atoms keep the file's positions, velocities and spins, in file order (stable
//!   ids 0..N as in a placed run); gravity is tilted from the first step; `t = 0` is the
//!   file's state. The profile origin `z_0` is the mean top `z + r` of the base atoms (0
//!   without any), which for a placed base is `base.diameter`, as before.

use super::build::{Geometry, SetupError, Start, builder, tilted_gravity};
use super::case::{CaseError, ChuteCase, FromData, RawCase};
use crate::framework::casefile::Fields;
use dem::io::data::read_data;
use std::path::Path;
use toml::Spanned;

/// Relative tolerance of the diameter, density and box checks.
const REL: f64 = 1e-6;

/// `initial.from_data` with `species_types` and `wall_types`: types from 1, one per
/// species, no type both; no placement keys beside it, one realisation.
pub(super) fn resolve(
    f: &Fields<'_>,
    raw: &RawCase,
    n_species: usize,
) -> Result<Option<FromData>, CaseError> {
    let ini = &raw.initial;
    let Some(file) = &ini.from_data else {
        for (v, field) in [
            (&ini.species_types, "initial.species_types"),
            (&ini.wall_types, "initial.wall_types"),
        ] {
            if let Some(v) = v {
                return Err(f.err(
                    Some(v.span()),
                    field,
                    format!("{:?}", v.get_ref()),
                    "only together with initial.from_data",
                ));
            }
        }
        return Ok(None);
    };
    for (v, field) in [
        (&ini.packing, "initial.packing"),
        (&ini.settle_time, "initial.settle_time"),
    ] {
        if let Some(v) = v {
            return Err(f.err(
                Some(v.span()),
                field,
                v.get_ref(),
                "not with initial.from_data (the data file is the initial state: no \
                 placement, no settling)",
            ));
        }
    }
    if let Some(r) = &raw.run.replicas
        && *r.get_ref() != 1
    {
        return Err(f.err(
            Some(r.span()),
            "run.replicas",
            r.get_ref(),
            "1 with initial.from_data (every realisation would start from the same state)",
        ));
    }
    let types = |v: &Spanned<Vec<i64>>, field: &str| -> Result<Vec<u32>, CaseError> {
        v.get_ref()
            .iter()
            .map(|&t| {
                u32::try_from(t)
                    .ok()
                    .filter(|&t| t >= 1)
                    .ok_or_else(|| f.err(Some(v.span()), field, t, "atom types, integers >= 1"))
            })
            .collect()
    };
    let species_types = match &ini.species_types {
        None => (1..=n_species as u32).collect(),
        Some(v) => {
            let t = types(v, "initial.species_types")?;
            if t.len() != n_species {
                return Err(f.err(
                    Some(v.span()),
                    "initial.species_types",
                    format!("{} types", t.len()),
                    &format!("one atom type per species ({n_species})"),
                ));
            }
            t
        }
    };
    let wall_types = match &ini.wall_types {
        None => Vec::new(),
        Some(v) => types(v, "initial.wall_types")?,
    };
    let spans = [&ini.species_types, &ini.wall_types]
        .into_iter()
        .flatten()
        .map(|v| v.span())
        .next_back()
        .unwrap_or(file.span());
    let mut seen = std::collections::BTreeSet::new();
    for &t in species_types.iter().chain(&wall_types) {
        if !seen.insert(t) {
            return Err(f.err(
                Some(spans),
                "initial.species_types / initial.wall_types",
                t,
                "each atom type once (one species, or the base)",
            ));
        }
    }
    let dir = f.path.parent().unwrap_or(Path::new(""));
    Ok(Some(FromData {
        path: dir.join(file.get_ref()),
        species_types,
        wall_types,
    }))
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs())
}

/// Builds the tilted chute at `t = 0` from the data file of `fd`.
pub fn build_from_data(
    case: &ChuteCase,
    fd: &FromData,
) -> Result<(dem::System, Geometry), SetupError> {
    let data = read_data(&fd.path).map_err(|e| SetupError::FromData(e.to_string()))?;
    let file = fd.path.display();
    let fail = |m: String| SetupError::FromData(format!("{file}: {m}"));
    // The box.
    for (k, (want, field)) in [(case.length, "box.length"), (case.width, "box.width")]
        .into_iter()
        .enumerate()
    {
        let axis = ["x", "y"][k];
        if data.lo[k] != 0.0 || !close(data.hi[k], want, 1e-9) {
            return Err(fail(format!(
                "the box is {} {} along {axis}, the case's {field} is 0 {want} (the box must \
                 agree: change {field} or the file)",
                data.lo[k], data.hi[k]
            )));
        }
    }
    if data.lo[2] != 0.0 {
        return Err(fail(format!(
            "zlo = {}: the chute's floor is z = 0 (allowed: zlo = 0)",
            data.lo[2]
        )));
    }
    let box_height = data.hi[2];
    if let Some(h) = case.box_height
        && !close(h, box_height, 1e-9)
    {
        return Err(fail(format!(
            "zhi = {box_height}, the case's box.height is {h} (leave box.height out to take \
             the file's, or make them agree)"
        )));
    }
    // The atoms.
    let mut flowing: Vec<Start> = Vec::with_capacity(data.atoms.len());
    let mut base: Vec<([f64; 3], f64)> = Vec::new();
    let mut counts = vec![0usize; case.species.len()];
    for a in &data.atoms {
        if fd.wall_types.contains(&a.atom_type) {
            base.push((a.position, a.diameter));
            continue;
        }
        let Some(s) = fd.species_types.iter().position(|&t| t == a.atom_type) else {
            return Err(fail(format!(
                "atom {} has type {}, which is neither a species type ({}) nor a wall type \
                 ({}) (initial.species_types, initial.wall_types)",
                a.id,
                a.atom_type,
                list(&fd.species_types),
                list(&fd.wall_types)
            )));
        };
        let sp = &case.species[s];
        if !close(a.diameter, sp.diameter, REL) {
            return Err(fail(format!(
                "atom {} (type {}) has diameter {} m, species `{}` has {} m",
                a.id, a.atom_type, a.diameter, sp.name, sp.diameter
            )));
        }
        let rho = case.materials[sp.material].density;
        if !close(a.density, rho, REL) {
            return Err(fail(format!(
                "atom {} (type {}) has density {} kg/m^3, the material `{}` of species `{}` \
                 has {rho} kg/m^3",
                a.id, a.atom_type, a.density, case.materials[sp.material].name, sp.name
            )));
        }
        counts[s] += 1;
        flowing.push((a.position, a.velocity, a.angular_velocity, s as u32));
    }
    for (s, sp) in case.species.iter().enumerate() {
        if counts[s] != sp.count {
            return Err(fail(format!(
                "{} atoms of type {}, species `{}` has count {} (the counts must agree)",
                counts[s], fd.species_types[s], sp.name, sp.count
            )));
        }
    }
    let z0 = if base.is_empty() {
        0.0
    } else {
        base.iter().map(|(p, d)| p[2] + 0.5 * d).sum::<f64>() / base.len() as f64
    };
    let top = flowing.iter().map(|f| f.0[2]).fold(z0, f64::max);
    let geo = Geometry {
        z0,
        z_place_lo: z0,
        z_place_hi: top,
        box_height,
        base_count: base.len(),
    };
    let sys = builder(case, &geo, &base, &flowing, tilted_gravity(case))?.build()?;
    Ok((sys, geo))
}

fn list(t: &[u32]) -> String {
    if t.is_empty() {
        "none".into()
    } else {
        t.iter().map(u32::to_string).collect::<Vec<_>>().join(", ")
    }
}
