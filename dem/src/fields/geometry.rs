//! Axes and the exact volume of a sphere inside slabs and rectangular columns.

use std::f64::consts::PI;

/// A Cartesian axis of the simulation box.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Axis {
    /// The x axis (index 0).
    X,
    /// The y axis (index 1).
    Y,
    /// The z axis (index 2).
    Z,
}

impl Axis {
    /// Index of the axis in a `[f64; 3]` vector.
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }

    /// The axis of index 0, 1 or 2 (`None` otherwise).
    pub fn from_index(i: usize) -> Option<Axis> {
        match i {
            0 => Some(Axis::X),
            1 => Some(Axis::Y),
            2 => Some(Axis::Z),
            _ => None,
        }
    }

    /// Lower-case name: `"x"`, `"y"` or `"z"`.
    pub fn name(self) -> &'static str {
        ["x", "y", "z"][self.index()]
    }

    /// The two other axes, in increasing index order.
    pub fn others(self) -> [Axis; 2] {
        match self {
            Axis::X => [Axis::Y, Axis::Z],
            Axis::Y => [Axis::X, Axis::Z],
            Axis::Z => [Axis::X, Axis::Y],
        }
    }
}

impl std::str::FromStr for Axis {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "x" | "0" => Ok(Axis::X),
            "y" | "1" => Ok(Axis::Y),
            "z" | "2" => Ok(Axis::Z),
            other => Err(format!("unknown axis `{other}` (allowed: x, y, z)")),
        }
    }
}

impl std::fmt::Display for Axis {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Volume of a sphere of radius `r` lying below the plane at signed distance `s` from its
/// centre (the spherical cap formula):
///
/// `F(s) = pi (r^2 u - u^3/3 + 2 r^3/3)`, `u = clamp(s, -r, r)`,
///
/// so `F(-r) = 0`, `F(r) = 4/3 pi r^3`. The volume between two planes at `s1 < s2` is
/// `F(s2) - F(s1)` exactly.
pub fn sphere_volume_below(r: f64, s: f64) -> f64 {
    let u = s.clamp(-r, r);
    PI * (r * r * u - u * u * u / 3.0 + 2.0 * r * r * r / 3.0)
}

/// Volume of a sphere of radius `r` centred at 0 inside the slab `s1 <= s <= s2` (exact).
pub fn sphere_slab_volume(r: f64, s1: f64, s2: f64) -> f64 {
    (sphere_volume_below(r, s2) - sphere_volume_below(r, s1)).max(0.0)
}

/// Twice the area of the part of a disk of radius `rho` (centred at 0) with `0 <= t' <= t`,
/// signed: `Q(t) = t' sqrt(rho^2 - t'^2) + rho^2 asin(t'/rho)`, `t' = clamp(t, -rho, rho)`.
/// The disk area inside the strip `t1 <= t <= t2` is `(Q(t2) - Q(t1))`, because `Q` is the
/// primitive of the chord length `2 sqrt(rho^2 - t^2)`.
fn disk_strip_primitive(rho: f64, t: f64) -> f64 {
    if rho <= 0.0 {
        return 0.0;
    }
    let u = t.clamp(-rho, rho);
    u * (rho * rho - u * u).max(0.0).sqrt() + rho * rho * (u / rho).clamp(-1.0, 1.0).asin()
}

/// Gauss-Legendre nodes and weights on [-1, 1], 8 points (exact for polynomials of degree 15).
const GL8: [(f64, f64); 8] = [
    (-0.960_289_856_497_536_3, 0.101_228_536_290_376_26),
    (-0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (-0.525_532_409_916_329, 0.313_706_645_877_887),
    (-0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.525_532_409_916_329, 0.313_706_645_877_887),
    (0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (0.960_289_856_497_536_3, 0.101_228_536_290_376_26),
];

/// Volume of a sphere of radius `r` centred at the origin inside the rectangular column
/// `a1 <= s <= a2`, `b1 <= t <= b2` (unbounded along the third axis).
///
/// `V = int_{a1}^{a2} A(s) ds` with `A(s)` the exact area of the disk section of radius
/// `rho(s) = sqrt(r^2 - s^2)` inside the strip `[b1, b2]` (circular-segment formula). The
/// integral is done in the angle `s = r sin(theta)` (which removes the square-root end point
/// behaviour), split at the kinks where `rho(s) = |b1|` or `|b2|`, and each piece is cut in 4
/// parts with 8-point Gauss-Legendre on each. At a kink the area behaves like
/// `(theta - theta_k)^(3/2)`, so the quadrature is not exact there: measured relative error
/// about 2e-10 on a tiling of the plane (unit test). Callers that need exact conservation
/// rescale the columns of one slab to the exact slab volume ([`sphere_slab_volume`]), as the
/// 2D fields do.
pub fn sphere_column_volume(r: f64, a1: f64, a2: f64, b1: f64, b2: f64) -> f64 {
    let lo = a1.max(-r);
    let hi = a2.min(r);
    if hi <= lo || b2 <= b1 {
        return 0.0;
    }
    let th_lo = (lo / r).clamp(-1.0, 1.0).asin();
    let th_hi = (hi / r).clamp(-1.0, 1.0).asin();
    // Kinks: rho(s) = |b| <=> s = +-sqrt(r^2 - b^2).
    let mut cuts = vec![th_lo, th_hi];
    for b in [b1, b2] {
        if b.abs() < r {
            let s = (r * r - b * b).sqrt();
            for sk in [s, -s] {
                let th = (sk / r).clamp(-1.0, 1.0).asin();
                if th > th_lo && th < th_hi {
                    cuts.push(th);
                }
            }
        }
    }
    cuts.sort_by(|x, y| x.total_cmp(y));
    let mut total = 0.0;
    for w in cuts.windows(2) {
        let (t0, t1) = (w[0], w[1]);
        if t1 <= t0 {
            continue;
        }
        // Each smooth piece is split in 4 equal parts with 8-point Gauss-Legendre on each.
        for part in 0..4 {
            let a0 = t0 + (t1 - t0) * part as f64 / 4.0;
            let half = 0.125 * (t1 - t0);
            let mid = a0 + half;
            for &(x, wt) in &GL8 {
                let th = mid + half * x;
                let rho = r * th.cos();
                let area = disk_strip_primitive(rho, b2) - disk_strip_primitive(rho, b1);
                total += wt * half * area * r * th.cos();
            }
        }
    }
    total.max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slab_volumes_sum_to_sphere() {
        let r = 0.7;
        let full = 4.0 / 3.0 * PI * r * r * r;
        assert!((sphere_slab_volume(r, -1.0, 1.0) - full).abs() < 1e-14);
        let parts: f64 = (0..7)
            .map(|k| sphere_slab_volume(r, -0.9 + 0.25 * k as f64, -0.65 + 0.25 * k as f64))
            .sum();
        assert!((parts - full).abs() < 1e-13);
        // Hemisphere.
        assert!((sphere_slab_volume(r, 0.0, 5.0) - full / 2.0).abs() < 1e-14);
    }

    #[test]
    fn column_volume_matches_slab_and_quadrant() {
        let r = 1.0;
        let full = 4.0 / 3.0 * PI;
        // Column covering the whole strip in t is a slab.
        let v = sphere_column_volume(r, -0.3, 0.5, -2.0, 2.0);
        assert!((v - sphere_slab_volume(r, -0.3, 0.5)).abs() < 1e-12, "{v}");
        // A quadrant column holds a quarter of the sphere.
        let q = sphere_column_volume(r, 0.0, 2.0, 0.0, 2.0);
        assert!((q - full / 4.0).abs() < 1e-12, "{q}");
        // Columns tiling the plane add up to the sphere.
        let edges = [-1.2, -0.55, -0.1, 0.2, 0.75, 1.3];
        let mut sum = 0.0;
        for i in 0..5 {
            for j in 0..5 {
                sum += sphere_column_volume(r, edges[i], edges[i + 1], edges[j], edges[j + 1]);
            }
        }
        assert!((sum - full).abs() < 5e-10 * full, "{}", (sum - full) / full);
    }
}
