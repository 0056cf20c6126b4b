//! The drum's case file: the framework header, `[drum]`, `[baffle]`, `[[species]]`,
//! `[material]` (the engine's [`dem::Material`]), `[start]`, `[run]`, `[analysis]`, resolved
//! into a validated [`DrumCase`]. Errors name the file, the line and the field.

use serde::{Deserialize, Serialize};
use toml::Spanned;

/// The embedded drum case: the source's drum (section 3.3, Table 2 "soft").
pub const DRUM_TOML: &str = include_str!("../../../cases/drum.toml");

/// The case file as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawDrum {
    /// Format version.
    pub version: Spanned<i64>,
    /// Must be `drum`.
    pub system: Spanned<String>,
    /// Short name.
    pub name: Option<Spanned<String>>,
    /// Seed of the placement (replica `k` uses `seed + k`).
    pub seed: Spanned<i64>,
    /// Replicas (default 1).
    pub replicas: Option<Spanned<i64>>,
    /// The drum.
    pub drum: RawVessel,
    /// The baffle (default none).
    #[serde(default)]
    pub baffle: RawBaffle,
    /// One or two species.
    pub species: Vec<RawSpecies>,
    /// The material of particles, drum, baffles and end plates.
    pub material: Spanned<dem::Material>,
    /// The initial state.
    #[serde(default)]
    pub start: RawStart,
    /// Run length and sampling.
    pub run: RawRun,
    /// Analysis.
    #[serde(default)]
    pub analysis: RawAnalysis,
}

/// `[drum]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawVessel {
    /// Inner diameter D (m).
    pub diameter: Spanned<f64>,
    /// Axial depth (m).
    pub depth: Spanned<f64>,
    /// `walled` (flat end plates) or `periodic` along the axis.
    pub axial: Option<Spanned<String>>,
    /// With `walled`: `turning` (the plates turn with the drum, with the material's
    /// friction; the default) or `frictionless` (fixed plates without friction).
    pub end_plates: Option<Spanned<String>>,
    /// Rotation rate (revolutions per minute).
    pub rpm: Spanned<f64>,
    /// Fill fraction of the cross-section.
    pub fill: Spanned<f64>,
    /// Solid fraction of the settled bed, for the particle count (default 0.6).
    pub packing: Option<Spanned<f64>>,
    /// Diameter of the drum's wall particles (m; default the smallest species').
    pub wall_sphere_diameter: Option<Spanned<f64>>,
    /// Gravity (m/s^2, default 9.81).
    pub gravity: Option<Spanned<f64>>,
}

/// `[baffle]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawBaffle {
    /// `none`, `flat`, `S`, `reverse_S`, `C`, `X`, `wall`.
    pub shape: Option<Spanned<String>>,
    /// Effective length L / D (default 0.5; wall baffles 0.25).
    pub length: Option<Spanned<f64>>,
    /// Amplitude A / L of `S`, `reverse_S`, `C` (default 0.1).
    pub amplitude: Option<Spanned<f64>>,
    /// Segments of a flat baffle (default 1).
    pub segments: Option<Spanned<i64>>,
    /// Gap between segments, fraction of L (default 0.1).
    pub gap: Option<Spanned<f64>>,
    /// Centre relative to the axis at t = 0, as fractions of D (default [0, 0]).
    pub offset: Option<Spanned<[f64; 2]>>,
    /// Orientation at t = 0 (degrees from the horizontal, default 0).
    pub angle: Option<Spanned<f64>>,
    /// Number of wall baffles (`wall`, 0-8).
    pub count: Option<Spanned<i64>>,
    /// Diameter of the baffle's wall particles (m; default the drum's).
    pub sphere_diameter: Option<Spanned<f64>>,
}

/// `[[species]]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSpecies {
    /// Diameter (m).
    pub diameter: Spanned<f64>,
    /// Volume fraction of the fill.
    pub volume_fraction: Spanned<f64>,
}

/// `[start]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawStart {
    /// `segregated` (the divider: species 0 left, species 1 right) or `mixed`.
    pub state: Option<Spanned<String>>,
}

/// `[run]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawRun {
    /// Revolutions simulated.
    pub revolutions: Spanned<f64>,
    /// Samples per revolution (default 48).
    pub samples_per_revolution: Option<Spanned<i64>>,
    /// Time step (s); default a fraction of the Rayleigh time.
    pub time_step: Option<Spanned<f64>>,
    /// Fraction of the Rayleigh time (default 0.25).
    pub rayleigh_fraction: Option<Spanned<f64>>,
    /// Revolutions between checkpoints (default 1; 0 only at the end).
    pub checkpoint_every: Option<Spanned<f64>>,
}

/// `[analysis]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawAnalysis {
    /// Side of the square IS cells (m; default 5 large diameters).
    pub cell_size: Option<Spanned<f64>>,
    /// Least particles in a cell that counts (default 5).
    pub min_particles: Option<Spanned<i64>>,
    /// Cells of the velocity grid along each axis (default 32).
    pub grid_cells: Option<Spanned<i64>>,
    /// Phases of the vorticity table per revolution (default 12).
    pub phases: Option<Spanned<i64>>,
    /// Revolutions before the velocity table starts (default 1).
    pub settle_revolutions: Option<Spanned<f64>>,
    /// Revolutions averaged into the velocity table (default 1); the layer passes are
    /// counted over the rest of the run.
    pub table_revolutions: Option<Spanned<f64>>,
    /// Vorticity cut-off of the layer (1/s, default 0.3).
    pub cutoff: Option<Spanned<f64>>,
    /// Bin width of the rotations-per-pass distribution (default 0.05).
    pub bin_width: Option<Spanned<f64>>,
    /// Fraction of the run at its end whose IS mean is the asymptotic IS (default 0.5).
    pub asymptote_fraction: Option<Spanned<f64>>,
    /// VTK frames every this many samples (default 0: none).
    pub vtk_every: Option<Spanned<i64>>,
    /// Static angle of repose of eq. 3.2 (degrees, default 25).
    pub static_angle: Option<Spanned<f64>>,
    /// Collisional viscosity of eq. 3.2 (default 1.5).
    pub c_visc: Option<Spanned<f64>>,
    /// Lumped segregation velocity xi of eqs. 3.1-3.5 (m/s, default 0.005).
    pub xi: Option<Spanned<f64>>,
}

/// Axial boundary.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Axial {
    /// Flat end plates at z = 0 and z = depth.
    Walled,
    /// Periodic along the axis.
    Periodic,
}

/// The end plates of a walled drum.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum EndPlates {
    /// The plates turn with the drum (the source's glass discs), with the material's
    /// friction.
    Turning,
    /// Fixed plates without friction (the pair friction of plate and particle is 0).
    Frictionless,
}

/// Baffle shapes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Shape {
    /// No baffle.
    None,
    /// A straight baffle, possibly in segments.
    Flat,
    /// `y = A sin(2 pi x / L)`.
    S,
    /// `y = -A sin(2 pi x / L)`.
    ReverseS,
    /// `y = A cos(pi x / L)`.
    C,
    /// Two flat baffles of length L crossing at right angles.
    X,
    /// Radial baffles on the drum wall.
    Wall,
}

/// A validated baffle.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Baffle {
    /// Shape.
    pub shape: Shape,
    /// Effective length L (m).
    pub length: f64,
    /// Amplitude A (m).
    pub amplitude: f64,
    /// Segments of a flat baffle.
    pub segments: usize,
    /// Gap between segments (m).
    pub gap: f64,
    /// Centre at t = 0 relative to the axis (m).
    pub offset: [f64; 2],
    /// Orientation at t = 0 (rad).
    pub angle: f64,
    /// Wall baffles.
    pub count: usize,
    /// Radius of its wall particles (m).
    pub sphere_radius: f64,
}

/// One species.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Species {
    /// Diameter (m).
    pub diameter: f64,
    /// Volume fraction of the fill.
    pub volume_fraction: f64,
}

/// A validated drum case.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DrumCase {
    /// Name.
    pub name: String,
    /// Seed.
    pub seed: u64,
    /// Replicas.
    pub replicas: usize,
    /// Radius R (m).
    pub radius: f64,
    /// Axial depth (m).
    pub depth: f64,
    /// Axial boundary.
    pub axial: Axial,
    /// The end plates (with [`Axial::Walled`]).
    pub end_plates: EndPlates,
    /// Rotation rate (rad/s, counter-clockwise about +z).
    pub omega: f64,
    /// Fill fraction.
    pub fill: f64,
    /// Solid fraction of the settled bed.
    pub packing: f64,
    /// Radius of the drum's wall particles (m).
    pub wall_radius: f64,
    /// Gravity (m/s^2, along -y).
    pub gravity: f64,
    /// The baffle.
    pub baffle: Baffle,
    /// Species (1 or 2).
    pub species: Vec<Species>,
    /// Material.
    pub material: dem::Material,
    /// Start mixed (else segregated by the divider).
    pub mixed: bool,
    /// Revolutions.
    pub revolutions: f64,
    /// Samples per revolution.
    pub samples_per_revolution: usize,
    /// Time step (s), when given.
    pub time_step: Option<f64>,
    /// Rayleigh fraction.
    pub rayleigh_fraction: f64,
    /// Revolutions between checkpoints.
    pub checkpoint_every: f64,
    /// IS cell side (m).
    pub cell_size: f64,
    /// Least particles of a counted cell.
    pub min_particles: usize,
    /// Velocity grid cells per axis.
    pub grid_cells: usize,
    /// Phases of the table.
    pub phases: usize,
    /// Revolutions before the table.
    pub settle_revolutions: f64,
    /// Revolutions of the table.
    pub table_revolutions: f64,
    /// Vorticity cut-off (1/s).
    pub cutoff: f64,
    /// Distribution bin width (rotations per pass).
    pub bin_width: f64,
    /// Fraction of the run of the asymptotic IS.
    pub asymptote_fraction: f64,
    /// VTK cadence (samples; 0 none).
    pub vtk_every: usize,
    /// Static angle of repose (rad).
    pub static_angle: f64,
    /// Collisional viscosity.
    pub c_visc: f64,
    /// Lumped segregation velocity (m/s).
    pub xi: f64,
}

impl DrumCase {
    /// Rotation period (s).
    pub fn period(&self) -> f64 {
        2.0 * std::f64::consts::PI / self.omega
    }

    /// Froude number `omega^2 R / g`.
    pub fn froude(&self) -> f64 {
        self.omega * self.omega * self.radius / self.gravity
    }

    /// Largest particle diameter (m).
    pub fn d_max(&self) -> f64 {
        self.species.iter().map(|s| s.diameter).fold(0.0, f64::max)
    }

    /// Smallest particle diameter (m).
    pub fn d_min(&self) -> f64 {
        self.species
            .iter()
            .map(|s| s.diameter)
            .fold(f64::INFINITY, f64::min)
    }

    /// Number of particles of each species: `fill pi R^2 depth packing` of solid volume,
    /// shared by volume fraction.
    pub fn counts(&self) -> Vec<usize> {
        let solid =
            self.fill * std::f64::consts::PI * self.radius.powi(2) * self.depth * self.packing;
        self.species
            .iter()
            .map(|s| {
                let v = std::f64::consts::PI / 6.0 * s.diameter.powi(3);
                (solid * s.volume_fraction / v).round().max(1.0) as usize
            })
            .collect()
    }

    /// Samples of the run.
    pub fn samples(&self) -> u64 {
        (self.revolutions * self.samples_per_revolution as f64).round() as u64
    }

    /// The time step the engine will use (s).
    pub fn expected_dt(&self) -> f64 {
        self.time_step.unwrap_or_else(|| {
            dem::integrate::rayleigh_time(
                &self.material,
                0.5 * self.d_min().min(2.0 * self.wall_radius),
            ) * self.rayleigh_fraction
        })
    }

    /// Engine steps per sample.
    pub fn steps_per_sample(&self, dt: f64) -> u64 {
        ((self.period() / self.samples_per_revolution as f64) / dt)
            .round()
            .max(1.0) as u64
    }
}

pub use super::resolve::parse;
