//! Geometry of the peg array: an inclined plane carrying a triangular lattice of cylindrical
//! pegs (seed section 5.1.1, Figs. 50-53, Table 9).
//!
//! Coordinates follow the seed's Fig. 53: `x` runs down the incline (streamwise), `z` across
//! it (transverse). Rows of pegs are perpendicular to `x`. Within a row the pegs are `2S`
//! apart (centre to centre); row `k` sits at `x_k = k H_p` with `H_p = 2S sin(pi/3)`, and
//! odd rows are shifted by `S` in `z`, so that any three neighbouring pegs form an
//! equilateral triangle of side `2S` (each peg sits "exactly between two pegs of a previous
//! row"). Row `k` holds pegs at `z = (k mod 2) S + j 2S` for every integer `j`: the array is
//! taken as periodic (infinitely wide) across the incline, the side walls of the experiment
//! are not modelled.
//!
//! The pegged length `L` is measured from the first row; the array has
//! `N = floor(L / H_p) + 1` rows and a particle has left the device when it reaches `x = L`.

use super::error::{PegsError, check_closed, check_open};
use serde::Serialize;

/// Standard gravity (m/s^2), the default of [`PegGeometry::gravity`].
pub const STANDARD_GRAVITY: f64 = 9.81;

/// The seed's rolling-sphere acceleration factor: a solid sphere rolling without slip down
/// an incline accelerates at `a = (5/7) g sin(theta)` (seed eq. 5.1).
pub const ROLLING_FACTOR: f64 = 5.0 / 7.0;

/// Largest number of peg rows accepted (keeps a single trial's cost bounded).
pub const MAX_ROWS: usize = 1_000_000;

/// Raw geometry and operating conditions of a peg separator, in SI units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PegGeometry {
    /// Diameter of the flowing particle `2 R_p` (m).
    pub particle_diameter: f64,
    /// Diameter of a peg `2 R_peg` (m).
    pub peg_diameter: f64,
    /// Centre-to-centre peg spacing `2S` within a row (m); also the side of the lattice's
    /// equilateral triangles.
    pub spacing: f64,
    /// Pegged length `L` of the device along the incline (m).
    pub length: f64,
    /// Inclination `theta` of the plane to the horizontal (degrees).
    pub angle_deg: f64,
    /// Gravitational acceleration `g` (m/s^2); default [`STANDARD_GRAVITY`].
    pub gravity: f64,
}

impl PegGeometry {
    /// The experiment of the seed's Table 9 (2S = 19.05 mm, peg diameter 3.18 mm,
    /// L = 726 mm, theta = 26 degrees) for a particle of the given diameter (m).
    pub fn table9_experiment(particle_diameter: f64) -> Self {
        Self {
            particle_diameter,
            peg_diameter: 3.18e-3,
            spacing: 19.05e-3,
            length: 0.726,
            angle_deg: 26.0,
            gravity: STANDARD_GRAVITY,
        }
    }

    /// The typical DEM set-up of the seed's Table 9 (2S = 10.4 mm, peg diameter 1 mm,
    /// L = 208 mm, theta = 15 degrees) for a particle of the given diameter (m).
    pub fn table9_simulation(particle_diameter: f64) -> Self {
        Self {
            particle_diameter,
            peg_diameter: 1.0e-3,
            spacing: 10.4e-3,
            length: 0.208,
            angle_deg: 15.0,
            gravity: STANDARD_GRAVITY,
        }
    }

    /// The same device with another particle diameter (m).
    pub fn with_particle_diameter(self, particle_diameter: f64) -> Self {
        Self {
            particle_diameter,
            ..self
        }
    }

    /// The particle diameter (m) that gives the effective diameter
    /// `d_eff = R_p / (S - R_peg)` in this device: `2 R_p = 2 d_eff (S - R_peg)`.
    pub fn particle_diameter_for_d_eff(&self, d_eff: f64) -> f64 {
        d_eff * (self.spacing - self.peg_diameter)
    }

    /// Validates the values and derives the lattice.
    pub fn lattice(&self) -> Result<PegLattice, PegsError> {
        PegLattice::new(*self)
    }
}

/// A validated peg array with its derived lengths. Build it with [`PegGeometry::lattice`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PegLattice {
    /// The raw geometry it was built from.
    pub geometry: PegGeometry,
    /// Half the centre-to-centre spacing `S` (m).
    pub half_spacing: f64,
    /// Particle radius `R_p` (m).
    pub particle_radius: f64,
    /// Peg radius `R_peg` (m).
    pub peg_radius: f64,
    /// Streamwise distance between rows `H_p = 2S sin(pi/3)` (m).
    pub row_spacing: f64,
    /// Number of peg rows `N = floor(L / H_p) + 1`.
    pub rows: usize,
    /// `g sin(theta)` (m/s^2): the streamwise component of gravity.
    pub g_along: f64,
}

impl PegLattice {
    /// Validates `geometry`: every length positive and finite, `0 <= 2 R_peg < 2S`,
    /// `0 < theta < 90` degrees, `g > 0`, the particle small enough to pass between two
    /// pegs (`2 R_p < 2S - 2 R_peg`, i.e. `d_eff < 1`) and at most [`MAX_ROWS`] rows.
    pub fn new(geometry: PegGeometry) -> Result<Self, PegsError> {
        let g = geometry;
        check_open("spacing", g.spacing, 0.0, 100.0, " m")?;
        if !(g.peg_diameter.is_finite() && g.peg_diameter >= 0.0 && g.peg_diameter < g.spacing) {
            return Err(PegsError::OutOfRange {
                field: "peg_diameter",
                value: g.peg_diameter,
                allowed: format!("[0, {}) m (below the spacing 2S)", g.spacing),
            });
        }
        let gap = g.spacing - g.peg_diameter;
        check_open(
            "particle_diameter",
            g.particle_diameter,
            0.0,
            f64::INFINITY,
            " m",
        )?;
        if g.particle_diameter >= gap {
            return Err(PegsError::ParticleDoesNotFit {
                particle_diameter: g.particle_diameter,
                gap,
                d_eff: g.particle_diameter / gap,
            });
        }
        check_open("length", g.length, 0.0, f64::INFINITY, " m")?;
        check_open("angle", g.angle_deg, 0.0, 90.0, " degrees")?;
        check_closed("gravity", g.gravity, 1e-6, 1e3, " m/s^2")?;
        let row_spacing = g.spacing * (std::f64::consts::PI / 3.0).sin();
        // A tiny relative tolerance so that L = n H_p (to rounding) counts n + 1 rows.
        let ratio = g.length / row_spacing;
        if ratio >= MAX_ROWS as f64 {
            return Err(PegsError::OutOfRange {
                field: "length",
                value: g.length,
                allowed: format!(
                    "(0, {}) m for this spacing (at most {MAX_ROWS} rows)",
                    MAX_ROWS as f64 * row_spacing
                ),
            });
        }
        let rows = (ratio * (1.0 + 1e-12)).floor() as usize + 1;
        Ok(Self {
            geometry: g,
            half_spacing: 0.5 * g.spacing,
            particle_radius: 0.5 * g.particle_diameter,
            peg_radius: 0.5 * g.peg_diameter,
            row_spacing,
            rows,
            g_along: g.gravity * g.angle_deg.to_radians().sin(),
        })
    }

    /// The effective diameter `d_eff = R_p / (S - R_peg)`: particle diameter over the
    /// edge-to-edge peg gap (seed section 5.1.3), in (0, 1).
    pub fn d_eff(&self) -> f64 {
        self.particle_radius / (self.half_spacing - self.peg_radius)
    }

    /// Streamwise position `x_k = k H_p` of row `k` (m).
    pub fn row_x(&self, k: usize) -> f64 {
        k as f64 * self.row_spacing
    }

    /// Transverse offset of row `k`'s pegs: 0 for even rows, `S` for odd rows (m).
    pub fn row_offset(&self, k: usize) -> f64 {
        if k & 1 == 0 { 0.0 } else { self.half_spacing }
    }

    /// The peg of row `k` nearest to transverse position `z`: returns `(z_peg, |z - z_peg|)`.
    /// On an exact tie between two pegs (`z` midway) the peg at smaller `z` is returned.
    pub fn nearest_peg(&self, k: usize, z: f64) -> (f64, f64) {
        let two_s = self.geometry.spacing;
        let off = self.row_offset(k);
        let u = (z - off).rem_euclid(two_s);
        if u <= self.half_spacing {
            (z - u, u)
        } else {
            (z + (two_s - u), two_s - u)
        }
    }

    /// Time (s) to travel `distance` (m) along the incline from streamwise speed `v0` (m/s)
    /// at constant acceleration `a` (m/s^2): `t = (sqrt(v0^2 + 2 a l) - v0) / a`, which is
    /// seed eq. 5.1, `t = sqrt(2 l / a)`, for a start from rest. Returns `(t, v1)` with the
    /// arrival speed `v1`.
    pub fn travel(distance: f64, v0: f64, a: f64) -> (f64, f64) {
        let v1 = (v0 * v0 + 2.0 * a * distance.max(0.0)).sqrt();
        ((v1 - v0) / a, v1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table9_experiment_has_45_rows_and_the_seed_row_spacing() {
        let lat = PegGeometry::table9_experiment(4.88e-3).lattice().unwrap();
        // 45 peg rows along the length (seed section 5.1.1).
        assert_eq!(lat.rows, 45);
        assert!((lat.row_spacing - 19.05e-3 * 3f64.sqrt() / 2.0).abs() < 1e-15);
        assert!((lat.d_eff() - 2.44 / (9.525 - 1.59)).abs() < 1e-12);
    }

    #[test]
    fn nearest_peg_respects_the_row_shift() {
        let lat = PegGeometry::table9_simulation(2e-3).lattice().unwrap();
        let s = lat.half_spacing;
        let (zp, d) = lat.nearest_peg(0, 0.3 * s);
        assert!(zp.abs() < 1e-15 && (d - 0.3 * s).abs() < 1e-15);
        let (zp, d) = lat.nearest_peg(1, 0.3 * s);
        assert!((zp - s).abs() < 1e-15 && (d - 0.7 * s).abs() < 1e-15);
        let (zp, _) = lat.nearest_peg(0, -1.6 * s);
        assert!((zp + 2.0 * s).abs() < 1e-15);
    }

    #[test]
    fn travel_from_rest_is_eq_5_1() {
        let (t, v) = PegLattice::travel(0.5, 0.0, 2.0);
        assert!((t - (2.0f64 * 0.5 / 2.0).sqrt()).abs() < 1e-15);
        assert!((v - 2.0 * t).abs() < 1e-12);
        // Two legs with the speed carried over equal one leg over the sum.
        let (t1, v1) = PegLattice::travel(0.2, 0.0, 2.0);
        let (t2, _) = PegLattice::travel(0.3, v1, 2.0);
        assert!((t1 + t2 - t).abs() < 1e-12);
    }

    #[test]
    fn rejects_a_particle_wider_than_the_gap_and_bad_angles() {
        let e = PegGeometry::table9_experiment(16e-3).lattice().unwrap_err();
        assert!(matches!(e, PegsError::ParticleDoesNotFit { .. }));
        let mut g = PegGeometry::table9_experiment(4e-3);
        g.angle_deg = 90.0;
        let e = g.lattice().unwrap_err();
        assert!(e.to_string().contains("(0, 90) degrees"), "{e}");
        g.angle_deg = 26.0;
        g.peg_diameter = 0.02;
        assert!(matches!(g.lattice(), Err(PegsError::OutOfRange { .. })));
    }
}
