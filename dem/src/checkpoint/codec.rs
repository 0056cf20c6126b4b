//! The byte codec of the checkpoint: a little-endian writer and a bounds-checked reader.

use crate::contact::PlasticMemory;
use crate::error::{DemError, Result};
use crate::material::{Material, PairMaterial};
use crate::walls::Motion;
use nalgebra::Vector3;
use std::path::Path;

#[derive(Default)]
pub(super) struct W(pub(super) Vec<u8>);

impl W {
    pub(super) fn u8(&mut self, v: u8) {
        self.0.push(v);
    }
    pub(super) fn u16(&mut self, v: u16) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    pub(super) fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    pub(super) fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    pub(super) fn i32(&mut self, v: i32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    pub(super) fn f64(&mut self, v: f64) {
        self.0.extend_from_slice(&v.to_bits().to_le_bytes());
    }
    pub(super) fn v3(&mut self, v: &Vector3<f64>) {
        for c in v.iter() {
            self.f64(*c);
        }
    }
    pub(super) fn len(&mut self, n: usize) {
        self.u64(n as u64);
    }
    pub(super) fn motion(&mut self, m: &Motion) {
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
    pub(super) fn plastic(&mut self, m: &PlasticMemory) {
        self.f64(m.alpha_max);
        self.f64(m.f_max);
        self.f64(m.alpha_p);
        self.f64(m.k_p);
    }
}

pub(super) struct R<'a> {
    pub(super) data: &'a [u8],
    pub(super) pos: usize,
    pub(super) path: &'a Path,
}

impl<'a> R<'a> {
    pub(super) fn bad(&self, reason: impl Into<String>) -> DemError {
        DemError::BadCheckpoint {
            path: self.path.to_path_buf(),
            reason: reason.into(),
        }
    }
    pub(super) fn take(&mut self, n: usize) -> Result<&'a [u8]> {
        if self.pos + n > self.data.len() {
            return Err(self.bad(format!("truncated at byte {}", self.pos)));
        }
        let s = &self.data[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }
    pub(super) fn u8(&mut self) -> Result<u8> {
        Ok(self.take(1)?[0])
    }
    pub(super) fn u16(&mut self) -> Result<u16> {
        Ok(u16::from_le_bytes(
            self.take(2)?.try_into().expect("2 bytes"),
        ))
    }
    pub(super) fn u32(&mut self) -> Result<u32> {
        Ok(u32::from_le_bytes(
            self.take(4)?.try_into().expect("4 bytes"),
        ))
    }
    pub(super) fn u64(&mut self) -> Result<u64> {
        Ok(u64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }
    pub(super) fn i32(&mut self) -> Result<i32> {
        Ok(i32::from_le_bytes(
            self.take(4)?.try_into().expect("4 bytes"),
        ))
    }
    pub(super) fn f64(&mut self) -> Result<f64> {
        Ok(f64::from_bits(self.u64()?))
    }
    pub(super) fn v3(&mut self) -> Result<Vector3<f64>> {
        Ok(Vector3::new(self.f64()?, self.f64()?, self.f64()?))
    }
    /// A length prefix of `what`, whose elements take at least `bytes_each` bytes: a length
    /// the rest of the payload has no room for is refused before anything is allocated.
    pub(super) fn len(&mut self, what: &str, bytes_each: usize) -> Result<usize> {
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
    pub(super) fn bool(&mut self) -> Result<bool> {
        Ok(self.u8()? != 0)
    }
    pub(super) fn motion(&mut self) -> Result<Motion> {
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
    pub(super) fn plastic(&mut self) -> Result<PlasticMemory> {
        Ok(PlasticMemory {
            alpha_max: self.f64()?,
            f_max: self.f64()?,
            alpha_p: self.f64()?,
            k_p: self.f64()?,
        })
    }
    pub(super) fn vec<T>(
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

pub(super) fn material_fields(m: &Material) -> [f64; 8] {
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

pub(super) fn pair_fields(p: &PairMaterial) -> [f64; 8] {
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
