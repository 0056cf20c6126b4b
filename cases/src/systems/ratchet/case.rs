//! The ratchet case file: the framework's header (`version = 1`, `system = "ratchet"`), then
//! `[materials.NAME]` (read straight into [`dem::Material`]), `[contact]`, `[mixture]`,
//! `[base]`, `[box]`, `[vibration]`, `[initial]`, `[run]`, `[output]`, `[analysis]`, resolved
//! into a validated [`RatchetCase`] in SI units. Lengths of `[base]`, `[box]` and
//! `initial.region` are in units of `d`, the largest diameter of the mixture (the source's
//! scale: `h/d`, `L = 60 d`). Every error names the file, the line and the field with the
//! allowed range. The fields are documented in docs/cases.md ("Vibrating ratchet").

use crate::framework::casefile::{CaseError, End, Fields, parse_raw};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;
use toml::Spanned;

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
    pub materials: BTreeMap<String, Spanned<dem::Material>>,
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
}

/// `[contact]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawContact {
    /// `hertz_restitution`, `elastic` or `linear`.
    pub model: Spanned<String>,
    /// Normal stiffness [N/m] of the `linear` model.
    pub stiffness: Option<Spanned<f64>>,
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

/// Normal contact model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum ContactModel {
    /// Hertz with restitution damping (LIGGGHTS), the default.
    HertzRestitution,
    /// The source's `elastic` Hertz model with its viscous damping `gamma_n`.
    Elastic,
    /// Linear spring-dashpot of stiffness [N/m].
    Linear(f64),
}

impl ContactModel {
    /// The engine's contact law.
    pub fn law(self) -> dem::ContactLaw {
        match self {
            ContactModel::HertzRestitution => dem::ContactLaw::hertz_restitution(),
            ContactModel::Elastic => dem::ContactLaw::elastic(),
            ContactModel::Linear(k) => dem::ContactLaw::linear(k),
        }
    }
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
    /// Materials: (name, material).
    pub materials: Vec<(String, dem::Material)>,
    /// Normal contact model.
    pub contact: ContactModel,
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
        self.materials[self.species[s].material].1.density
    }

    /// The largest time step the particles allow: `rayleigh_fraction` of the smallest
    /// Rayleigh time of the free species (the wall spheres are infinitely heavy and do not
    /// limit it) [s].
    pub fn dt_limit(&self) -> f64 {
        self.species
            .iter()
            .map(|s| dem::integrate::rayleigh_time(&self.materials[s.material].1, 0.5 * s.diameter))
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

fn bounds(f: &Fields<'_>, v: &Option<Spanned<String>>, field: &str) -> Result<Bounds, CaseError> {
    match v {
        None => Ok(Bounds::Periodic),
        Some(s) => match s.get_ref().as_str() {
            "periodic" => Ok(Bounds::Periodic),
            "walls" => Ok(Bounds::Walls),
            other => Err(f.err(
                Some(s.span()),
                field,
                format!("\"{other}\""),
                "\"periodic\" or \"walls\"",
            )),
        },
    }
}

/// Parses and validates a ratchet case file.
pub fn parse(text: &str, path: &Path) -> Result<RatchetCase, CaseError> {
    let raw: RawRatchet = parse_raw(text, path)?;
    let f = Fields::new(text, path);
    f.version(&raw.version)?;
    f.system("system", &raw.system, "ratchet")?;
    let name = f.name(&raw.name, "ratchet")?;
    let seed = f.int(&raw.seed, "seed", 0, i64::MAX)? as u64;
    let mut warnings = Vec::new();

    // materials
    let mut names = Vec::new();
    let mut materials = Vec::new();
    for (n, m) in &raw.materials {
        m.get_ref().validate(materials.len()).map_err(|e| {
            f.err(
                Some(m.span()),
                &format!("materials.{n}"),
                "(table)",
                &e.to_string(),
            )
        })?;
        names.push(n.clone());
        materials.push((n.clone(), *m.get_ref()));
    }
    let material = |v: &Spanned<String>, field: &str| -> Result<usize, CaseError> {
        names.iter().position(|n| n == v.get_ref()).ok_or_else(|| {
            f.err(
                Some(v.span()),
                field,
                format!("\"{}\"", v.get_ref()),
                &format!("one of the [materials] tables: {}", names.join(", ")),
            )
        })
    };

    // contact
    let c = &raw.contact;
    let contact = match c.model.get_ref().as_str() {
        "hertz_restitution" => ContactModel::HertzRestitution,
        "elastic" => ContactModel::Elastic,
        "linear" => match &c.stiffness {
            Some(k) => ContactModel::Linear(f.positive(k, "contact.stiffness", " N/m")?),
            None => {
                return Err(f.err(
                    Some(c.model.span()),
                    "contact.stiffness",
                    "(missing)",
                    "a stiffness > 0 N/m for the linear model",
                ));
            }
        },
        other => {
            return Err(f.err(
                Some(c.model.span()),
                "contact.model",
                format!("\"{other}\""),
                "\"hertz_restitution\", \"elastic\" or \"linear\"",
            ));
        }
    };

    // mixture
    let sp = raw.mixture.species.get_ref();
    if sp.len() != 2 {
        return Err(f.err(
            Some(raw.mixture.species.span()),
            "mixture.species",
            format!("{} species", sp.len()),
            "exactly 2 species (a binary mixture)",
        ));
    }
    let layers = f.range(
        &raw.mixture.layers,
        "mixture.layers",
        End::Open(0.0),
        End::Closed(1000.0),
        " layers",
    )?;
    let mut species = Vec::new();
    for (i, s) in sp.iter().enumerate() {
        let field = |k: &str| format!("mixture.species[{i}].{k}");
        if species
            .iter()
            .any(|o: &SpeciesSpec| &o.name == s.name.get_ref())
        {
            return Err(f.err(
                Some(s.name.span()),
                &field("name"),
                format!("\"{}\"", s.name.get_ref()),
                "a name no other species has",
            ));
        }
        species.push(SpeciesSpec {
            name: s.name.get_ref().clone(),
            diameter: f.range(
                &s.diameter,
                &field("diameter"),
                End::Open(0.0),
                End::Closed(1.0),
                " m",
            )?,
            material: material(&s.material, &field("material"))?,
            volume_fraction: f.range(
                &s.volume_fraction,
                &field("volume_fraction"),
                End::Open(0.0),
                End::Open(1.0),
                "",
            )?,
            count: 0,
        });
    }
    let vf: f64 = species.iter().map(|s| s.volume_fraction).sum();
    if (vf - 1.0).abs() > 1e-6 {
        return Err(f.err(
            Some(sp[1].volume_fraction.span()),
            "mixture.species[1].volume_fraction",
            sp[1].volume_fraction.get_ref(),
            &format!(
                "{} (the volume fractions add up to 1)",
                1.0 - species[0].volume_fraction
            ),
        ));
    }
    let d = species.iter().map(|s| s.diameter).fold(0.0, f64::max);

    // base
    let b = &raw.base;
    let teeth = f.int(&b.teeth, "base.teeth", 1, 100_000)? as usize;
    let tooth_length = f.opt(&b.tooth_length, 3.0, |v| {
        f.range(
            v,
            "base.tooth_length",
            End::Open(0.0),
            End::Closed(1e4),
            " d",
        )
    })? * d;
    let asymmetry = f.opt(&b.asymmetry, 0.9, |v| {
        f.range(v, "base.asymmetry", End::Open(0.0), End::Open(1.0), "")
    })?;
    let sphere_diameter = f.opt(&b.sphere_diameter, 0.5, |v| {
        f.range(
            v,
            "base.sphere_diameter",
            End::Closed(0.1),
            End::Closed(2.0),
            " d",
        )
    })? * d;
    let base_material = material(&b.material, "base.material")?;

    // box
    let bx = &raw.sim_box;
    let width = f.opt(&bx.width, 5.0, |v| {
        f.range(v, "box.width", End::Closed(2.5), End::Closed(1e4), " d")
    })? * d;
    let height = f.opt(&bx.height, 100.0, |v| {
        f.range(v, "box.height", End::Closed(5.0), End::Closed(1e5), " d")
    })? * d;
    let tooth_height = f.range(
        &b.tooth_height,
        "base.tooth_height",
        End::Closed(0.0),
        End::Open(height / d),
        " d (a tooth lower than the box height `box.height`)",
    )? * d;
    let ends = bounds(&f, &bx.ends, "box.ends")?;
    let sides = bounds(&f, &bx.sides, "box.sides")?;
    let length = teeth as f64 * tooth_length;
    if length < 2.5 * d {
        return Err(f.err(
            Some(b.teeth.span()),
            "base.teeth",
            teeth,
            &format!(
                "at least {} teeth of this length (a device at least 2.5 d long)",
                (2.5 * d / tooth_length).ceil()
            ),
        ));
    }

    // vibration
    let v = &raw.vibration;
    let gamma = f.range(
        &v.gamma,
        "vibration.gamma",
        End::Open(0.0),
        End::Closed(100.0),
        "",
    )?;
    let frequency = f.range(
        &v.frequency,
        "vibration.frequency",
        End::Open(0.0),
        End::Closed(1e4),
        " Hz",
    )?;
    let gravity = f.opt(&v.gravity, 9.81, |g| {
        f.range(
            g,
            "vibration.gravity",
            End::Open(0.0),
            End::Closed(1e3),
            " m/s^2",
        )
    })?;
    if gamma < 1.0 {
        let line = crate::framework::casefile::line_of(text, v.gamma.span().start);
        warnings.push(format!(
            "{}:{line}: `vibration.gamma` = {gamma} is below 1: the base's acceleration never \
             exceeds gravity, the bed does not take off and no drift is expected",
            path.display()
        ));
    }
    let amplitude = gamma * gravity / (4.0 * std::f64::consts::PI.powi(2) * frequency.powi(2));

    // counts from the loading N_h = sum n_i d_i^2 / (L W)
    let per_volume: f64 = species
        .iter()
        .map(|s| s.volume_fraction / sphere_volume(s.diameter) * s.diameter.powi(2))
        .sum();
    let volume = layers * length * width / per_volume;
    for s in &mut species {
        s.count = (s.volume_fraction * volume / sphere_volume(s.diameter)).round() as usize;
    }
    let total: usize = species.iter().map(|s| s.count).sum();
    if species.iter().any(|s| s.count == 0) || total > 5_000_000 {
        return Err(f.err(
            Some(raw.mixture.layers.span()),
            "mixture.layers",
            layers,
            &format!("a loading that gives 1 to 5000000 spheres of each species ({total} now)"),
        ));
    }

    // initial
    let ini = &raw.initial;
    let packing = f.opt(&ini.packing, 0.3, |v| {
        f.range(
            v,
            "initial.packing",
            End::Closed(0.01),
            End::Closed(0.5),
            "",
        )
    })?;
    let region = match &ini.region {
        None => [0.0, length],
        Some(r) => {
            let x = r.get_ref();
            if x.len() != 2 || !(x[0] >= 0.0 && x[1] <= length / d && x[1] - x[0] >= 2.0) {
                return Err(f.err(
                    Some(r.span()),
                    "initial.region",
                    format!("{x:?}"),
                    &format!(
                        "[x_lo, x_hi] in d with 0 <= x_lo, x_hi - x_lo >= 2, x_hi <= {}",
                        length / d
                    ),
                ));
            }
            [x[0] * d, x[1] * d]
        }
    };

    // run
    let r = &raw.run;
    let rayleigh_fraction = f.opt(&r.rayleigh_fraction, 0.2, |v| {
        f.range(
            v,
            "run.rayleigh_fraction",
            End::Open(0.0),
            End::Closed(1.0),
            "",
        )
    })?;
    let replicas = match &r.replicas {
        None => 1,
        Some(n) => f.int(n, "run.replicas", 1, 1000)? as usize,
    };
    let out = &raw.output;
    let sample_periods = match &out.sample_periods {
        None => 1,
        Some(n) => f.int(n, "output.sample_periods", 1, 1_000_000)? as u64,
    };
    let sample_interval = sample_periods as f64 / frequency;
    f.positive(&r.duration, "run.duration", " s")?;
    let samples = f.multiple(
        &r.duration,
        "run.duration",
        *r.duration.get_ref(),
        sample_interval,
        "sample intervals",
    )?;
    if samples > 10_000_000 {
        return Err(f.err(
            Some(r.duration.span()),
            "run.duration",
            r.duration.get_ref(),
            "at most 1e7 sample intervals",
        ));
    }
    let duration = samples as f64 * sample_interval;
    let every = |v: &Option<Spanned<f64>>, field: &str, default: f64| -> Result<u64, CaseError> {
        match v {
            None if default == 0.0 => Ok(0),
            None => Ok(((default / sample_interval).round() as u64).max(1)),
            Some(s) if *s.get_ref() == 0.0 => Ok(0),
            Some(s) => f.multiple(s, field, *s.get_ref(), sample_interval, "sample intervals"),
        }
    };
    let distribution_every = every(
        &out.distribution_interval,
        "output.distribution_interval",
        1.0,
    )?;
    let vtk_every = every(&out.vtk_interval, "output.vtk_interval", 0.0)?;
    let bins = match &out.bins {
        None => teeth,
        Some(n) => f.int(n, "output.bins", 1, 100_000)? as usize,
    };
    let vtk_binary = match &out.vtk_encoding {
        None => true,
        Some(s) => match s.get_ref().as_str() {
            "binary" => true,
            "ascii" => false,
            other => {
                return Err(f.err(
                    Some(s.span()),
                    "output.vtk_encoding",
                    format!("\"{other}\""),
                    "\"ascii\" or \"binary\"",
                ));
            }
        },
    };

    // analysis
    let a = &raw.analysis;
    let transient = f.opt(&a.transient, 0.1 * duration, |v| {
        f.range(
            v,
            "analysis.transient",
            End::Closed(0.0),
            End::Open(duration),
            " s (shorter than `run.duration`)",
        )
    })?;
    let blocks = match &a.blocks {
        None => 5,
        Some(n) => f.int(n, "analysis.blocks", 2, 10_000)? as usize,
    };
    let steady = ((duration - transient) / sample_interval).floor() as usize;
    if steady < blocks {
        return Err(f.err(
            a.blocks.as_ref().map(|b| b.span()),
            "analysis.blocks",
            blocks,
            &format!(
                "at most {steady} blocks (the samples after `analysis.transient`), or a longer \
                 `run.duration`"
            ),
        ));
    }
    let reference_time = f.opt(&a.reference_time, 200.0, |v| {
        f.positive(v, "analysis.reference_time", " s")
    })?;

    let case = RatchetCase {
        name,
        description: raw.description.clone().unwrap_or_default(),
        seed,
        materials,
        contact,
        layers,
        species,
        d,
        teeth,
        tooth_height,
        tooth_length,
        asymmetry,
        sphere_diameter,
        base_material,
        length,
        width,
        height,
        ends,
        sides,
        gamma,
        frequency,
        amplitude,
        gravity,
        packing,
        region,
        duration,
        rayleigh_fraction,
        replicas,
        sample_periods,
        distribution_every,
        bins,
        vtk_every,
        vtk_binary,
        transient,
        blocks,
        reference_time,
        warnings,
    };
    // room for the bed above the teeth and the vibration
    let slab = case.solid_volume() / (packing * (region[1] - region[0]) * width);
    let need = tooth_height + 2.0 * amplitude + slab + 3.0 * d;
    if need > height {
        return Err(f.err(
            bx.height.as_ref().map(|h| h.span()),
            "box.height",
            height / d,
            &format!(
                "at least {:.1} d (teeth, twice the amplitude and the placement slab)",
                need / d
            ),
        ));
    }
    Ok(case)
}
