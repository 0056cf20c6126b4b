//! Resolving a drum case file: the raw file checked field by field (line, field, allowed
//! range in every error) into the resolved types of [`super::case`].

use super::case::{Axial, Baffle, DrumCase, EndPlates, RawDrum, Shape, Species};
use crate::framework::casefile::{CaseError, End, Fields, parse_raw};
use std::path::Path;
use toml::Spanned;

fn choice<'s>(
    f: &Fields<'_>,
    v: &'s Option<Spanned<String>>,
    field: &str,
    default: &'s str,
    allowed: &[&str],
) -> Result<&'s str, CaseError> {
    match v {
        None => Ok(default),
        Some(s) if allowed.contains(&s.get_ref().as_str()) => Ok(s.get_ref().as_str()),
        Some(s) => Err(f.err(
            Some(s.span()),
            field,
            format!("\"{}\"", s.get_ref()),
            &allowed
                .iter()
                .map(|a| format!("\"{a}\""))
                .collect::<Vec<_>>()
                .join(", "),
        )),
    }
}

/// Parses and validates a drum case file.
pub fn parse(text: &str, path: &Path) -> Result<DrumCase, CaseError> {
    let raw: RawDrum = parse_raw(text, path)?;
    let f = Fields::new(text, path);
    f.version(&raw.version)?;
    f.system("system", &raw.system, "drum")?;
    let name = f.name(&raw.name, "drum")?;
    let seed = f.int(&raw.seed, "seed", 0, i64::MAX / 2)? as u64;
    let replicas = match &raw.replicas {
        None => 1,
        Some(r) => f.int(r, "replicas", 1, 1000)? as usize,
    };
    let d = &raw.drum;
    let diameter = f.range(
        &d.diameter,
        "drum.diameter",
        End::Open(0.0),
        End::Closed(10.0),
        " m",
    )?;
    let radius = 0.5 * diameter;
    let depth = f.range(
        &d.depth,
        "drum.depth",
        End::Open(0.0),
        End::Closed(10.0),
        " m",
    )?;
    let axial = match choice(
        &f,
        &d.axial,
        "drum.axial",
        "walled",
        &["walled", "periodic"],
    )? {
        "periodic" => Axial::Periodic,
        _ => Axial::Walled,
    };
    let end_plates = match choice(
        &f,
        &d.end_plates,
        "drum.end_plates",
        "turning",
        &["turning", "frictionless"],
    )? {
        "frictionless" => EndPlates::Frictionless,
        _ => EndPlates::Turning,
    };
    if let (Some(e), Axial::Periodic) = (&d.end_plates, axial) {
        return Err(f.err(
            Some(e.span()),
            "drum.end_plates",
            format!("\"{}\"", e.get_ref()),
            "only with drum.axial = \"walled\" (a periodic drum has no end plates)",
        ));
    }
    let rpm = f.positive(&d.rpm, "drum.rpm", " revolutions per minute")?;
    let omega = rpm * 2.0 * std::f64::consts::PI / 60.0;
    let fill = f.range(
        &d.fill,
        "drum.fill",
        End::Open(0.0),
        End::Open(1.0),
        " (fraction of the cross-section)",
    )?;
    let packing = f.opt(&d.packing, 0.6, |v| {
        f.range(v, "drum.packing", End::Closed(0.1), End::Closed(0.74), "")
    })?;
    let gravity = f.opt(&d.gravity, 9.81, |v| {
        f.range(
            v,
            "drum.gravity",
            End::Open(0.0),
            End::Closed(1000.0),
            " m/s^2",
        )
    })?;
    let froude = omega * omega * radius / gravity;
    if froude > 1.0 {
        return Err(f.err(
            Some(d.rpm.span()),
            "drum.rpm",
            rpm,
            &format!(
                "a Froude number omega^2 R / g <= 1 (here {froude:.3}: the bed centrifuges, \
                 no flowing layer); at most {:.4} rpm for this drum",
                (gravity / radius).sqrt() * 60.0 / (2.0 * std::f64::consts::PI)
            ),
        ));
    }
    // Species.
    if raw.species.is_empty() || raw.species.len() > 2 {
        return Err(f.err(
            None,
            "species",
            raw.species.len(),
            "1 or 2 `[[species]]` tables",
        ));
    }
    let mut species = Vec::new();
    for (k, s) in raw.species.iter().enumerate() {
        let dia = f.range(
            &s.diameter,
            &format!("species[{k}].diameter"),
            End::Open(0.0),
            End::Closed(0.25 * diameter),
            " m (at most D/4)",
        )?;
        let vf = f.range(
            &s.volume_fraction,
            &format!("species[{k}].volume_fraction"),
            End::Open(0.0),
            End::Closed(1.0),
            "",
        )?;
        species.push(Species {
            diameter: dia,
            volume_fraction: vf,
        });
    }
    let vsum: f64 = species.iter().map(|s| s.volume_fraction).sum();
    if (vsum - 1.0).abs() > 1e-9 {
        let last = &raw.species[raw.species.len() - 1].volume_fraction;
        return Err(f.err(
            Some(last.span()),
            "species[].volume_fraction",
            vsum,
            "fractions that sum to 1",
        ));
    }
    let d_min = species
        .iter()
        .map(|s| s.diameter)
        .fold(f64::INFINITY, f64::min);
    let d_max = species.iter().map(|s| s.diameter).fold(0.0, f64::max);
    if depth < d_max * 1.05 {
        return Err(f.err(
            Some(d.depth.span()),
            "drum.depth",
            depth,
            &format!(">= 1.05 largest diameters ({} m)", 1.05 * d_max),
        ));
    }
    if axial == Axial::Periodic && depth < 2.2 * (2.0 * 0.5 * d_max + 0.25 * d_min) + 1e-12 {
        return Err(f.err(
            Some(d.depth.span()),
            "drum.depth",
            depth,
            &format!(
                ">= {:.4e} m for a periodic axis (twice the engine's neighbour cut-off, 10 % margin)",
                2.2 * (d_max + 0.25 * d_min)
            ),
        ));
    }
    let wall_radius = 0.5
        * f.opt(&d.wall_sphere_diameter, d_min, |v| {
            f.range(
                v,
                "drum.wall_sphere_diameter",
                End::Closed(0.25 * d_min),
                End::Closed(4.0 * d_max),
                " m",
            )
        })?;
    let m = *raw.material.get_ref();
    if let Err(e) = m.validate(0) {
        return Err(f.err(
            Some(raw.material.span()),
            "material",
            "(table)",
            &format!("a valid material: {e}"),
        ));
    }
    // Baffle.
    let b = &raw.baffle;
    let shape = match choice(
        &f,
        &b.shape,
        "baffle.shape",
        "none",
        &["none", "flat", "S", "reverse_S", "C", "X", "wall"],
    )? {
        "flat" => Shape::Flat,
        "S" => Shape::S,
        "reverse_S" => Shape::ReverseS,
        "C" => Shape::C,
        "X" => Shape::X,
        "wall" => Shape::Wall,
        _ => Shape::None,
    };
    let l_over_d = f.opt(
        &b.length,
        if shape == Shape::Wall { 0.25 } else { 0.5 },
        |v| {
            f.range(
                v,
                "baffle.length",
                End::Open(0.0),
                End::Closed(1.0),
                " (L/D)",
            )
        },
    )?;
    let length = l_over_d * diameter;
    let amplitude = length
        * f.opt(&b.amplitude, 0.1, |v| {
            f.range(
                v,
                "baffle.amplitude",
                End::Closed(0.0),
                End::Closed(0.5),
                " (A/L)",
            )
        })?;
    let segments = match &b.segments {
        None => 1,
        Some(s) => f.int(s, "baffle.segments", 1, 10)? as usize,
    };
    let gap = length
        * f.opt(&b.gap, 0.1, |v| {
            f.range(
                v,
                "baffle.gap",
                End::Closed(0.0),
                End::Closed(0.5),
                " (fraction of L)",
            )
        })?;
    let offset = match &b.offset {
        None => [0.0; 2],
        Some(o) => {
            let [x, y] = *o.get_ref();
            if !(x.is_finite() && y.is_finite() && x.abs() < 0.5 && y.abs() < 0.5) {
                return Err(f.err(
                    Some(o.span()),
                    "baffle.offset",
                    format!("[{x}, {y}]"),
                    "fractions of D in (-0.5, 0.5)",
                ));
            }
            [x * diameter, y * diameter]
        }
    };
    let angle = f
        .opt(&b.angle, 0.0, |v| {
            f.range(
                v,
                "baffle.angle",
                End::Closed(-360.0),
                End::Closed(360.0),
                " degrees",
            )
        })?
        .to_radians();
    let count = match (&b.count, shape) {
        (Some(c), _) => f.int(c, "baffle.count", 0, 8)? as usize,
        (None, Shape::Wall) => 1,
        (None, _) => 0,
    };
    let sphere_radius = 0.5
        * f.opt(&b.sphere_diameter, 2.0 * wall_radius, |v| {
            f.range(
                v,
                "baffle.sphere_diameter",
                End::Closed(0.25 * d_min),
                End::Closed(4.0 * d_max),
                " m",
            )
        })?;
    let baffle = Baffle {
        shape,
        length,
        amplitude,
        segments,
        gap,
        offset,
        angle,
        count,
        sphere_radius,
    };
    // The baffle must lie inside the drum.
    if let Err(msg) = super::build::check_baffle(&baffle, radius, wall_radius) {
        let span = b
            .length
            .as_ref()
            .map(|s| s.span())
            .or_else(|| b.offset.as_ref().map(|s| s.span()))
            .or_else(|| b.shape.as_ref().map(|s| s.span()));
        return Err(f.err(span, "baffle.length", l_over_d, &msg));
    }
    let mixed = choice(
        &f,
        &raw.start.state,
        "start.state",
        "segregated",
        &["segregated", "mixed"],
    )? == "mixed";
    let r = &raw.run;
    let revolutions = f.range(
        &r.revolutions,
        "run.revolutions",
        End::Open(0.0),
        End::Closed(1e4),
        "",
    )?;
    let samples_per_revolution = match &r.samples_per_revolution {
        None => 48,
        Some(s) => f.int(s, "run.samples_per_revolution", 4, 100_000)? as usize,
    };
    let time_step = match &r.time_step {
        None => None,
        Some(v) => Some(f.range(v, "run.time_step", End::Open(0.0), End::Closed(1e-2), " s")?),
    };
    let rayleigh_fraction = f.opt(&r.rayleigh_fraction, 0.25, |v| {
        f.range(
            v,
            "run.rayleigh_fraction",
            End::Open(0.0),
            End::Closed(1.0),
            "",
        )
    })?;
    let checkpoint_every = f.opt(&r.checkpoint_every, 1.0, |v| {
        f.range(
            v,
            "run.checkpoint_every",
            End::Closed(0.0),
            End::Closed(1e4),
            " revolutions",
        )
    })?;
    let a = &raw.analysis;
    let cell_size = f.opt(&a.cell_size, 5.0 * d_max, |v| {
        f.range(
            v,
            "analysis.cell_size",
            End::Closed(d_max),
            End::Closed(diameter),
            " m",
        )
    })?;
    let int_opt = |v: &Option<Spanned<i64>>, field: &str, def: i64, lo: i64, hi: i64| match v {
        None => Ok(def as usize),
        Some(s) => f.int(s, field, lo, hi).map(|x| x as usize),
    };
    let min_particles = int_opt(&a.min_particles, "analysis.min_particles", 5, 1, 10_000)?;
    let grid_cells = int_opt(&a.grid_cells, "analysis.grid_cells", 32, 4, 1000)?;
    let phases = int_opt(&a.phases, "analysis.phases", 12, 1, 1000)?;
    let vtk_every = int_opt(&a.vtk_every, "analysis.vtk_every", 0, 0, 1_000_000)?;
    let settle_revolutions = f.opt(&a.settle_revolutions, 1.0, |v| {
        f.range(
            v,
            "analysis.settle_revolutions",
            End::Closed(0.0),
            End::Open(revolutions),
            " revolutions",
        )
    })?;
    let table_revolutions = f.opt(&a.table_revolutions, 1.0, |v| {
        f.range(
            v,
            "analysis.table_revolutions",
            End::Open(0.0),
            End::Closed(1e4),
            " revolutions",
        )
    })?;
    if settle_revolutions + table_revolutions >= revolutions {
        let at = a
            .table_revolutions
            .as_ref()
            .map(|s| s.span())
            .unwrap_or(r.revolutions.span());
        return Err(f.err(
            Some(at),
            "analysis.table_revolutions",
            table_revolutions,
            &format!(
                "settle_revolutions + table_revolutions < run.revolutions = {revolutions} \
                 (the layer passes are counted over the rest)"
            ),
        ));
    }
    let cutoff = f.opt(&a.cutoff, 0.3, |v| {
        f.range(
            v,
            "analysis.cutoff",
            End::Closed(0.0),
            End::Closed(1e4),
            " 1/s",
        )
    })?;
    let bin_width = f.opt(&a.bin_width, 0.05, |v| {
        f.range(
            v,
            "analysis.bin_width",
            End::Open(0.0),
            End::Closed(10.0),
            " rotations",
        )
    })?;
    let asymptote_fraction = f.opt(&a.asymptote_fraction, 0.5, |v| {
        f.range(
            v,
            "analysis.asymptote_fraction",
            End::Open(0.0),
            End::Closed(1.0),
            "",
        )
    })?;
    let static_angle = f
        .opt(&a.static_angle, 25.0, |v| {
            f.range(
                v,
                "analysis.static_angle",
                End::Open(0.0),
                End::Open(90.0),
                " degrees",
            )
        })?
        .to_radians();
    let c_visc = f.opt(&a.c_visc, 1.5, |v| f.positive(v, "analysis.c_visc", ""))?;
    let xi = f.opt(&a.xi, 0.005, |v| f.positive(v, "analysis.xi", " m/s"))?;
    Ok(DrumCase {
        name,
        seed,
        replicas,
        radius,
        depth,
        axial,
        end_plates,
        omega,
        fill,
        packing,
        wall_radius,
        gravity,
        baffle,
        species,
        material: m,
        mixed,
        revolutions,
        samples_per_revolution,
        time_step,
        rayleigh_fraction,
        checkpoint_every,
        cell_size,
        min_particles,
        grid_cells,
        phases,
        settle_revolutions,
        table_revolutions,
        cutoff,
        bin_width,
        asymptote_fraction,
        vtk_every,
        static_angle,
        c_visc,
        xi,
    })
}
