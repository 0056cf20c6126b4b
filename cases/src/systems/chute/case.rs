//! The periodic-chute case file: a versioned TOML document (the framework's header,
//! `version = 1` and `system = "periodic_chute"`, [`crate::framework::casefile`]) parsed into
//! a plain serde struct ([`RawCase`], `deny_unknown_fields`) and then resolved and validated
//! into the runtime case ([`ChuteCase`], SI units, every value in range) by
//! [`super::resolve`]. Every error names the file, the line and the field, and gives the
//! allowed range. The fields are documented in `docs/cases.md`.

use serde::Deserialize;
use std::collections::BTreeMap;
use toml::Spanned;

pub use crate::framework::casefile::{CASE_VERSION, CaseError};
use crate::framework::materials::{MaterialSpec, RawContact, RawMaterial};

/// Most samples one profile window may average (`profile_interval / sample_interval`); they
/// are held in memory until the window closes.
pub const MAX_SAMPLES_PER_PROFILE: f64 = 1.0e4;

/// The default full-size case (section 4.4.2.4 of the source), embedded in the binary.
pub const PERIODIC_CHUTE_TOML: &str = include_str!("../../../cases/periodic_chute.toml");

/// The small, soft demo case that `segflow demo` runs, embedded in the binary.
pub const DEMO_TOML: &str = include_str!("../../../cases/demo.toml");

// ---------------------------------------------------------------------------------------
// Raw (serde) layer
// ---------------------------------------------------------------------------------------

/// The case file as written (format version 1).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawCase {
    /// Format version, must be 1.
    pub version: Spanned<i64>,
    /// The system, must be `periodic_chute`.
    pub system: Option<Spanned<String>>,
    /// The same key as `system`, the spelling of files written before the case framework.
    pub case: Option<Spanned<String>>,
    /// Short name used in reports and as dataset name.
    pub name: Option<Spanned<String>>,
    /// One-line description.
    pub description: Option<String>,
    /// Seed of the random placement (non-negative integer).
    pub seed: Spanned<i64>,
    /// Materials by name.
    pub materials: BTreeMap<String, RawMaterial>,
    /// Contact law.
    pub contact: RawContact,
    /// The mixture.
    pub mixture: RawMixture,
    /// The periodic box.
    #[serde(rename = "box")]
    pub sim_box: RawBox,
    /// The rough base.
    pub base: RawBase,
    /// Chute angle and gravity.
    pub flow: RawFlow,
    /// Initial state.
    #[serde(default)]
    pub initial: RawInitial,
    /// Duration and time step.
    pub run: RawRun,
    /// Output intervals.
    pub output: RawOutput,
    /// Post-run analysis.
    #[serde(default)]
    pub analysis: RawAnalysis,
}

/// `[mixture]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawMixture {
    /// The species, at least two.
    pub species: Vec<RawSpecies>,
    /// Bed depth [m] that fixes the particle numbers when species give `volume_fraction`.
    pub depth: Option<Spanned<f64>>,
}

/// `[[mixture.species]]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSpecies {
    /// Unique name.
    pub name: Spanned<String>,
    /// Diameter [m].
    pub diameter: Spanned<f64>,
    /// Number of spheres (exclusive with `volume_fraction`).
    pub count: Option<Spanned<i64>>,
    /// Share of the solid volume (exclusive with `count`; then `mixture.depth` is needed).
    pub volume_fraction: Option<Spanned<f64>>,
    /// Material name.
    pub material: Spanned<String>,
}

/// `[box]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawBox {
    /// Streamwise length [m] (x, periodic).
    pub length: Spanned<f64>,
    /// Spanwise width [m] (y, periodic).
    pub width: Spanned<f64>,
    /// Height of the simulation box [m] (z); default 3 x the initial placement height.
    pub height: Option<Spanned<f64>>,
}

/// `[base]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawBase {
    /// Diameter of the fixed base spheres [m].
    pub diameter: Spanned<f64>,
    /// Area fraction covered by the base spheres (random sequential placement).
    pub coverage: Spanned<f64>,
    /// Material name.
    pub material: Spanned<String>,
}

/// `[flow]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawFlow {
    /// Chute angle [degrees from the horizontal].
    pub angle: Spanned<f64>,
    /// Magnitude of gravity [m/s^2] (default 9.81).
    pub gravity: Option<Spanned<f64>>,
}

/// `[initial]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawInitial {
    /// Solid fraction of the random placement (default 0.3).
    pub packing: Option<Spanned<f64>>,
    /// Settling time under gravity normal to the base before the chute is tilted [s]
    /// (default 0.3).
    pub settle_time: Option<Spanned<f64>>,
    /// Start from a LAMMPS/LIGGGHTS data file (`write_data`) instead of the random placement
    /// and settling; path relative to the case file.
    pub from_data: Option<Spanned<String>>,
    /// Atom type of each species of `[[mixture.species]]`, in their order (default 1, 2, ...).
    pub species_types: Option<Spanned<Vec<i64>>>,
    /// Atom types that are the rough base: frozen wall particles (default: none).
    pub wall_types: Option<Spanned<Vec<i64>>>,
}

/// `[run]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawRun {
    /// Simulated flow time [s].
    pub duration: Spanned<f64>,
    /// Time step [s] (default: `rayleigh_fraction` of the Rayleigh time).
    pub time_step: Option<Spanned<f64>>,
    /// Fraction of the Rayleigh time for the time step (default 0.2).
    pub rayleigh_fraction: Option<Spanned<f64>>,
    /// Independent realisations (seeds `seed`, `seed + 1`, ...; default 1).
    pub replicas: Option<Spanned<i64>>,
}

/// `[output]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawOutput {
    /// Time between coarse-graining samples [s].
    pub sample_interval: Spanned<f64>,
    /// Time between dataset profiles (each the average of the samples in the interval) [s].
    pub profile_interval: Spanned<f64>,
    /// Number of depth bins (default: from `bin_width`).
    pub bins: Option<Spanned<i64>>,
    /// Bin width in large diameters (default 0.5), used when `bins` is not given.
    pub bin_width: Option<Spanned<f64>>,
    /// Also record the profiles at bin widths of 0.25, 0.5 and 1 large diameter and fit each
    /// (default false).
    pub width_study: Option<bool>,
    /// Time between VTK files [s] (0: none).
    pub vtk_interval: Option<Spanned<f64>>,
    /// VTK encoding: "ascii" (default) or "binary" (appended raw).
    pub vtk_encoding: Option<Spanned<String>>,
    /// Time between checkpoints [s] (0: none).
    pub checkpoint_interval: Option<Spanned<f64>>,
}

/// `[analysis]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawAnalysis {
    /// Species counted as small in `c` (default: the smallest species).
    pub small: Option<Spanned<Vec<String>>>,
    /// Tracer of the mixing indices: `small` or `large` (default `large`, as the source).
    pub tracer: Option<Spanned<String>>,
    /// Small diameter used by the model [m] (default: volume-weighted mean of the small group).
    pub d_small: Option<Spanned<f64>>,
    /// Large diameter used by the model [m] (default: volume-weighted mean of the others).
    pub d_large: Option<Spanned<f64>>,
    /// Whether to run the fit and diagnosis after the run (default true).
    pub fit: Option<bool>,
}

// ---------------------------------------------------------------------------------------
// Resolved layer
// ---------------------------------------------------------------------------------------

/// One species of the resolved case.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SpeciesSpec {
    /// Name.
    pub name: String,
    /// Diameter [m].
    pub diameter: f64,
    /// Number of spheres.
    pub count: usize,
    /// Index into [`ChuteCase::materials`].
    pub material: usize,
    /// Whether it counts as small in `c`.
    pub small: bool,
}

/// Which species are the tracer of IS, RSD and Lacey.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Tracer {
    /// The small group.
    Small,
    /// Everything not small (the source uses its 14 mm spheres).
    Large,
}

/// The validated periodic-chute case, SI units throughout.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ChuteCase {
    /// Short name.
    pub name: String,
    /// Description.
    pub description: String,
    /// Random seed.
    pub seed: u64,
    /// Materials.
    pub materials: Vec<MaterialSpec>,
    /// The engine's contact law (normal model, rolling resistance) from `[contact]`.
    pub contact: dem::ContactLaw,
    /// Species.
    pub species: Vec<SpeciesSpec>,
    /// Box length (x) [m].
    pub length: f64,
    /// Box width (y) [m].
    pub width: f64,
    /// Box height (z) [m]; `None`: derived from the placement.
    pub box_height: Option<f64>,
    /// Base sphere diameter [m].
    pub base_diameter: f64,
    /// Base area coverage.
    pub base_coverage: f64,
    /// Base material index.
    pub base_material: usize,
    /// Chute angle [degrees].
    pub angle_deg: f64,
    /// Gravity magnitude [m/s^2].
    pub gravity: f64,
    /// Placement solid fraction.
    pub packing: f64,
    /// Settling time [s].
    pub settle_time: f64,
    /// Flow duration [s].
    pub duration: f64,
    /// Time step [s], `None`: Rayleigh fraction.
    pub time_step: Option<f64>,
    /// Rayleigh fraction.
    pub rayleigh_fraction: f64,
    /// Sampling interval [s].
    pub sample_interval: f64,
    /// Profile interval [s].
    pub profile_interval: f64,
    /// Depth bins; `None`: from `bin_width` and the settled depth.
    pub bins: Option<usize>,
    /// Bin width in large diameters `d_large` (used when `bins` is `None`).
    pub bin_width: f64,
    /// Record and fit the width study (0.25, 0.5, 1 `d_large`).
    pub width_study: bool,
    /// Independent realisations.
    pub replicas: usize,
    /// VTK interval [s] (0: none).
    pub vtk_interval: f64,
    /// VTK encoding.
    pub vtk_encoding: dem::io::vtk::VtkEncoding,
    /// Checkpoint interval [s] (0: none).
    pub checkpoint_interval: f64,
    /// Mixing-index tracer.
    pub tracer: Tracer,
    /// Model small diameter [m].
    pub d_small: f64,
    /// Model large diameter [m].
    pub d_large: f64,
    /// Run fit and diagnosis after the run.
    pub fit: bool,
    /// Start from a data file (`initial.from_data`) instead of placement and settling.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub from_data: Option<FromData>,
}

/// `initial.from_data`: the initial state from a LAMMPS/LIGGGHTS data file.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FromData {
    /// The file (relative paths resolved against the case file's folder).
    pub path: std::path::PathBuf,
    /// Atom type of each species, in the order of [`ChuteCase::species`].
    pub species_types: Vec<u32>,
    /// Atom types of the frozen base (wall particles).
    pub wall_types: Vec<u32>,
}

impl ChuteCase {
    /// Species indices counted as small.
    pub fn small_species(&self) -> Vec<u32> {
        (0..self.species.len() as u32)
            .filter(|&s| self.species[s as usize].small)
            .collect()
    }

    /// Total number of flowing spheres.
    pub fn flowing_count(&self) -> usize {
        self.species.iter().map(|s| s.count).sum()
    }

    /// Total solid volume of the flowing spheres [m^3].
    pub fn solid_volume(&self) -> f64 {
        self.species
            .iter()
            .map(|s| s.count as f64 * sphere_volume(s.diameter))
            .sum()
    }

    /// Solid-volume share of the small group.
    pub fn small_volume_fraction(&self) -> f64 {
        let v: f64 = self
            .species
            .iter()
            .filter(|s| s.small)
            .map(|s| s.count as f64 * sphere_volume(s.diameter))
            .sum();
        v / self.solid_volume()
    }

    /// Expected depth of the settled bed at solid fraction 0.58 [m].
    pub fn nominal_depth(&self) -> f64 {
        self.solid_volume() / (NOMINAL_PACKING * self.length * self.width)
    }
}

/// Solid fraction assumed for a settled, flowing bed when counts follow from a depth.
pub const NOMINAL_PACKING: f64 = 0.58;

pub(super) fn sphere_volume(d: f64) -> f64 {
    std::f64::consts::PI / 6.0 * d * d * d
}
