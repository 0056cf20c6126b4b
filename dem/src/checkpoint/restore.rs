//! Reading a checkpoint back, and the checks of the restored state.

use super::codec::R;
use super::{CHECKPOINT_VERSION, CHECKPOINT_VERSION_MESH, MAGIC, fnv1a};
use crate::boundary::SimBox;
use crate::contact::{ContactLaw, CoulombCap, NormalModel, RollingModel};
use crate::detection::grid::Grid;
use crate::detection::verlet::{self, PairList, Partition};
use crate::error::{DemError, Result};
use crate::material::{Material, MaterialTable, PairMaterial};
use crate::particles::{ParticleKind, Particles};
use crate::system::{Parameters, System, WallMass};
use crate::walls::Plane;
use std::path::Path;

impl System {
    /// Restores a system from checkpoint bytes; `path` only names the source in errors.
    pub fn from_checkpoint_bytes(data: &[u8], path: &Path) -> Result<System> {
        let bad = |reason: &str| DemError::BadCheckpoint {
            path: path.to_path_buf(),
            reason: reason.to_string(),
        };
        if data.len() < 28 || &data[..16] != MAGIC {
            return Err(bad("not a segflow DEM checkpoint (bad magic)"));
        }
        let version = u32::from_le_bytes(data[16..20].try_into().expect("4 bytes"));
        if version != CHECKPOINT_VERSION && version != CHECKPOINT_VERSION_MESH {
            return Err(bad(&format!(
                "format version {version}, this build reads {CHECKPOINT_VERSION} and \
                 {CHECKPOINT_VERSION_MESH}"
            )));
        }
        let payload = &data[20..data.len() - 8];
        let sum = u64::from_le_bytes(data[data.len() - 8..].try_into().expect("8 bytes"));
        if fnv1a(payload) != sum {
            return Err(bad("checksum mismatch (damaged file)"));
        }
        let mut r = R {
            data: payload,
            pos: 0,
            path,
        };
        let lo = r.v3()?;
        let hi = r.v3()?;
        let periodic = [r.bool()?, r.bool()?, r.bool()?];
        let sbox = SimBox { lo, hi, periodic };
        let gravity = r.v3()?;
        let dt = r.f64()?;
        let skin = r.f64()?;
        let overlap_limit = r.f64()?;
        let reorder_interval = r.u64()?;
        let wall_mass = if r.u8()? == 0 {
            WallMass::Infinite
        } else {
            WallMass::Nominal
        };
        let normal = match r.u8()? {
            0 => NormalModel::Elastic,
            1 => NormalModel::Plastic,
            2 => NormalModel::HertzRestitution,
            3 => NormalModel::Linear {
                stiffness: r.f64()?,
                tangential_ratio: r.f64()?,
            },
            t => return Err(r.bad(format!("unknown normal model tag {t}"))),
        };
        let tangential_damping = r.bool()?;
        let rolling = if r.u8()? == 0 {
            RollingModel::None
        } else {
            RollingModel::ConstantTorque
        };
        let limit_force = r.bool()?;
        let coulomb_cap = if r.u8()? == 0 {
            CoulombCap::Total
        } else {
            CoulombCap::Spring
        };
        let law = ContactLaw {
            normal,
            tangential_damping,
            rolling,
            limit_force,
            coulomb_cap,
        };
        let nm = r.len("materials", 64)?;
        let mut mats = Vec::with_capacity(nm);
        for _ in 0..nm {
            let f: Vec<f64> = (0..8).map(|_| r.f64()).collect::<Result<_>>()?;
            mats.push(Material {
                youngs_modulus: f[0],
                poisson_ratio: f[1],
                density: f[2],
                friction: f[3],
                rolling_friction: f[4],
                yield_stress: f[5],
                damping: f[6],
                restitution: f[7],
            });
        }
        if nm.saturating_mul(nm).saturating_mul(64) > payload.len() - r.pos {
            return Err(r.bad(format!(
                "implausible number of materials {nm}: no room for {nm}^2 pair tables"
            )));
        }
        let mut pairs = Vec::with_capacity(nm * nm);
        for _ in 0..nm * nm {
            let f: Vec<f64> = (0..8).map(|_| r.f64()).collect::<Result<_>>()?;
            pairs.push(
                PairMaterial {
                    e_star: f[0],
                    g_star: f[1],
                    friction: f[2],
                    rolling_friction: f[3],
                    damping: f[4],
                    restitution: f[5],
                    beta: f[6],
                    yield_pressure: f[7],
                    tangential_damping_ratio: 0.0,
                }
                .with_derived(),
            );
        }
        let motions = r.vec("motions", 1, |r| r.motion())?;
        let planes = r.vec("planes", 51, |r| {
            Ok(Plane {
                point: r.v3()?,
                normal: r.v3()?,
                material: r.u16()?,
                motion: r.motion()?,
            })
        })?;
        let time = r.f64()?;
        let step = r.u64()?;
        let n_builds = r.u64()?;
        let wall_work = r.f64()?;
        let initial_energy = r.f64()?;
        let n = r.len("particles", 8 + 24 * 5 + 32 + 2 + 4 + 4 + 24 + 12 + 4 + 24)?;
        let mut p = Particles::default();
        let mut index_of_id = Vec::with_capacity(n);
        let mut ref_pos = Vec::with_capacity(n);
        for _ in 0..n {
            p.id.push(r.u64()?);
            p.position.push(r.v3()?);
            p.velocity.push(r.v3()?);
            p.angular_velocity.push(r.v3()?);
            p.force.push(r.v3()?);
            p.torque.push(r.v3()?);
            p.radius.push(r.f64()?);
            p.mass.push(r.f64()?);
            p.inertia.push(r.f64()?);
            p.inv_contact_mass.push(r.f64()?);
            p.material.push(r.u16()?);
            p.species.push(r.u32()?);
            let m = r.u32()?;
            p.kind.push(if m == u32::MAX {
                ParticleKind::Free
            } else {
                ParticleKind::Wall { motion: m }
            });
            p.reference_position.push(r.v3()?);
            p.image.push([r.i32()?, r.i32()?, r.i32()?]);
            index_of_id.push(r.u32()?);
            ref_pos.push(r.v3()?);
        }
        let m = r.len("pairs", 33)?;
        let mut list = PairList {
            i: Vec::with_capacity(m),
            j: Vec::with_capacity(m),
            shift: Vec::with_capacity(m),
            spring: Vec::with_capacity(m),
            ..Default::default()
        };
        for _ in 0..m {
            list.i.push(r.u32()?);
            list.j.push(r.u32()?);
            list.shift.push(r.u8()?);
            list.spring.push(r.v3()?);
        }
        list.row_start = r.vec("row starts", 4, |r| r.u32())?;
        list.plastic = r.vec("plastic memory", 32, |r| r.plastic())?;
        let plane_spring = r.vec("plane springs", 24, |r| r.v3())?;
        let plane_plastic = r.vec("plane plastic memory", 32, |r| r.plastic())?;
        let (meshes, mesh_contacts) = if version == CHECKPOINT_VERSION_MESH {
            super::mesh::restore(&mut r, n, nm)?
        } else {
            (Vec::new(), vec![Vec::new(); n])
        };
        if r.pos != payload.len() {
            let tail = r.vec("removed-id table", 4, |r| r.u32())?;
            index_of_id.extend(tail);
        }
        if r.pos != payload.len() {
            return Err(bad("trailing data"));
        }
        if list.row_start.len() != n + 1 || plane_spring.len() != n * planes.len() {
            return Err(bad("inconsistent array lengths"));
        }
        check_restored(
            &Restored {
                sbox: &sbox,
                dt,
                skin,
                n_materials: nm,
                n_motions: motions.len(),
                planes: &planes,
                p: &p,
                list: &list,
                index_of_id: &index_of_id,
                plane_plastic: plane_plastic.len(),
            },
            path,
        )?;
        let grid = Grid::new(&sbox, &p.radius, skin);
        let n_free = p.free_count();
        Ok(System {
            p,
            materials: MaterialTable::from_parts(mats, pairs),
            law,
            sbox,
            gravity,
            planes,
            motions,
            params: Parameters {
                dt,
                skin,
                overlap_limit,
                reorder_interval,
                wall_mass,
            },
            time,
            step,
            list,
            ref_pos,
            plane_spring,
            plane_plastic,
            meshes,
            mesh_contacts,
            index_of_id,
            n_builds,
            wall_work,
            initial_energy,
            grid,
            partition: Partition::default(),
            shifts: verlet::shift_table(&sbox),
            cross_buf: Vec::new(),
            block_work: Vec::new(),
            n_free,
            // not part of the state: results do not depend on it
            grain: crate::system::DEFAULT_PARALLEL_GRAIN,
            stop_after_drift: false,
            work_mask: Vec::new(),
            stage_times: Default::default(),
            contact_weight: crate::system::DEFAULT_CONTACT_WEIGHT,
        })
    }
}

/// The parts of a restored state that later steps index with or divide by.
struct Restored<'a> {
    sbox: &'a SimBox,
    dt: f64,
    skin: f64,
    n_materials: usize,
    n_motions: usize,
    planes: &'a [Plane],
    p: &'a Particles,
    list: &'a PairList,
    index_of_id: &'a [u32],
    plane_plastic: usize,
}

/// Checks a restored state whose checksum matched (a file written by another program, or
/// edited and re-summed, can still hold anything): every index in range, box, time step,
/// radii and masses finite and positive. The first violation is named.
fn check_restored(s: &Restored<'_>, path: &Path) -> Result<()> {
    let bad = |reason: String| DemError::BadCheckpoint {
        path: path.to_path_buf(),
        reason,
    };
    let n = s.p.len();
    for k in 0..3 {
        let (lo, hi) = (s.sbox.lo[k], s.sbox.hi[k]);
        if !(lo.is_finite() && hi.is_finite() && hi > lo) {
            return Err(bad(format!(
                "box axis {k}: [{lo}, {hi}] is not a finite interval"
            )));
        }
    }
    if !(s.dt.is_finite() && s.dt > 0.0) {
        return Err(bad(format!("time step {} (allowed: finite, > 0)", s.dt)));
    }
    if !(s.skin.is_finite() && s.skin >= 0.0) {
        return Err(bad(format!("skin {} (allowed: finite, >= 0)", s.skin)));
    }
    for (q, pl) in s.planes.iter().enumerate() {
        if usize::from(pl.material) >= s.n_materials {
            return Err(bad(format!(
                "plane {q}: material {} of {} materials",
                pl.material, s.n_materials
            )));
        }
    }
    let p = s.p;
    for k in 0..n {
        let (r, m) = (p.radius[k], p.mass[k]);
        if !(r.is_finite() && r > 0.0 && m.is_finite() && m > 0.0) {
            return Err(bad(format!(
                "particle {k}: radius {r}, mass {m} (allowed: finite, > 0)"
            )));
        }
        if !(0..3).all(|a| p.position[k][a].is_finite() && p.velocity[k][a].is_finite()) {
            return Err(bad(format!(
                "particle {k}: position or velocity not finite"
            )));
        }
        if usize::from(p.material[k]) >= s.n_materials {
            return Err(bad(format!(
                "particle {k}: material {} of {} materials",
                p.material[k], s.n_materials
            )));
        }
        if let ParticleKind::Wall { motion } = p.kind[k]
            && motion as usize >= s.n_motions
        {
            return Err(bad(format!(
                "particle {k}: motion {motion} of {} motions",
                s.n_motions
            )));
        }
        let id = p.id[k] as usize;
        if s.index_of_id.get(id).is_none_or(|&e| e as usize != k) {
            return Err(bad(format!(
                "particle {k}: stable id {id} is not mapped to it ({} ids)",
                s.index_of_id.len()
            )));
        }
    }
    let live = s
        .index_of_id
        .iter()
        .filter(|&&e| e != crate::system::REMOVED_ID)
        .count();
    if live != n
        || s.index_of_id
            .iter()
            .any(|&e| e != crate::system::REMOVED_ID && e as usize >= n)
    {
        return Err(bad(format!(
            "id table maps {live} ids for {n} particles (or an index out of range)"
        )));
    }
    let l = s.list;
    for q in 0..l.len() {
        if l.i[q] as usize >= n || l.j[q] as usize >= n || l.shift[q] >= 27 {
            return Err(bad(format!(
                "contact pair {q}: ({}, {}) shift {} with {n} particles",
                l.i[q], l.j[q], l.shift[q]
            )));
        }
    }
    let rows_ok = l.row_start.first() == Some(&0)
        && l.row_start.windows(2).all(|w| w[0] <= w[1])
        && l.row_start.last().is_some_and(|&e| e as usize == l.len());
    if !rows_ok {
        return Err(bad(
            "contact-pair row starts are not a partition of the pairs".into(),
        ));
    }
    if !(l.plastic.is_empty() || l.plastic.len() == l.len()) {
        return Err(bad(format!(
            "{} plastic memories for {} contact pairs",
            l.plastic.len(),
            l.len()
        )));
    }
    if !(s.plane_plastic == 0 || s.plane_plastic == n * s.planes.len()) {
        return Err(bad(format!(
            "{} plane plastic memories for {n} particles and {} planes",
            s.plane_plastic,
            s.planes.len()
        )));
    }
    Ok(())
}
