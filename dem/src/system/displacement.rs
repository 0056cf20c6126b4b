//! The displacements since the last neighbour-list build, as the rebuild decision needs
//! them.
//!
//! The list holds every pair closer than `r_i + r_j + skin` at its build, so it stays
//! complete while no two spheres have moved towards each other by `skin`: while
//! `|d_i - d_j| < skin` for every pair, `d` the displacement since the build. Two upper
//! bounds of `max |d_i - d_j|` cost one pass:
//!
//! - `2 max |d_i|`, the usual criterion (rebuild once a sphere has moved half the skin);
//! - the diagonal of the box that holds all the displacements,
//!   `sqrt(sum_axis (max d_axis - min d_axis)^2)`.
//!
//! The list is rebuilt when the smaller exceeds the skin. In a shear flow over a fixed base,
//! where the spheres at the surface move by `U t` and those at the base not at all, the
//! first is `2 U t` and the second about `U t`: the list lasts about twice as many steps,
//! and no pair is missed. Where the displacements are random in direction the first is the
//! smaller. Both are exact bounds, so the forces are the same as with any complete list; only
//! the build times, hence the summation order, change (results stay bitwise independent of
//! the thread count and the rank count).

use nalgebra::Vector3;

/// Running extremes of the displacements of a set of spheres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Displacements {
    /// Largest `|d|^2` [m^2].
    pub max2: f64,
    /// Smallest component per axis [m].
    pub lo: [f64; 3],
    /// Largest component per axis [m].
    pub hi: [f64; 3],
}

impl Default for Displacements {
    fn default() -> Self {
        Self::NONE
    }
}

impl Displacements {
    /// No sphere seen.
    pub const NONE: Displacements = Displacements {
        max2: 0.0,
        lo: [f64::INFINITY; 3],
        hi: [f64::NEG_INFINITY; 3],
    };

    /// Adds one sphere's displacement.
    #[inline(always)]
    pub fn add(&mut self, d: &Vector3<f64>) {
        self.max2 = self.max2.max(d.norm_squared());
        for ax in 0..3 {
            self.lo[ax] = self.lo[ax].min(d[ax]);
            self.hi[ax] = self.hi[ax].max(d[ax]);
        }
    }

    /// The extremes of both sets.
    pub fn merge(self, o: Displacements) -> Displacements {
        let mut m = self;
        m.max2 = m.max2.max(o.max2);
        for ax in 0..3 {
            m.lo[ax] = m.lo[ax].min(o.lo[ax]);
            m.hi[ax] = m.hi[ax].max(o.hi[ax]);
        }
        m
    }

    /// An upper bound of `max |d_i - d_j|^2` over all pairs of the set [m^2] (module docs).
    pub fn pair_bound2(&self) -> f64 {
        let diag2: f64 = (0..3)
            .map(|ax| (self.hi[ax] - self.lo[ax]).max(0.0).powi(2))
            .sum();
        (4.0 * self.max2).min(diag2)
    }

    /// Whether a list built with `skin` may miss a pair now.
    pub fn needs_rebuild(&self, skin: f64) -> bool {
        self.pair_bound2() > skin * skin
    }

    /// The extremes as words whose unsigned order is the order of the values (for a maximum
    /// over ranks): `max2`, `hi` and `-lo`.
    pub fn to_words(self) -> [u64; 7] {
        let mut w = [0u64; 7];
        w[0] = ordered(self.max2);
        for ax in 0..3 {
            w[1 + ax] = ordered(self.hi[ax]);
            w[4 + ax] = ordered(-self.lo[ax]);
        }
        w
    }

    /// The inverse of [`Displacements::to_words`].
    pub fn from_words(w: &[u64]) -> Displacements {
        let mut d = Displacements {
            max2: unordered(w[0]),
            ..Displacements::NONE
        };
        for ax in 0..3 {
            d.hi[ax] = unordered(w[1 + ax]);
            d.lo[ax] = -unordered(w[4 + ax]);
        }
        d
    }
}

/// A word whose unsigned order is the order of `x` (negatives below positives).
fn ordered(x: f64) -> u64 {
    let b = x.to_bits();
    if b >> 63 == 1 { !b } else { b | (1 << 63) }
}

fn unordered(w: u64) -> f64 {
    f64::from_bits(if w >> 63 == 1 { w & !(1 << 63) } else { !w })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64, z: f64) -> Vector3<f64> {
        Vector3::new(x, y, z)
    }

    #[test]
    fn the_bound_holds_every_pair_and_halves_a_shear_flows_rebuilds() {
        // A shear flow: displacement 0 at the base to U t at the surface, along x.
        let mut d = Displacements::NONE;
        let ds: Vec<_> = (0..=10).map(|k| v(1e-4 * k as f64, 0.0, 0.0)).collect();
        for x in &ds {
            d.add(x);
        }
        // the largest pair difference is 1e-3, the usual bound 2e-3, the box diagonal 1e-3
        assert!((d.pair_bound2() - 1e-6).abs() < 1e-18, "{d:?}");
        assert!(!d.needs_rebuild(1.01e-3) && d.needs_rebuild(0.99e-3));
        // random directions: the usual bound is the smaller, and every pair stays below it
        let mut r = Displacements::NONE;
        let pts = [
            v(1.0, 0.0, 0.0),
            v(-1.0, 0.0, 0.0),
            v(0.0, 1.0, 0.0),
            v(0.0, -1.0, 0.0),
            v(0.0, 0.0, 1.0),
            v(0.0, 0.0, -1.0),
        ];
        for p in &pts {
            r.add(p);
        }
        assert_eq!(r.pair_bound2(), 4.0);
        for a in &pts {
            for b in &pts {
                assert!((a - b).norm_squared() <= r.pair_bound2());
            }
        }
    }

    #[test]
    fn merging_and_the_words_keep_the_extremes() {
        let mut a = Displacements::NONE;
        a.add(&v(-2.0, 0.5, 0.0));
        let mut b = Displacements::NONE;
        b.add(&v(1.0, -3.0, 0.25));
        let m = a.merge(b);
        assert_eq!(m.lo, [-2.0, -3.0, 0.0]);
        assert_eq!(m.hi, [1.0, 0.5, 0.25]);
        assert_eq!(m.max2, 9.0 + 1.0 + 0.0625);
        // the maximum of the words of two sets is the words of their merge
        let (wa, wb) = (a.to_words(), b.to_words());
        let w: Vec<u64> = wa.iter().zip(&wb).map(|(x, y)| *x.max(y)).collect();
        assert_eq!(Displacements::from_words(&w), m);
        assert_eq!(
            Displacements::from_words(&Displacements::NONE.to_words()),
            Displacements::NONE
        );
        // an empty set never asks for a rebuild
        assert!(!Displacements::NONE.needs_rebuild(1e-9));
    }
}
