//! The finite-chute case file: raw serde types (`deny_unknown_fields`, spanned values) and
//! their resolution into [`FiniteChuteCase`] (SI units, every value checked, the geometry's
//! consistency checked: tray below the chute exit, gate inside the hopper, chute longer than
//! the hopper mouth, the charge fits in the hopper). Fields: docs/cases.md, "Finite chute".

use crate::framework::casefile::{CaseError, End, Fields, parse_raw};
use crate::framework::materials::{ContactRules, MaterialSpec, RawContact, RawMaterial};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::path::Path;
use toml::Spanned;

/// The embedded default case (the source's dimensions, Fig. 27).
pub const FINITE_CHUTE_TOML: &str = include_str!("../../../cases/finite_chute.toml");

/// The case file as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawCase {
    version: Spanned<i64>,
    system: Spanned<String>,
    name: Option<Spanned<String>>,
    #[allow(dead_code)]
    description: Option<String>,
    seed: Spanned<i64>,
    materials: BTreeMap<String, RawMaterial>,
    contact: RawContact,
    mixture: RawMixture,
    hopper: RawHopper,
    gate: RawGate,
    chute: RawChute,
    tray: RawTray,
    run: RawRun,
    output: RawOutput,
    #[serde(default)]
    compare: RawCompare,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMixture {
    species: Vec<RawSpecies>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpecies {
    name: Spanned<String>,
    diameter: Spanned<f64>,
    count: Option<Spanned<i64>>,
    mass: Option<Spanned<f64>>,
    material: Spanned<String>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawHopper {
    width: Spanned<f64>,
    height: Spanned<f64>,
    bottom: Spanned<f64>,
    offset: Option<Spanned<f64>>,
    packing: Option<Spanned<f64>>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGate {
    height: Spanned<f64>,
    open_time: Spanned<f64>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawChute {
    length: Spanned<f64>,
    angle: Spanned<f64>,
    wall_diameter: Spanned<f64>,
    width: Spanned<f64>,
    side_walls: Option<bool>,
    material: Spanned<String>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTray {
    level: Spanned<f64>,
    width: Spanned<f64>,
    bins: Spanned<i64>,
    bin_height: Spanned<f64>,
    start: Option<Spanned<f64>>,
    relative_to: Option<Spanned<String>>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRun {
    time_limit: Spanned<f64>,
    time_step: Option<Spanned<f64>>,
    rayleigh_fraction: Option<Spanned<f64>>,
    replicas: Option<Spanned<i64>>,
    settle_speed: Option<Spanned<f64>>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawOutput {
    sample_interval: Spanned<f64>,
    slice_width: Option<Spanned<f64>>,
    vtk_interval: Option<Spanned<f64>>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCompare {
    measured: Option<Spanned<String>>,
    model: Option<Spanned<String>>,
}

/// One species of the resolved case.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Species {
    /// Name.
    pub name: String,
    /// Diameter [m].
    pub diameter: f64,
    /// Number of spheres.
    pub count: usize,
    /// Index into [`FiniteChuteCase::materials`].
    pub material: usize,
}

/// The resolved, validated case (SI units). Coordinates: x horizontal downstream, y across
/// the flow, z up; the chute hinge (its upper end) at the origin.
#[derive(Debug, Clone, Serialize)]
pub struct FiniteChuteCase {
    /// Name (output folder).
    pub name: String,
    /// Seed of the placement (replica `k` uses `seed + k`).
    pub seed: u64,
    /// Materials.
    pub materials: Vec<MaterialSpec>,
    /// The engine's contact law from `[contact]`.
    pub contact: dem::ContactLaw,
    /// The mixture, in the case file's order.
    pub species: Vec<Species>,
    /// Hopper width along x [m].
    pub hopper_width: f64,
    /// Hopper wall height above its bottom [m].
    pub hopper_height: f64,
    /// Hopper bottom above the hinge [m].
    pub hopper_bottom: f64,
    /// x of the hopper's upstream wall [m].
    pub hopper_offset: f64,
    /// Solid fraction of the random placement.
    pub packing: f64,
    /// Gate height above the hinge [m].
    pub gate_height: f64,
    /// Time the gate opens [s].
    pub gate_open: f64,
    /// Chute length [m].
    pub length: f64,
    /// Chute angle from the horizontal [degrees].
    pub angle_deg: f64,
    /// Diameter of the wall spheres [m].
    pub wall_diameter: f64,
    /// Width across the flow [m].
    pub width: f64,
    /// Side walls (planes) instead of a periodic width.
    pub side_walls: bool,
    /// Material of the walls.
    pub wall_material: usize,
    /// Tray level below the hinge [m] (resolved from `tray.relative_to`).
    pub tray_level: f64,
    /// What `tray.level` and `tray.start` were measured from in the case file.
    pub tray_anchor: TrayAnchor,
    /// Tray width along x [m].
    pub tray_width: f64,
    /// Number of bins.
    pub bins: usize,
    /// Bin (divider) height [m].
    pub bin_height: f64,
    /// x of the tray's chute-side end [m] (from the hinge, resolved from `tray.relative_to`).
    pub tray_start: f64,
    /// Time limit [s].
    pub time_limit: f64,
    /// Time step [s] (`None`: Rayleigh fraction).
    pub time_step: Option<f64>,
    /// Fraction of the Rayleigh time for the time step.
    pub rayleigh_fraction: f64,
    /// Replicas.
    pub replicas: usize,
    /// Speed below which a sphere under the bin rim counts as settled [m/s].
    pub settle_speed: f64,
    /// Time between samples [s].
    pub sample_interval: f64,
    /// Width of the mid-chute slice of the velocity profile [m].
    pub slice_width: f64,
    /// Time between VTK frames [s] (0: none).
    pub vtk_interval: f64,
    /// Measured mass-fraction CSV to compare with (relative to the case file).
    pub measured: Option<std::path::PathBuf>,
    /// A model fitted to a periodic chute of the same mixture (`compare.model`, a
    /// `fit.json`): the 2D steady solver's L_crit beside eq. 4.9's.
    pub periodic_fit: Option<super::periodic_fit::PeriodicFit>,
}

/// The point the case file's `tray.level` and `tray.start` are measured from.
///
/// `Hinge` (the default) is the source's: its tray levels 1-3 are depths below the chute
/// hinge (Fig. 27). `Exit` measures the level below the chute's lower end and the start along
/// x from it, so that a length sweep keeps the falling height and the tray's place under the
/// stream unchanged, as the source's sweep of Fig. 40 says it does ("falling height ...
/// unchanged"), which a tray fixed below the hinge cannot: a 7 m chute at 45 degrees ends
/// 4.95 m below the hinge.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TrayAnchor {
    /// Level below the hinge, start from the hinge.
    Hinge,
    /// Level below the chute exit, start from the exit's x.
    Exit,
}

impl FiniteChuteCase {
    /// Chute angle [rad].
    pub fn angle(&self) -> f64 {
        self.angle_deg.to_radians()
    }

    /// The chute's lower end (x, z) [m].
    pub fn exit(&self) -> (f64, f64) {
        (
            self.length * self.angle().cos(),
            -self.length * self.angle().sin(),
        )
    }

    /// Mass of one sphere of species `s` [kg].
    pub fn sphere_mass(&self, s: usize) -> f64 {
        let sp = &self.species[s];
        self.materials[sp.material].density * PI / 6.0 * sp.diameter.powi(3)
    }

    /// Number of flowing spheres.
    pub fn flowing_count(&self) -> usize {
        self.species.iter().map(|s| s.count).sum()
    }

    /// Solid volume of the charge [m^3].
    pub fn solid_volume(&self) -> f64 {
        self.species
            .iter()
            .map(|s| s.count as f64 * PI / 6.0 * s.diameter.powi(3))
            .sum()
    }

    /// Index of the largest and of the smallest species.
    pub fn large_small(&self) -> (usize, usize) {
        let by = |f: fn(f64, f64) -> bool| {
            (0..self.species.len())
                .reduce(|a, b| {
                    if f(self.species[b].diameter, self.species[a].diameter) {
                        b
                    } else {
                        a
                    }
                })
                .unwrap_or(0)
        };
        (by(|b, a| b > a), by(|b, a| b < a))
    }

    /// Largest flowing diameter [m].
    pub fn d_max(&self) -> f64 {
        self.species.iter().map(|s| s.diameter).fold(0.0, f64::max)
    }

    /// Inner width of the hopper along x (between the wall spheres' surfaces) [m].
    pub fn hopper_inner(&self) -> f64 {
        self.hopper_width - self.wall_diameter
    }

    /// Height of the random placement above the gate [m].
    pub fn fill_height(&self) -> f64 {
        self.solid_volume() / (self.packing * (self.hopper_inner() - self.d_max()) * self.width)
            + self.d_max()
    }

    /// The time step the engine will use [s].
    pub fn expected_dt(&self) -> f64 {
        let r_min = self
            .species
            .iter()
            .map(|s| 0.5 * s.diameter)
            .fold(0.5 * self.wall_diameter, f64::min);
        self.time_step.unwrap_or_else(|| {
            self.materials
                .iter()
                .map(|m| {
                    let g = m.youngs_modulus / (2.0 * (1.0 + m.poisson_ratio));
                    PI * r_min / (0.1631 * m.poisson_ratio + 0.8766) * (m.density / g).sqrt()
                })
                .fold(f64::INFINITY, f64::min)
                * self.rayleigh_fraction
        })
    }
}

/// Parses and validates the text of a case file (`path` names it in errors).
pub fn parse_case(text: &str, path: &Path) -> Result<FiniteChuteCase, CaseError> {
    let raw: RawCase = parse_raw(text, path)?;
    let f = Fields::new(text, path);
    f.version(&raw.version)?;
    f.system("system", &raw.system, super::NAME)?;
    let name = f.name(&raw.name, "finite_chute")?;
    let seed = f.int(&raw.seed, "seed", 0, i64::MAX / 2)? as u64;
    let materials = f.materials(&raw.materials)?;
    let contact = f.contact(
        &raw.contact,
        ContactRules {
            plastic: true,
            rolling: false,
            system: "finite chute",
        },
        materials.iter().any(|m| m.yield_stress.is_finite()),
    )?;
    let mat_index = |v: &Spanned<String>, field: &str| -> Result<usize, CaseError> {
        materials
            .iter()
            .position(|m| &m.name == v.get_ref())
            .ok_or_else(|| {
                let names: Vec<String> = materials
                    .iter()
                    .map(|m| format!("\"{}\"", m.name))
                    .collect();
                f.err(
                    Some(v.span()),
                    field,
                    format!("\"{}\"", v.get_ref()),
                    &names.join(", "),
                )
            })
    };
    if raw.mixture.species.is_empty() {
        return Err(f.err(None, "mixture.species", "(none)", "at least one species"));
    }
    let mut species: Vec<Species> = Vec::new();
    for (k, s) in raw.mixture.species.iter().enumerate() {
        let fld = |x: &str| format!("mixture.species[{k}].{x}");
        let diameter = f.range(
            &s.diameter,
            &fld("diameter"),
            End::Open(0.0),
            End::Closed(1.0),
            " m",
        )?;
        let material = mat_index(&s.material, &fld("material"))?;
        if species.iter().any(|o| &o.name == s.name.get_ref()) {
            return Err(f.err(
                Some(s.name.span()),
                &fld("name"),
                format!("\"{}\"", s.name.get_ref()),
                "a name no other species has",
            ));
        }
        let count = match (&s.count, &s.mass) {
            (Some(c), None) => f.int(c, &fld("count"), 1, 10_000_000)? as usize,
            (None, Some(m)) => {
                let m = f.positive(m, &fld("mass"), " kg")?;
                let one = materials[material].density * PI / 6.0 * diameter.powi(3);
                ((m / one).round() as usize).max(1)
            }
            _ => {
                return Err(f.err(
                    Some(s.name.span()),
                    &fld("count"),
                    "(count and mass both given, or neither)",
                    "exactly one of `count` (spheres) and `mass` (kg)",
                ));
            }
        };
        species.push(Species {
            name: s.name.get_ref().clone(),
            diameter,
            count,
            material,
        });
    }
    let h = &raw.hopper;
    let hopper_width = f.positive(&h.width, "hopper.width", " m")?;
    let hopper_height = f.positive(&h.height, "hopper.height", " m")?;
    let hopper_bottom = f.range(
        &h.bottom,
        "hopper.bottom",
        End::Open(0.0),
        End::Open(100.0),
        " m",
    )?;
    let hopper_offset = f.opt(&h.offset, 0.0, |v| {
        f.range(v, "hopper.offset", End::Closed(0.0), End::Open(100.0), " m")
    })?;
    let packing = f.opt(&h.packing, 0.35, |v| {
        f.range(v, "hopper.packing", End::Open(0.0), End::Closed(0.5), "")
    })?;
    let c = &raw.chute;
    let length = f.range(
        &c.length,
        "chute.length",
        End::Open(0.0),
        End::Closed(100.0),
        " m",
    )?;
    let angle_deg = f.range(
        &c.angle,
        "chute.angle",
        End::Open(0.0),
        End::Open(90.0),
        " degrees",
    )?;
    let wall_diameter = f.range(
        &c.wall_diameter,
        "chute.wall_diameter",
        End::Open(0.0),
        End::Closed(0.1),
        " m",
    )?;
    let width = f.positive(&c.width, "chute.width", " m")?;
    let wall_material = mat_index(&c.material, "chute.material")?;
    let g = &raw.gate;
    let gate_height = f.positive(&g.height, "gate.height", " m")?;
    let gate_open = f.range(
        &g.open_time,
        "gate.open_time",
        End::Closed(0.0),
        End::Open(1e6),
        " s",
    )?;
    let t = &raw.tray;
    let tray_anchor = match &t.relative_to {
        None => TrayAnchor::Hinge,
        Some(a) => match a.get_ref().as_str() {
            "hinge" => TrayAnchor::Hinge,
            "exit" => TrayAnchor::Exit,
            other => {
                return Err(f.err(
                    Some(a.span()),
                    "tray.relative_to",
                    format!("\"{other}\""),
                    "\"hinge\" (level below the hinge, start from it) or \"exit\" (from the chute's lower end)",
                ));
            }
        },
    };
    let (x_exit, z_exit) = (
        length * angle_deg.to_radians().cos(),
        -length * angle_deg.to_radians().sin(),
    );
    let (x_anchor, depth_anchor) = match tray_anchor {
        TrayAnchor::Hinge => (0.0, 0.0),
        TrayAnchor::Exit => (x_exit, -z_exit),
    };
    let tray_level = depth_anchor + f.positive(&t.level, "tray.level", " m")?;
    let tray_width = f.positive(&t.width, "tray.width", " m")?;
    let bins = f.int(&t.bins, "tray.bins", 1, 10_000)? as usize;
    let bin_height = f.positive(&t.bin_height, "tray.bin_height", " m")?;
    let tray_start = x_anchor
        + f.opt(&t.start, 0.0, |v| {
            f.range(v, "tray.start", End::Open(-100.0), End::Open(100.0), " m")
        })?;
    let r = &raw.run;
    let time_limit = f.positive(&r.time_limit, "run.time_limit", " s")?;
    let time_step = match &r.time_step {
        None => None,
        Some(v) => Some(f.positive(v, "run.time_step", " s")?),
    };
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
        Some(v) => f.int(v, "run.replicas", 1, 1000)? as usize,
    };
    let settle_speed = f.opt(&r.settle_speed, 0.1, |v| {
        f.positive(v, "run.settle_speed", " m/s")
    })?;
    let o = &raw.output;
    let sample_interval = f.positive(&o.sample_interval, "output.sample_interval", " s")?;
    let slice_width = f.opt(&o.slice_width, 0.028, |v| {
        f.positive(v, "output.slice_width", " m")
    })?;
    let vtk_interval = f.opt(&o.vtk_interval, 0.0, |v| {
        f.range(
            v,
            "output.vtk_interval",
            End::Closed(0.0),
            End::Open(1e6),
            " s",
        )
    })?;
    let beside = |m: &Spanned<String>| {
        let p = Path::new(m.get_ref());
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            path.parent().unwrap_or(Path::new(".")).join(p)
        }
    };
    let measured = raw.compare.measured.as_ref().map(beside);
    let periodic_fit = match &raw.compare.model {
        Some(m) => Some(
            super::periodic_fit::PeriodicFit::load(&beside(m)).map_err(|e| {
                f.err(
                    Some(m.span()),
                    "compare.model",
                    format!("\"{}\"", m.get_ref()),
                    &format!("the fit.json of a periodic-chute fit (`segflow fit --out DIR`): {e}"),
                )
            })?,
        ),
        None => None,
    };
    let case = FiniteChuteCase {
        name,
        seed,
        materials,
        contact,
        species,
        hopper_width,
        hopper_height,
        hopper_bottom,
        hopper_offset,
        packing,
        gate_height,
        gate_open,
        length,
        angle_deg,
        wall_diameter,
        width,
        side_walls: c.side_walls.unwrap_or(false),
        wall_material,
        tray_level,
        tray_anchor,
        tray_width,
        bins,
        bin_height,
        tray_start,
        time_limit,
        time_step,
        rayleigh_fraction,
        replicas,
        settle_speed,
        sample_interval,
        slice_width,
        vtk_interval,
        measured,
        periodic_fit,
    };
    // geometry
    let d_max = case.d_max();
    if case.hopper_inner() < 2.0 * d_max {
        return Err(f.err(
            Some(h.width.span()),
            "hopper.width",
            hopper_width,
            &format!(
                "at least two largest diameters plus the wall spheres, >= {} m",
                2.0 * d_max + wall_diameter
            ),
        ));
    }
    if !(gate_height >= hopper_bottom && gate_height < hopper_bottom + hopper_height) {
        return Err(f.err(
            Some(g.height.span()),
            "gate.height",
            gate_height,
            &format!(
                "inside the hopper: [{hopper_bottom}, {}) m above the hinge (hopper.bottom to \
                 hopper.bottom + hopper.height)",
                hopper_bottom + hopper_height
            ),
        ));
    }
    if gate_open >= time_limit {
        return Err(f.err(
            Some(g.open_time.span()),
            "gate.open_time",
            gate_open,
            &format!("before run.time_limit = {time_limit} s"),
        ));
    }
    let mouth = hopper_offset + hopper_width;
    if x_exit < mouth {
        return Err(f.err(
            Some(c.length.span()),
            "chute.length",
            length,
            &format!(
                "a chute reaching past the hopper mouth (x = {mouth} m): length >= {:.4} m at \
                 {angle_deg} degrees",
                mouth / case.angle().cos()
            ),
        ));
    }
    let rim = -tray_level + bin_height;
    if rim > z_exit - d_max {
        let (written, least, what) = match tray_anchor {
            TrayAnchor::Hinge => (
                tray_level,
                -z_exit + bin_height + d_max,
                "below the hinge: exit depth + bin_height + one largest diameter; \
                 `tray.relative_to = \"exit\"` measures it from the exit",
            ),
            TrayAnchor::Exit => (
                tray_level + z_exit,
                bin_height + d_max,
                "below the exit (tray.relative_to = \"exit\"): bin_height + one largest diameter",
            ),
        };
        return Err(f.err(
            Some(t.level.span()),
            "tray.level",
            written,
            &format!(
                "a tray whose rim lies below the chute exit (z = {z_exit:.4} m): level > {least:.4} m \
                 ({what})"
            ),
        ));
    }
    if case.fill_height() > hopper_bottom + hopper_height - gate_height {
        return Err(f.err(
            Some(h.height.span()),
            "hopper.height",
            hopper_height,
            &format!(
                "room for the charge: it needs {:.4} m above the gate at packing {packing} \
                 (hopper.height >= {:.4} m, or a smaller charge)",
                case.fill_height(),
                case.fill_height() + gate_height - hopper_bottom
            ),
        ));
    }
    if !case.side_walls && width < 2.0 * (d_max + 0.5 * wall_diameter) {
        return Err(f.err(
            Some(c.width.span()),
            "chute.width",
            width,
            &format!(
                ">= {} m (periodic: two cut-off lengths)",
                2.0 * d_max + wall_diameter
            ),
        ));
    }
    if sample_interval < case.expected_dt() {
        return Err(f.err(
            Some(o.sample_interval.span()),
            "output.sample_interval",
            sample_interval,
            &format!(">= the time step {:.3e} s", case.expected_dt()),
        ));
    }
    Ok(case)
}
