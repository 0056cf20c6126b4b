//! Resolving a ratchet case file: the raw file checked field by field (line, field, allowed
//! range in every error) into the resolved types of [`super::case`].

use super::case::{Bounds, RatchetCase, RawRatchet, SpeciesSpec, sphere_volume};
use crate::framework::casefile::{CaseError, End, Fields, parse_raw};
use crate::framework::materials::ContactRules;
use std::path::Path;
use toml::Spanned;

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
    let materials = f.materials(&raw.materials)?;
    let names: Vec<String> = materials.iter().map(|m| m.name.clone()).collect();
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
    let contact = f.contact(
        &raw.contact,
        ContactRules {
            plastic: false,
            rolling: false,
            system: "ratchet",
        },
        false,
    )?;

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
    let base_spheres = super::mesh::base_kind(&f, &b.kind)?;
    let meshes = crate::framework::mesh::resolve(&f, &raw.mesh, material, super::mesh::MOTIONS)?;
    if !base_spheres && meshes.is_empty() {
        return Err(f.err(
            b.kind.as_ref().map(|k| k.span()),
            "base.kind",
            "\"mesh\"",
            "\"mesh\" with at least one [[mesh]] table (the base), or \"spheres\"",
        ));
    }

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
    let vtk_binary = f.vtk_encoding(&out.vtk_encoding, dem::io::vtk::VtkEncoding::Binary)?
        == dem::io::vtk::VtkEncoding::Binary;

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
        base_spheres,
        meshes,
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
