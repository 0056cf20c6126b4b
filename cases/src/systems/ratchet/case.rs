//! The ratchet case file: the framework's header (`version = 1`, `system = "ratchet"`), then
//! `[materials.NAME]` and `[contact]` (the shared tables of `framework::materials`), `[mixture]`,
//! `[base]`, `[box]`, `[vibration]`, `[initial]`, `[run]`, `[output]`, `[analysis]`, resolved
//! into a validated [`RatchetCase`] in SI units. Lengths of `[base]`, `[box]` and
//! `initial.region` are in units of `d`, the largest diameter of the mixture (the source's
//! scale: `h/d`, `L = 60 d`). Every error names the file, the line and the field with the
//! allowed range. The fields are documented in docs/cases.md ("Vibrating ratchet").

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use toml::Spanned;

use crate::framework::materials::{MaterialSpec, RawContact, RawMaterial};

/// The embedded ratchet case: the source's periodic device (section 5.2.1).
pub const RATCHET_TOML: &str = include_str!("../../../ratchet.toml");

/// The case file as written (format version 1).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawRatchet {
    /// Format version.
    pub version: Spanned<i64>,
    /// Must be `ratchet`.
    pub system: Spanned<String>,
    /// Short name.
    pub name: Option<Spanned<String>>,
    /// One-line description.
    pub description: Option<String>,
    /// Seed of the random placement.
    pub seed: Spanned<i64>,
    /// Materials by name.
    pub materials: BTreeMap<String, RawMaterial>,
    /// Contact law.
    pub contact: RawContact,
    /// The mixture.
    pub mixture: RawMixture,
    /// The sawtooth base.
    pub base: RawBase,
    /// The box.
    #[serde(rename = "box")]
    pub sim_box: RawBox,
    /// The vibration.
    pub vibration: RawVibration,
    /// Initial placement.
    #[serde(default)]
    pub initial: RawInitial,
    /// Duration and time step.
    pub run: RawRun,
    /// Outputs.
    #[serde(default)]
    pub output: RawOutput,
    /// Analysis.
    #[serde(default)]
    pub analysis: RawAnalysis,
    /// Triangle-mesh walls (`[[mesh]]`).
    #[serde(default)]
    pub mesh: Vec<crate::framework::mesh::RawMesh>,
}

/// `[mixture]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawMixture {
    /// Loading `N_h = sum_i n_i d_i^2 / (L W)`, layers.
    pub layers: Spanned<f64>,
    /// The two species.
    pub species: Spanned<Vec<RawSpecies>>,
}

/// `[[mixture.species]]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSpecies {
    /// Unique name.
    pub name: Spanned<String>,
    /// Diameter [m].
    pub diameter: Spanned<f64>,
    /// Material name.
    pub material: Spanned<String>,
    /// Share of the solid volume.
    pub volume_fraction: Spanned<f64>,
}

/// `[base]`: the sawtooth (lengths in `d`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawBase {
    /// Number of teeth along the device.
    pub teeth: Spanned<i64>,
    /// Tooth height `h/d` (0: a flat base).
    pub tooth_height: Spanned<f64>,
    /// Tooth length `w/d` (default 3).
    pub tooth_length: Option<Spanned<f64>>,
    /// Asymmetry `a = l/w`, `l` the horizontal projection of the long side (default 0.9).
    pub asymmetry: Option<Spanned<f64>>,
    /// Diameter of the wall spheres the base is built of, in `d` (default 0.5).
    pub sphere_diameter: Option<Spanned<f64>>,
    /// Material name of the base and walls.
    pub material: Spanned<String>,
    /// `spheres` (default: the wall-sphere sawtooth) or `mesh` (the `[[mesh]]` tables).
    pub kind: Option<Spanned<String>>,
}

/// `[box]` (lengths in `d`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawBox {
    /// Width `W/d` (default 5).
    pub width: Option<Spanned<f64>>,
    /// Height `H/d` (default 100).
    pub height: Option<Spanned<f64>>,
    /// Along the device: `periodic` (default) or `walls` (closed by two end walls).
    pub ends: Option<Spanned<String>>,
    /// Across: `periodic` (default) or `walls` (two side walls).
    pub sides: Option<Spanned<String>>,
}

/// `[vibration]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawVibration {
    /// Dimensionless acceleration `Gamma = 4 pi^2 f^2 A / g`.
    pub gamma: Spanned<f64>,
    /// Frequency [Hz].
    pub frequency: Spanned<f64>,
    /// Gravity [m/s^2] (default 9.81).
    pub gravity: Option<Spanned<f64>>,
}

/// `[initial]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawInitial {
    /// Solid fraction of the random placement (default 0.3).
    pub packing: Option<Spanned<f64>>,
    /// `[x_lo, x_hi]` of the placement, in `d` from the device's start (default: all of it).
    pub region: Option<Spanned<Vec<f64>>>,
}

/// `[run]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawRun {
    /// Simulated time [s] (a whole number of sample intervals).
    pub duration: Spanned<f64>,
    /// Time step as a fraction of the particles' Rayleigh time (default 0.2); the step is
    /// then shortened to a whole fraction of the vibration period.
    pub rayleigh_fraction: Option<Spanned<f64>>,
    /// Independent realisations (seeds `seed`, `seed + 1`, ...; default 1).
    pub replicas: Option<Spanned<i64>>,
}

/// `[output]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawOutput {
    /// Vibration periods between two samples (default 1: always at the same phase).
    pub sample_periods: Option<Spanned<i64>>,
    /// Time between two spatial distributions [s] (default 1; 0: none).
    pub distribution_interval: Option<Spanned<f64>>,
    /// Bins of the spatial distribution along the device (default: one per tooth).
    pub bins: Option<Spanned<i64>>,
    /// Time between VTK frames [s] (default 0: none).
    pub vtk_interval: Option<Spanned<f64>>,
    /// VTK encoding: `ascii` or `binary` (default).
    pub vtk_encoding: Option<Spanned<String>>,
}

/// `[analysis]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawAnalysis {
    /// Start-up time left out of the drift fit [s] (default 10 % of the duration).
    pub transient: Option<Spanned<f64>>,
    /// Blocks of the steady part per realisation for the drift's error (default 5).
    pub blocks: Option<Spanned<i64>>,
    /// Time of the source's distances (Fig. 68: 200 s) [s] (default 200).
    pub reference_time: Option<Spanned<f64>>,
}

/// What bounds the device along an axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Bounds {
    /// Periodic.
    Periodic,
    /// Two plane walls vibrating with the base.
    Walls,
}

/// One species of the resolved case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SpeciesSpec {
    /// Name.
    pub name: String,
    /// Diameter [m].
    pub diameter: f64,
    /// Index into [`RatchetCase::materials`].
    pub material: usize,
    /// Share of the solid volume.
    pub volume_fraction: f64,
    /// Number of spheres (from the loading).
    pub count: usize,
}

/// The validated ratchet case, SI units throughout.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RatchetCase {
    /// Short name.
    pub name: String,
    /// Description.
    pub description: String,
    /// Random seed.
    pub seed: u64,
    /// Materials, in the order of their names.
    pub materials: Vec<MaterialSpec>,
    /// The engine's contact law from `[contact]`.
    pub contact: dem::ContactLaw,
    /// Loading in layers.
    pub layers: f64,
    /// The two species.
    pub species: Vec<SpeciesSpec>,
    /// The length unit `d`, the largest diameter [m].
    pub d: f64,
    /// Teeth.
    pub teeth: usize,
    /// Tooth height `h` [m].
    pub tooth_height: f64,
    /// Tooth length `w` [m].
    pub tooth_length: f64,
    /// Asymmetry `a`.
    pub asymmetry: f64,
    /// Wall-sphere diameter [m].
    pub sphere_diameter: f64,
    /// Base and wall material index.
    pub base_material: usize,
    /// Device length `L = teeth w` [m].
    pub length: f64,
    /// Width [m].
    pub width: f64,
    /// Height [m].
    pub height: f64,
    /// Along the device.
    pub ends: Bounds,
    /// Across it.
    pub sides: Bounds,
    /// `Gamma`.
    pub gamma: f64,
    /// Frequency [Hz].
    pub frequency: f64,
    /// Amplitude `A = Gamma g / (4 pi^2 f^2)` [m].
    pub amplitude: f64,
    /// Gravity [m/s^2].
    pub gravity: f64,
    /// Placement solid fraction.
    pub packing: f64,
    /// Placement `[x_lo, x_hi]` [m].
    pub region: [f64; 2],
    /// Simulated time [s].
    pub duration: f64,
    /// Rayleigh fraction.
    pub rayleigh_fraction: f64,
    /// Realisations.
    pub replicas: usize,
    /// Periods between samples.
    pub sample_periods: u64,
    /// Samples between two distributions (0: none).
    pub distribution_every: u64,
    /// Distribution bins.
    pub bins: usize,
    /// Samples between VTK frames (0: none).
    pub vtk_every: u64,
    /// VTK encoding.
    pub vtk_binary: bool,
    /// Transient left out of the fits [s].
    pub transient: f64,
    /// Blocks per realisation.
    pub blocks: usize,
    /// Reference time of the source's distances [s].
    pub reference_time: f64,
    /// Warnings found while validating (Gamma below 1).
    pub warnings: Vec<String>,
    /// Whether the base is the wall-sphere sawtooth (`base.kind = "spheres"`).
    #[serde(default = "yes", skip_serializing_if = "super::mesh::is_true")]
    pub base_spheres: bool,
    /// Triangle-mesh walls.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub meshes: Vec<crate::framework::mesh::MeshSpec>,
}

fn yes() -> bool {
    true
}

impl RatchetCase {
    /// Vibration period [s].
    pub fn period(&self) -> f64 {
        1.0 / self.frequency
    }

    /// Time between samples [s].
    pub fn sample_interval(&self) -> f64 {
        self.sample_periods as f64 * self.period()
    }

    /// Samples of a realisation.
    pub fn samples(&self) -> u64 {
        (self.duration / self.sample_interval()).round() as u64
    }

    /// Free particles.
    pub fn particle_count(&self) -> usize {
        self.species.iter().map(|s| s.count).sum()
    }

    /// Total solid volume [m^3].
    pub fn solid_volume(&self) -> f64 {
        self.species
            .iter()
            .map(|s| s.count as f64 * sphere_volume(s.diameter))
            .sum()
    }

    /// Density of species `s` [kg/m^3].
    pub fn density(&self, s: usize) -> f64 {
        self.materials[self.species[s].material].density
    }

    /// The largest time step the particles allow: `rayleigh_fraction` of the smallest
    /// Rayleigh time of the free species (the wall spheres are infinitely heavy and do not
    /// limit it) [s].
    pub fn dt_limit(&self) -> f64 {
        self.species
            .iter()
            .map(|s| dem::integrate::rayleigh_time(&self.materials[s.material], 0.5 * s.diameter))
            .fold(f64::INFINITY, f64::min)
            * self.rayleigh_fraction
    }

    /// Steps per vibration period: the period divided into whole steps no longer than
    /// [`Self::dt_limit`], so that every sample falls on the same phase.
    pub fn steps_per_period(&self) -> u64 {
        (self.period() / self.dt_limit()).ceil().max(1.0) as u64
    }

    /// The time step [s].
    pub fn dt(&self) -> f64 {
        self.period() / self.steps_per_period() as f64
    }
}

/// Volume of a sphere of diameter `d`.
pub fn sphere_volume(d: f64) -> f64 {
    std::f64::consts::PI / 6.0 * d * d * d
}

pub use super::resolve::parse;
