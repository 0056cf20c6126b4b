//! Checkpoint and restart of a [`DpdSystem`].
//!
//! Format (version 1, little endian): the 16-byte magic `SEGFLOW-DPD-CKP1`, a `u32` version,
//! the payload and an FNV-1a 64-bit checksum of the payload ([`crate::checkpoint::fnv1a`]).
//! The payload holds everything the next step reads: box, repulsion table, thermostat and
//! integrator constants, seed, cell-list density limit, the Coulomb interaction, the beads
//! (type, charge, position, velocity and the force of the last step: the integrator's first
//! half step uses it, and it depends on the predicted velocities, which are not stored), the
//! clock, the observables of the last step and the temperature guard with its running window.
//! The derived state (cell list, the list of charged beads, the thermostat prefactors) is
//! recomputed the same way as at set-up, so a restored system continues bitwise as the
//! uninterrupted one would.

use super::DpdError;
use super::cells::CellList;
use super::coulomb::Coulomb;
use super::forces::Thermostat;
use super::system::{DpdSystem, RC, TemperatureGuard};
use crate::checkpoint::fnv1a;
use nalgebra::Vector3;
use std::path::Path;

const MAGIC: &[u8; 16] = b"SEGFLOW-DPD-CKP1";
/// Current DPD checkpoint format version.
pub const CHECKPOINT_VERSION: u32 = 1;

#[derive(Default)]
struct W(Vec<u8>);

impl W {
    fn u8(&mut self, v: u8) {
        self.0.push(v);
    }
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.u64(v.to_bits());
    }
    fn v3(&mut self, v: &Vector3<f64>) {
        v.iter().for_each(|c| self.f64(*c));
    }
}

struct R<'a> {
    data: &'a [u8],
    at: usize,
}

impl R<'_> {
    fn take(&mut self, n: usize, what: &str) -> Result<&[u8], String> {
        if self.data.len() - self.at < n {
            return Err(format!("truncated in {what} (byte {})", self.at));
        }
        let s = &self.data[self.at..self.at + n];
        self.at += n;
        Ok(s)
    }
    fn u8(&mut self, what: &str) -> Result<u8, String> {
        Ok(self.take(1, what)?[0])
    }
    fn u64(&mut self, what: &str) -> Result<u64, String> {
        Ok(u64::from_le_bytes(
            self.take(8, what)?.try_into().expect("8 bytes"),
        ))
    }
    fn f64(&mut self, what: &str) -> Result<f64, String> {
        Ok(f64::from_bits(self.u64(what)?))
    }
    fn v3(&mut self, what: &str) -> Result<Vector3<f64>, String> {
        Ok(Vector3::new(
            self.f64(what)?,
            self.f64(what)?,
            self.f64(what)?,
        ))
    }
    /// A count of items of `size` bytes each that must fit in what is left.
    fn count(&mut self, size: usize, what: &str) -> Result<usize, String> {
        let n = self.u64(what)?;
        let left = (self.data.len() - self.at) as u64;
        if n.checked_mul(size as u64).is_none_or(|b| b > left) {
            return Err(format!("{what} = {n}: more than the {left} bytes left"));
        }
        Ok(n as usize)
    }
    fn flag(&mut self, what: &str) -> Result<bool, String> {
        match self.u8(what)? {
            0 => Ok(false),
            1 => Ok(true),
            b => Err(format!("{what}: flag byte {b}, not 0 or 1")),
        }
    }
}

impl DpdSystem {
    /// The full state as bytes (see the module documentation of [`super::checkpoint`]).
    pub fn checkpoint_bytes(&self) -> Vec<u8> {
        let mut w = W::default();
        w.v3(&self.lengths);
        w.u64(self.nt as u64);
        self.a.iter().for_each(|&x| w.f64(x));
        w.f64(self.thermostat.sigma);
        w.f64(self.kt);
        w.f64(self.dt);
        w.f64(self.lambda);
        w.u64(self.seed);
        w.f64(self.max_density);
        match &self.coulomb {
            None => w.u8(0),
            Some((c, ld)) => {
                w.u8(1);
                w.f64(c.prefactor);
                w.f64(*ld);
                w.f64(c.cutoff);
            }
        }
        w.u64(self.pos.len() as u64);
        let beads = self.ty.iter().zip(&self.charge).zip(&self.pos);
        for (((t, q), x), (v, f)) in beads.zip(self.vel.iter().zip(&self.force)) {
            w.u64(*t as u64);
            w.f64(*q);
            w.v3(x);
            w.v3(v);
            w.v3(f);
        }
        w.u64(self.step);
        w.f64(self.virial);
        w.f64(self.energy);
        match &self.guard {
            None => w.u8(0),
            Some(g) => {
                w.u8(1);
                w.f64(g.tolerance);
                w.u64(g.window);
                w.u64(g.skip);
            }
        }
        w.f64(self.guard_sum);
        w.u64(self.guard_count);
        w.u64(self.guard_windows);
        let payload = w.0;
        let mut out = Vec::with_capacity(16 + 4 + payload.len() + 8);
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&CHECKPOINT_VERSION.to_le_bytes());
        out.extend_from_slice(&payload);
        out.extend_from_slice(&fnv1a(&payload).to_le_bytes());
        out
    }

    /// Writes the checkpoint to `path` atomically (temporary file, renamed).
    pub fn write_checkpoint(&self, path: &Path) -> std::io::Result<()> {
        crate::io::write_atomic(path, &self.checkpoint_bytes())
    }

    /// Restores a system from [`DpdSystem::checkpoint_bytes`]; `path` names the file in errors.
    pub fn from_checkpoint_bytes(data: &[u8], path: &Path) -> Result<DpdSystem, DpdError> {
        decode(data).map_err(|reason| DpdError::Checkpoint {
            path: path.to_path_buf(),
            reason,
        })
    }
}

fn decode(data: &[u8]) -> Result<DpdSystem, String> {
    if data.len() < 16 + 4 + 8 || &data[..16] != MAGIC {
        return Err("not a DPD checkpoint (magic SEGFLOW-DPD-CKP1 missing)".into());
    }
    let version = u32::from_le_bytes(data[16..20].try_into().expect("4 bytes"));
    if version != CHECKPOINT_VERSION {
        return Err(format!(
            "DPD checkpoint format version {version}, this build reads {CHECKPOINT_VERSION}"
        ));
    }
    let (payload, sum) = data[20..].split_at(data.len() - 20 - 8);
    if fnv1a(payload).to_le_bytes() != sum {
        return Err("checksum mismatch: the DPD state is damaged".into());
    }
    let mut r = R {
        data: payload,
        at: 0,
    };
    let lengths = r.v3("box lengths")?;
    if !(0..3).all(|k| lengths[k].is_finite() && lengths[k] >= 2.0 * RC) {
        return Err(format!("box lengths {lengths:?}: each >= 2"));
    }
    let nt = r.count(8, "bead types")?;
    let nt2 = nt
        .checked_mul(nt)
        .filter(|&x| x * 8 <= payload.len())
        .ok_or_else(|| format!("bead types = {nt}: table larger than the file"))?;
    let a = (0..nt2)
        .map(|_| r.f64("repulsion"))
        .collect::<Result<Vec<_>, _>>()?;
    let sigma = r.f64("sigma")?;
    let kt = r.f64("kT")?;
    let dt = r.f64("time step")?;
    let lambda = r.f64("lambda")?;
    let seed = r.u64("seed")?;
    let max_density = r.f64("max_density")?;
    if !(kt > 0.0 && dt > 0.0 && sigma >= 0.0 && max_density > 0.0 && max_density.is_finite()) {
        return Err(format!(
            "constants kT {kt}, dt {dt}, sigma {sigma}, max_density {max_density} out of range"
        ));
    }
    let coulomb = if r.flag("coulomb")? {
        let prefactor = r.f64("coulomb prefactor")?;
        let ld = r.f64("coulomb Debye length")?;
        let cutoff = r.f64("coulomb cut-off")?;
        let c = Coulomb::screened(prefactor, ld, cutoff);
        c.validate(&lengths).map_err(|e| e.to_string())?;
        Some((c, ld))
    } else {
        None
    };
    let n = r.count(8 + 8 + 3 * 3 * 8, "beads")?;
    if n < 2 {
        return Err(format!("beads = {n}: at least 2"));
    }
    let (mut ty, mut charge) = (Vec::with_capacity(n), Vec::with_capacity(n));
    let (mut pos, mut vel, mut force) = (
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
    );
    for i in 0..n {
        let t = r.u64("bead type")?;
        if t >= nt as u64 {
            return Err(format!("bead {i} has type {t}, {nt} types"));
        }
        ty.push(t as usize);
        charge.push(r.f64("charge")?);
        let p = r.v3("position")?;
        if !(0..3).all(|k| p[k] >= 0.0 && p[k] < lengths[k]) {
            return Err(format!("bead {i} at {p:?}: outside the box"));
        }
        pos.push(p);
        vel.push(r.v3("velocity")?);
        force.push(r.v3("force")?);
    }
    let charged: Vec<usize> = (0..n).filter(|&i| charge[i] != 0.0).collect();
    if !charged.is_empty() && coulomb.is_none() {
        return Err("charged beads without a Coulomb interaction".into());
    }
    let step = r.u64("step")?;
    let virial = r.f64("virial")?;
    let energy = r.f64("energy")?;
    let guard = if r.flag("temperature guard")? {
        let g = TemperatureGuard {
            tolerance: r.f64("guard tolerance")?,
            window: r.u64("guard window")?,
            skip: r.u64("guard skip")?,
        };
        if !(g.tolerance.is_finite() && g.tolerance > 0.0 && g.window > 0) {
            return Err(format!("temperature guard {g:?} out of range"));
        }
        Some(g)
    } else {
        None
    };
    let guard_sum = r.f64("guard sum")?;
    let guard_count = r.u64("guard count")?;
    let guard_windows = r.u64("guard windows")?;
    if r.at != payload.len() {
        return Err(format!(
            "{} bytes after the end of the DPD state",
            payload.len() - r.at
        ));
    }
    let mut cells = CellList::new(&lengths, RC, max_density);
    // the cell list is rebuilt at every force evaluation; sort the beads now so that the
    // restored list is the one an uninterrupted run holds
    cells.rebuild(&pos, step).map_err(|e| e.to_string())?;
    Ok(DpdSystem {
        lengths,
        nt,
        a,
        thermostat: Thermostat::new(sigma, kt, dt),
        kt,
        dt,
        lambda,
        seed,
        ty,
        charge,
        charged,
        coulomb,
        vel_pred: vel.clone(),
        pos,
        vel,
        force,
        cells,
        step,
        virial,
        energy,
        guard,
        guard_sum,
        guard_count,
        guard_windows,
        max_density,
    })
}
