//! The droplet case file: the framework's header (`version = 1`, `system = "droplet"`), then
//! `[beads]`, `[repulsion]`, `[thermostat]`, `[stabilisers]`, `[coulomb]`, `[run]` and
//! `[output]`, resolved into a validated [`DropletCase`] in DPD units (length `r_c`, mass of a
//! bead, energy `k_B T` of the target, time `r_c sqrt(m / k_B T)`). Every error names the
//! file, the line and the field with the allowed range. The fields are documented in
//! docs/cases.md ("DPD droplet").

use crate::framework::casefile::{CaseError, End, Fields, line_of, parse_raw};
use serde::{Deserialize, Serialize};
use std::path::Path;
use toml::Spanned;

/// The embedded droplet case: the source's numbers (Fig. 75).
pub const DROPLET_TOML: &str = include_str!("../../../cases/droplet.toml");
/// The reduced droplet case: the same set-up, 1/16 of the beads, minutes on 2 cores.
pub const DROPLET_REDUCED_TOML: &str = include_str!("../../../cases/droplet_reduced.toml");

/// Stabiliser beads: one at each corner of a cube around the droplet (Fig. 75).
pub const STABILISERS: usize = 8;

/// Largest bead density accepted (beads per `r_c^3`): DPD fluids use 3 to 5; at 10 a cell
/// of the cell list (`r_c^3`) holds 10 beads on average and a bead meets ~40 partners.
pub const MAX_DENSITY: f64 = 10.0;

/// Droplet volume fraction above which a cylinder spanning the periodic cube has less
/// interface than the sphere: `4 pi / 81`.
pub const SPHERE_CYLINDER_FRACTION: f64 = 4.0 * std::f64::consts::PI / 81.0;

/// The case file as written (format version 1).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawDroplet {
    /// Format version.
    pub version: Spanned<i64>,
    /// Must be `droplet`.
    pub system: Spanned<String>,
    /// Short name.
    pub name: Option<Spanned<String>>,
    /// One-line description.
    pub description: Option<String>,
    /// Seed of the placement and of the random forces (replica `k` uses `seed + k`).
    pub seed: Spanned<i64>,
    /// Bead counts and density.
    pub beads: RawBeads,
    /// Repulsions `a_ij`.
    pub repulsion: RawRepulsion,
    /// Thermostat and integrator.
    #[serde(default)]
    pub thermostat: RawThermostat,
    /// The charged beads.
    #[serde(default)]
    pub stabilisers: RawStabilisers,
    /// Screened Coulomb force between the stabilisers.
    pub coulomb: Option<RawCoulomb>,
    /// Time step, duration, replicas.
    pub run: RawRun,
    /// Outputs.
    #[serde(default)]
    pub output: RawOutput,
}

/// `[beads]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawBeads {
    /// Droplet beads.
    pub droplet: Spanned<i64>,
    /// Solvent beads.
    pub solvent: Spanned<i64>,
    /// Beads per unit volume (default 3).
    pub density: Option<Spanned<f64>>,
}

/// `[repulsion]`: `a_ij` in `k_B T / r_c` for the six pairs of bead types.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawRepulsion {
    /// Droplet-droplet.
    pub droplet: Spanned<f64>,
    /// Solvent-solvent.
    pub solvent: Spanned<f64>,
    /// Stabiliser-stabiliser.
    pub stabiliser: Spanned<f64>,
    /// Droplet-solvent.
    pub droplet_solvent: Spanned<f64>,
    /// Droplet-stabiliser.
    pub droplet_stabiliser: Spanned<f64>,
    /// Solvent-stabiliser.
    pub solvent_stabiliser: Spanned<f64>,
}

/// `[thermostat]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawThermostat {
    /// Target `k_B T` (default 1).
    pub kt: Option<Spanned<f64>>,
    /// Noise amplitude `sigma` (default 3).
    pub sigma: Option<Spanned<f64>>,
    /// Groot-Warren `lambda` (default 0.65).
    pub lambda: Option<Spanned<f64>>,
    /// Allowed relative deviation of the kinetic temperature, window mean (default 0.05).
    pub temperature_tolerance: Option<Spanned<f64>>,
    /// Steps per window of the temperature check (default 500).
    pub temperature_window: Option<Spanned<i64>>,
}

/// `[stabilisers]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawStabilisers {
    /// Charge of each stabiliser (default 0: uncharged).
    pub charge: Option<Spanned<f64>>,
    /// Half edge of the cube, in droplet radii (default 1: the cube touches the sphere).
    pub half_edge: Option<Spanned<f64>>,
}

/// `[coulomb]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawCoulomb {
    /// Coulomb constant `k_e = l_B k_B T` (default 1: Bjerrum length `r_c`).
    pub prefactor: Option<Spanned<f64>>,
    /// Debye screening length (required when the stabilisers are charged).
    pub debye_length: Option<Spanned<f64>>,
    /// Cut-off (default half the box edge).
    pub cutoff: Option<Spanned<f64>>,
}

/// `[run]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawRun {
    /// Time step (default 0.04).
    pub time_step: Option<Spanned<f64>>,
    /// Simulated time of a replica.
    pub duration: Spanned<f64>,
    /// Replicas (default 1).
    pub replicas: Option<Spanned<i64>>,
}

/// `[output]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawOutput {
    /// Time between two shape samples (default 2).
    pub sample_interval: Option<Spanned<f64>>,
    /// Time between two VTK frames (default 0: none).
    pub vtk_interval: Option<Spanned<f64>>,
    /// `binary` (default) or `ascii`.
    pub vtk_encoding: Option<Spanned<String>>,
}

/// The resolved, validated case (DPD units).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DropletCase {
    /// Short name.
    pub name: String,
    /// Description.
    pub description: String,
    /// Seed.
    pub seed: u64,
    /// Droplet beads.
    pub droplet: usize,
    /// Solvent beads.
    pub solvent: usize,
    /// Bead density.
    pub density: f64,
    /// Edge of the cubic periodic box.
    pub box_edge: f64,
    /// Radius of the initial spherical droplet, `(3 N_d / (4 pi rho))^(1/3)`.
    pub radius: f64,
    /// `a_ij`, types 0 droplet, 1 solvent, 2 stabiliser.
    pub repulsion: [[f64; 3]; 3],
    /// Target `k_B T`.
    pub kt: f64,
    /// Noise amplitude.
    pub sigma: f64,
    /// Groot-Warren lambda.
    pub lambda: f64,
    /// Temperature tolerance (relative).
    pub temperature_tolerance: f64,
    /// Steps per temperature window.
    pub temperature_window: u64,
    /// Charge of each stabiliser.
    pub charge: f64,
    /// Cube half edge over the droplet radius.
    pub half_edge: f64,
    /// Coulomb constant.
    pub prefactor: f64,
    /// Debye length (`None` only when uncharged).
    pub debye_length: Option<f64>,
    /// Coulomb cut-off.
    pub cutoff: f64,
    /// Time step.
    pub dt: f64,
    /// Simulated time of a replica.
    pub duration: f64,
    /// Replicas.
    pub replicas: usize,
    /// Steps between samples.
    pub steps_per_sample: u64,
    /// Samples of a replica.
    pub samples: u64,
    /// Samples between VTK frames (0: none).
    pub vtk_every: u64,
    /// Binary VTK.
    pub vtk_binary: bool,
    /// Warnings to print before the run.
    pub warnings: Vec<String>,
}

impl DropletCase {
    /// Beads of one replica.
    pub fn beads(&self) -> usize {
        self.droplet + self.solvent + STABILISERS
    }

    /// Steps of one replica.
    pub fn steps(&self) -> u64 {
        self.samples * self.steps_per_sample
    }

    /// Whether the stabilisers carry a charge.
    pub fn charged(&self) -> bool {
        self.charge != 0.0
    }

    /// The stabilisers' positions: the corners `c +- h R` of the cube about the box centre.
    pub fn stabiliser_positions(&self) -> Vec<[f64; 3]> {
        let c = 0.5 * self.box_edge;
        let h = self.half_edge * self.radius;
        (0..STABILISERS)
            .map(|k| {
                let s = |b: usize| if (k >> b) & 1 == 1 { h } else { -h };
                [c + s(0), c + s(1), c + s(2)]
            })
            .collect()
    }
}

/// The largest time step the builder of the DPD engine accepts for `a_max` and `gamma`
/// (`dem::dpd::DpdBuilder::build`): `min(1/sqrt(2 a_max), 1/(2 gamma))`.
pub fn dt_limit(a_max: f64, sigma: f64, kt: f64) -> f64 {
    let gamma = sigma * sigma / (2.0 * kt);
    let c = if a_max > 0.0 {
        1.0 / (2.0 * a_max).sqrt()
    } else {
        f64::INFINITY
    };
    let d = if gamma > 0.0 {
        0.5 / gamma
    } else {
        f64::INFINITY
    };
    c.min(d)
}

/// Parses and validates a droplet case file.
pub fn parse(text: &str, path: &Path) -> Result<DropletCase, CaseError> {
    let raw: RawDroplet = parse_raw(text, path)?;
    let f = Fields::new(text, path);
    f.version(&raw.version)?;
    f.system("system", &raw.system, "droplet")?;
    let name = f.name(&raw.name, "droplet")?;
    let seed = f.int(&raw.seed, "seed", 0, i64::MAX / 2)? as u64;
    let mut warnings = Vec::new();

    // beads and box
    let b = &raw.beads;
    let droplet = f.int(&b.droplet, "beads.droplet", 10, 10_000_000)? as usize;
    let solvent = f.int(&b.solvent, "beads.solvent", 10, 100_000_000)? as usize;
    let density = f.opt(&b.density, 3.0, |v| {
        f.range(
            v,
            "beads.density",
            End::Open(0.0),
            End::Closed(MAX_DENSITY),
            " beads per r_c^3 (DPD fluids use 3 to 5; denser fluids blow up the cell list and \
             the cost, which grows as the density squared)",
        )
    })?;
    let total = droplet + solvent + STABILISERS;
    let box_edge = (total as f64 / density).cbrt();
    let radius = (3.0 * droplet as f64 / (4.0 * std::f64::consts::PI * density)).cbrt();
    if box_edge < 4.0 {
        return Err(f.err(
            Some(b.solvent.span()),
            "beads.solvent",
            solvent,
            &format!(
                "enough beads for a box of edge >= 4 r_c (now {box_edge:.2} r_c): at least {} \
                 beads in all at this density",
                (64.0 * density).ceil()
            ),
        ));
    }
    // the droplet must not touch its periodic image: a solvent layer of at least r_c
    if 2.0 * radius + 1.0 > box_edge {
        return Err(f.err(
            Some(b.solvent.span()),
            "beads.solvent",
            solvent,
            &format!(
                "enough solvent that the droplet (radius {radius:.2} r_c) does not touch its \
                 periodic image: box edge {box_edge:.2} r_c, need >= {:.2} r_c, i.e. at least \
                 {} solvent beads",
                2.0 * radius + 1.0,
                ((2.0 * radius + 1.0).powi(3) * density).ceil() as usize - droplet - STABILISERS
            ),
        ));
    }

    // In a periodic cube a droplet of volume fraction phi has less interface as a cylinder
    // spanning the box (2 L^2 sqrt(pi phi)) than as a sphere ((36 pi)^(1/3) phi^(2/3) L^2)
    // once phi > 4 pi / 81: the sphere is then only metastable and elongates by itself.
    let phi = droplet as f64 / total as f64;
    if phi > SPHERE_CYLINDER_FRACTION {
        warnings.push(format!(
            "{}:{}: the droplet fills {:.1} % of the periodic box, above 4 pi/81 = 15.5 %: a \
             cylinder spanning the box has less interface than the sphere, so even an uncharged \
             droplet may elongate into one; give more `beads.solvent` (at least {}) to study the \
             stabilisers' effect alone",
            path.display(),
            line_of(text, b.droplet.span().start),
            100.0 * phi,
            (droplet as f64 / SPHERE_CYLINDER_FRACTION).ceil() as usize - droplet - STABILISERS
        ));
    }

    // repulsions
    let r = &raw.repulsion;
    let a = |v: &Spanned<f64>, field: &str| {
        f.range(
            v,
            &format!("repulsion.{field}"),
            End::Closed(0.0),
            End::Closed(1000.0),
            " k_B T/r_c",
        )
    };
    let (dd, ss, qq) = (
        a(&r.droplet, "droplet")?,
        a(&r.solvent, "solvent")?,
        a(&r.stabiliser, "stabiliser")?,
    );
    let (ds, dq, sq) = (
        a(&r.droplet_solvent, "droplet_solvent")?,
        a(&r.droplet_stabiliser, "droplet_stabiliser")?,
        a(&r.solvent_stabiliser, "solvent_stabiliser")?,
    );
    let repulsion = [[dd, ds, dq], [ds, ss, sq], [dq, sq, qq]];
    let a_max = repulsion.iter().flatten().fold(0.0f64, |m, &x| m.max(x));
    if ds <= dd.max(ss) {
        warnings.push(format!(
            "{}:{}: `repulsion.droplet_solvent` = {ds} is not above the like repulsions ({dd}, \
             {ss}): droplet and solvent mix and the droplet dissolves",
            path.display(),
            line_of(text, r.droplet_solvent.span().start)
        ));
    }

    // thermostat
    let t = &raw.thermostat;
    let kt = f.opt(&t.kt, 1.0, |v| {
        f.range(v, "thermostat.kt", End::Open(0.0), End::Closed(100.0), "")
    })?;
    let sigma = f.opt(&t.sigma, 3.0, |v| {
        f.range(
            v,
            "thermostat.sigma",
            End::Closed(0.0),
            End::Closed(100.0),
            "",
        )
    })?;
    let lambda = f.opt(&t.lambda, 0.65, |v| {
        f.range(
            v,
            "thermostat.lambda",
            End::Closed(0.0),
            End::Closed(1.0),
            "",
        )
    })?;
    let temperature_tolerance = f.opt(&t.temperature_tolerance, 0.05, |v| {
        f.range(
            v,
            "thermostat.temperature_tolerance",
            End::Open(0.0),
            End::Closed(1.0),
            " (relative)",
        )
    })?;
    let temperature_window = match &t.temperature_window {
        None => 500,
        Some(n) => f.int(n, "thermostat.temperature_window", 10, 1_000_000)? as u64,
    };

    // run
    let run = &raw.run;
    let limit = dt_limit(a_max, sigma, kt);
    let dt = match &run.time_step {
        None => 0.04,
        Some(v) => f.range(
            v,
            "run.time_step",
            End::Open(0.0),
            End::Closed(limit),
            &format!(
                " (stability of a pair under a_max = {a_max} and sigma = {sigma}: \
                 min(1/sqrt(2 a_max), k_B T/sigma^2); Groot and Warren keep k_B T within a few \
                 per cent up to 0.06 at a = 25, sigma = 3)"
            ),
        )?,
    };
    if dt > limit {
        return Err(f.err(
            None,
            "run.time_step",
            dt,
            &format!("(0, {limit}] (the default 0.04 is too large for a_max = {a_max}, sigma = {sigma}: set run.time_step)"),
        ));
    }
    let replicas = match &run.replicas {
        None => 1,
        Some(n) => f.int(n, "run.replicas", 1, 1000)? as usize,
    };
    let out = &raw.output;
    let interval = match &out.sample_interval {
        None => 2.0,
        Some(v) => f.positive(v, "output.sample_interval", "")?,
    };
    let steps_per_sample = {
        let n = interval / dt;
        let k = n.round();
        if !(k >= 1.0 && (n - k).abs() <= 1e-6 * k) {
            return Err(f.err(
                out.sample_interval.as_ref().map(|s| s.span()),
                "output.sample_interval",
                interval,
                &format!("a whole number >= 1 of time steps ({dt})"),
            ));
        }
        k as u64
    };
    let interval = steps_per_sample as f64 * dt;
    f.positive(&run.duration, "run.duration", "")?;
    let n = *run.duration.get_ref() / interval;
    let samples = n.round();
    if !(samples >= 1.0 && (n - samples).abs() <= 1e-6 * samples && samples <= 1e7) {
        return Err(f.err(
            Some(run.duration.span()),
            "run.duration",
            run.duration.get_ref(),
            &format!("a whole number of sample intervals ({interval}), 1 to 1e7 of them"),
        ));
    }
    let samples = samples as u64;
    let duration = samples as f64 * interval;
    let vtk_every = match &out.vtk_interval {
        None => 0,
        Some(v) if *v.get_ref() == 0.0 => 0,
        Some(v) => {
            let n = *v.get_ref() / interval;
            let k = n.round();
            if !(k >= 1.0 && (n - k).abs() <= 1e-6 * k) {
                return Err(f.err(
                    Some(v.span()),
                    "output.vtk_interval",
                    v.get_ref(),
                    &format!("0 (no frames) or a whole number of sample intervals ({interval})"),
                ));
            }
            k as u64
        }
    };
    let vtk_binary = f.vtk_encoding(&out.vtk_encoding, dem::io::vtk::VtkEncoding::Binary)?
        == dem::io::vtk::VtkEncoding::Binary;

    // stabilisers and their Coulomb force
    let st = &raw.stabilisers;
    let charge = f.opt(&st.charge, 0.0, |v| {
        f.range(
            v,
            "stabilisers.charge",
            End::Closed(-1e4),
            End::Closed(1e4),
            " (elementary charges; 0: uncharged)",
        )
    })?;
    let h_max = (0.5 * box_edge - 0.5) / radius;
    let half_edge = f.opt(&st.half_edge, 1.0, |v| {
        f.range(
            v,
            "stabilisers.half_edge",
            End::Open(0.0),
            End::Closed(h_max),
            &format!(
                " droplet radii (the cube's corners inside the box, half a bead from its \
                 faces: box edge {box_edge:.2} r_c, droplet radius {radius:.2} r_c)"
            ),
        )
    })?;
    let half_box = 0.5 * box_edge;
    let (mut prefactor, mut debye_length, mut cutoff) = (1.0, None, half_box);
    match (&raw.coulomb, charge != 0.0) {
        (None, true) => {
            return Err(f.err(
                st.charge.as_ref().map(|s| s.span()),
                "coulomb.debye_length",
                "(missing: no [coulomb] table)",
                "a [coulomb] table with a screening length debye_length > 0 r_c when \
                 stabilisers.charge is not 0 (the bare Coulomb sum over periodic images does \
                 not converge)",
            ));
        }
        (None, false) => {}
        (Some(c), charged) => {
            prefactor = f.opt(&c.prefactor, 1.0, |v| {
                f.range(
                    v,
                    "coulomb.prefactor",
                    End::Closed(0.0),
                    End::Closed(1e6),
                    " k_B T r_c (the Bjerrum length times k_B T)",
                )
            })?;
            debye_length = match &c.debye_length {
                Some(v) => Some(f.range(
                    v,
                    "coulomb.debye_length",
                    End::Open(0.0),
                    End::Closed(1e6),
                    " r_c",
                )?),
                None if charged => {
                    return Err(f.err(
                        st.charge.as_ref().map(|s| s.span()),
                        "coulomb.debye_length",
                        "(missing)",
                        "a screening length > 0 r_c when stabilisers.charge is not 0 (the bare \
                         Coulomb sum over periodic images does not converge)",
                    ));
                }
                None => None,
            };
            cutoff = f.opt(&c.cutoff, half_box, |v| {
                f.range(
                    v,
                    "coulomb.cutoff",
                    End::Open(0.0),
                    End::Closed(half_box),
                    " r_c (at most half the box edge: the minimum image)",
                )
            })?;
        }
    }

    Ok(DropletCase {
        name,
        description: raw.description.clone().unwrap_or_default(),
        seed,
        droplet,
        solvent,
        density,
        box_edge,
        radius,
        repulsion,
        kt,
        sigma,
        lambda,
        temperature_tolerance,
        temperature_window,
        charge,
        half_edge,
        prefactor,
        debye_length,
        cutoff,
        dt,
        duration,
        replicas,
        steps_per_sample,
        samples,
        vtk_every,
        vtk_binary,
        warnings,
    })
}
