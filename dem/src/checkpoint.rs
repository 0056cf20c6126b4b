//! Checkpoint and restart of the full state, contact histories included.
//!
//! Format (version 1, little endian): the 16-byte magic `SEGFLOW-DEM-CKP1`, a `u32` version,
//! the payload (box, gravity, parameters, contact law, materials and pair table, motions,
//! planes, clock, particles, neighbour list with histories, plane histories, energy
//! accumulators; after a removal of particles, the tail of the stable-id table) and an
//! FNV-1a 64-bit checksum of the payload. Files are written to a
//! temporary file in the same directory, synced and renamed over the target, so an
//! interrupted write never leaves a damaged checkpoint. A run resumed from a checkpoint is
//! bitwise identical to an uninterrupted one (the derived state, cell grids and the parallel
//! partition, is recomputed deterministically).

use crate::boundary::SimBox;
use crate::contact::{ContactLaw, CoulombCap, NormalModel, PlasticMemory, RollingModel};
use crate::detection::grid::Grid;
use crate::detection::verlet::{self, PairList, Partition};
use crate::error::{DemError, Result};
use crate::material::{Material, MaterialTable, PairMaterial};
use crate::particles::{ParticleKind, Particles};
use crate::system::{Parameters, System, WallMass};
use crate::walls::{Motion, Plane};
use nalgebra::Vector3;
use std::io::Write;
use std::path::Path;

const MAGIC: &[u8; 16] = b"SEGFLOW-DEM-CKP1";
/// Current checkpoint format version.
pub const CHECKPOINT_VERSION: u32 = 1;

/// FNV-1a (64 bit) of `data`: the checksum of the engine's checkpoints, and of the case
/// framework's.
pub fn fnv1a(data: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in data {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

#[derive(Default)]
struct W(Vec<u8>);

impl W {
    fn u8(&mut self, v: u8) {
        self.0.push(v);
    }
    fn u16(&mut self, v: u16) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn i32(&mut self, v: i32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.0.extend_from_slice(&v.to_bits().to_le_bytes());
    }
    fn v3(&mut self, v: &Vector3<f64>) {
        for c in v.iter() {
            self.f64(*c);
        }
    }
    fn len(&mut self, n: usize) {
        self.u64(n as u64);
    }
    fn motion(&mut self, m: &Motion) {
        match *m {
            Motion::Fixed => self.u8(0),
            Motion::Rotation {
                origin,
                axis,
                angular_speed,
            } => {
                self.u8(1);
                self.v3(&origin);
                self.v3(&axis);
                self.f64(angular_speed);
            }
            Motion::Sinusoidal {
                direction,
                amplitude,
                frequency,
                phase,
            } => {
                self.u8(2);
                self.v3(&direction);
                self.f64(amplitude);
                self.f64(frequency);
                self.f64(phase);
            }
        }
    }
    fn plastic(&mut self, m: &PlasticMemory) {
        self.f64(m.alpha_max);
        self.f64(m.f_max);
        self.f64(m.alpha_p);
        self.f64(m.k_p);
    }
}

struct R<'a> {
    data: &'a [u8],
    pos: usize,
    path: &'a Path,
}

impl<'a> R<'a> {
    fn bad(&self, reason: impl Into<String>) -> DemError {
        DemError::BadCheckpoint {
            path: self.path.to_path_buf(),
            reason: reason.into(),
        }
    }
    fn take(&mut self, n: usize) -> Result<&'a [u8]> {
        if self.pos + n > self.data.len() {
            return Err(self.bad(format!("truncated at byte {}", self.pos)));
        }
        let s = &self.data[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }
    fn u8(&mut self) -> Result<u8> {
        Ok(self.take(1)?[0])
    }
    fn u16(&mut self) -> Result<u16> {
        Ok(u16::from_le_bytes(
            self.take(2)?.try_into().expect("2 bytes"),
        ))
    }
    fn u32(&mut self) -> Result<u32> {
        Ok(u32::from_le_bytes(
            self.take(4)?.try_into().expect("4 bytes"),
        ))
    }
    fn u64(&mut self) -> Result<u64> {
        Ok(u64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }
    fn i32(&mut self) -> Result<i32> {
        Ok(i32::from_le_bytes(
            self.take(4)?.try_into().expect("4 bytes"),
        ))
    }
    fn f64(&mut self) -> Result<f64> {
        Ok(f64::from_bits(self.u64()?))
    }
    fn v3(&mut self) -> Result<Vector3<f64>> {
        Ok(Vector3::new(self.f64()?, self.f64()?, self.f64()?))
    }
    /// A length prefix of `what`, whose elements take at least `bytes_each` bytes: a length
    /// the rest of the payload has no room for is refused before anything is allocated.
    fn len(&mut self, what: &str, bytes_each: usize) -> Result<usize> {
        let n = self.u64()?;
        let left = (self.data.len() - self.pos) as u64;
        if n.checked_mul(bytes_each.max(1) as u64)
            .is_none_or(|b| b > left)
        {
            return Err(self.bad(format!(
                "implausible length {n} of {what} at byte {} ({left} bytes left)",
                self.pos
            )));
        }
        Ok(n as usize)
    }
    fn bool(&mut self) -> Result<bool> {
        Ok(self.u8()? != 0)
    }
    fn motion(&mut self) -> Result<Motion> {
        Ok(match self.u8()? {
            0 => Motion::Fixed,
            1 => Motion::Rotation {
                origin: self.v3()?,
                axis: self.v3()?,
                angular_speed: self.f64()?,
            },
            2 => Motion::Sinusoidal {
                direction: self.v3()?,
                amplitude: self.f64()?,
                frequency: self.f64()?,
                phase: self.f64()?,
            },
            t => return Err(self.bad(format!("unknown motion tag {t}"))),
        })
    }
    fn plastic(&mut self) -> Result<PlasticMemory> {
        Ok(PlasticMemory {
            alpha_max: self.f64()?,
            f_max: self.f64()?,
            alpha_p: self.f64()?,
            k_p: self.f64()?,
        })
    }
    fn vec<T>(
        &mut self,
        what: &str,
        bytes_each: usize,
        mut f: impl FnMut(&mut Self) -> Result<T>,
    ) -> Result<Vec<T>> {
        let n = self.len(what, bytes_each)?;
        let mut v = Vec::with_capacity(n);
        for _ in 0..n {
            v.push(f(self)?);
        }
        Ok(v)
    }
}

fn material_fields(m: &Material) -> [f64; 8] {
    [
        m.youngs_modulus,
        m.poisson_ratio,
        m.density,
        m.friction,
        m.rolling_friction,
        m.yield_stress,
        m.damping,
        m.restitution,
    ]
}

fn pair_fields(p: &PairMaterial) -> [f64; 8] {
    [
        p.e_star,
        p.g_star,
        p.friction,
        p.rolling_friction,
        p.damping,
        p.restitution,
        p.beta,
        p.yield_pressure,
    ]
}

impl System {
    /// Serialises the full state into the checkpoint format.
    pub fn checkpoint_bytes(&self) -> Vec<u8> {
        let mut w = W::default();
        let s = &self.sbox;
        w.v3(&s.lo);
        w.v3(&s.hi);
        for k in 0..3 {
            w.u8(s.periodic[k] as u8);
        }
        w.v3(&self.gravity);
        let pa = &self.params;
        w.f64(pa.dt);
        w.f64(pa.skin);
        w.f64(pa.overlap_limit);
        w.u64(pa.reorder_interval);
        w.u8(match pa.wall_mass {
            WallMass::Infinite => 0,
            WallMass::Nominal => 1,
        });
        match self.law.normal {
            NormalModel::Elastic => w.u8(0),
            NormalModel::Plastic => w.u8(1),
            NormalModel::HertzRestitution => w.u8(2),
            NormalModel::Linear {
                stiffness,
                tangential_ratio,
            } => {
                w.u8(3);
                w.f64(stiffness);
                w.f64(tangential_ratio);
            }
        }
        w.u8(self.law.tangential_damping as u8);
        w.u8(match self.law.rolling {
            RollingModel::None => 0,
            RollingModel::ConstantTorque => 1,
        });
        w.u8(self.law.limit_force as u8);
        w.u8(match self.law.coulomb_cap {
            CoulombCap::Total => 0,
            CoulombCap::Spring => 1,
        });
        w.len(self.materials.len());
        for m in self.materials.materials() {
            material_fields(m).iter().for_each(|v| w.f64(*v));
        }
        for p in self.materials.pairs() {
            pair_fields(p).iter().for_each(|v| w.f64(*v));
        }
        w.len(self.motions.len());
        self.motions.iter().for_each(|m| w.motion(m));
        w.len(self.planes.len());
        for p in &self.planes {
            w.v3(&p.point);
            w.v3(&p.normal);
            w.u16(p.material);
            w.motion(&p.motion);
        }
        w.f64(self.time);
        w.u64(self.step);
        w.u64(self.n_builds);
        w.f64(self.wall_work);
        w.f64(self.initial_energy);
        let p = &self.p;
        w.len(p.len());
        for k in 0..p.len() {
            w.u64(p.id[k]);
            w.v3(&p.position[k]);
            w.v3(&p.velocity[k]);
            w.v3(&p.angular_velocity[k]);
            w.v3(&p.force[k]);
            w.v3(&p.torque[k]);
            w.f64(p.radius[k]);
            w.f64(p.mass[k]);
            w.f64(p.inertia[k]);
            w.f64(p.inv_contact_mass[k]);
            w.u16(p.material[k]);
            w.u32(p.species[k]);
            match p.kind[k] {
                ParticleKind::Free => w.u32(u32::MAX),
                ParticleKind::Wall { motion } => w.u32(motion),
            }
            w.v3(&p.reference_position[k]);
            p.image[k].iter().for_each(|c| w.i32(*c));
            w.u32(self.index_of_id[k]);
            w.v3(&self.ref_pos[k]);
        }
        let l = &self.list;
        w.len(l.len());
        for q in 0..l.len() {
            w.u32(l.i[q]);
            w.u32(l.j[q]);
            w.u8(l.shift[q]);
            w.v3(&l.spring[q]);
        }
        w.len(l.row_start.len());
        l.row_start.iter().for_each(|v| w.u32(*v));
        w.len(l.plastic.len());
        l.plastic.iter().for_each(|m| w.plastic(m));
        w.len(self.plane_spring.len());
        self.plane_spring.iter().for_each(|v| w.v3(v));
        w.len(self.plane_plastic.len());
        self.plane_plastic.iter().for_each(|m| w.plastic(m));
        // ids of removed particles: the id table is longer than the particle list; its
        // tail follows (absent when nothing was removed, so such files are unchanged)
        if self.index_of_id.len() > p.len() {
            w.len(self.index_of_id.len() - p.len());
            self.index_of_id[p.len()..].iter().for_each(|v| w.u32(*v));
        }
        let payload = w.0;
        let mut out = Vec::with_capacity(payload.len() + 32);
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&CHECKPOINT_VERSION.to_le_bytes());
        out.extend_from_slice(&payload);
        out.extend_from_slice(&fnv1a(&payload).to_le_bytes());
        out
    }

    /// Writes a checkpoint atomically (temporary file in the same directory, fsync, rename).
    pub fn write_checkpoint(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        let bytes = self.checkpoint_bytes();
        let io = |source| DemError::Io {
            action: "writing checkpoint",
            path: path.to_path_buf(),
            source,
        };
        let dir = path
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
        let mut f = std::fs::File::create(&tmp).map_err(io)?;
        f.write_all(&bytes).map_err(io)?;
        f.sync_all().map_err(io)?;
        drop(f);
        std::fs::rename(&tmp, path).map_err(io)?;
        Ok(())
    }

    /// Reads a checkpoint written by [`System::write_checkpoint`].
    pub fn read_checkpoint(path: impl AsRef<Path>) -> Result<System> {
        let path = path.as_ref();
        let data = std::fs::read(path).map_err(|source| DemError::Io {
            action: "reading checkpoint",
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_checkpoint_bytes(&data, path)
    }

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
        if version != CHECKPOINT_VERSION {
            return Err(bad(&format!(
                "format version {version}, this build reads {CHECKPOINT_VERSION}"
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
