//! Resolution and validation of a periodic-chute case file ([`RawCase`] into
//! [`ChuteCase`]), with the framework's field checks ([`Fields`]): every error names the
//! file, the line and the field, and gives the allowed range.

use super::case::*;
use crate::framework::casefile::{End, Fields, parse_raw};
use crate::framework::materials::ContactRules;
use std::path::Path;
use toml::Spanned;

/// Reads and validates a case file.
pub fn load_case(path: &Path) -> Result<ChuteCase, CaseError> {
    let text = std::fs::read_to_string(path).map_err(|source| CaseError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    parse_case(&text, path)
}

/// Parses and validates case-file text; `path` names the source in errors.
pub fn parse_case(text: &str, path: &Path) -> Result<ChuteCase, CaseError> {
    let raw: RawCase = parse_raw(text, path)?;
    Resolver(Fields::new(text, path)).resolve(raw)
}

/// The resolver: the framework's field checks plus the chute's rules.
struct Resolver<'a>(Fields<'a>);

impl<'a> std::ops::Deref for Resolver<'a> {
    type Target = Fields<'a>;
    fn deref(&self) -> &Fields<'a> {
        &self.0
    }
}

impl Resolver<'_> {
    fn resolve(&self, raw: RawCase) -> Result<ChuteCase, CaseError> {
        self.system_key(&raw)?;
        let name = self.name(&raw.name, "periodic_chute")?;
        let seed = *raw.seed.get_ref();
        if seed < 0 {
            return Err(self.err(Some(raw.seed.span()), "seed", seed, "an integer >= 0"));
        }

        let materials = self.materials(&raw.materials)?;
        let material_index = |s: &Spanned<String>, field: &str| -> Result<usize, CaseError> {
            materials
                .iter()
                .position(|m| &m.name == s.get_ref())
                .ok_or_else(|| {
                    let names: Vec<&str> = materials.iter().map(|m| m.name.as_str()).collect();
                    self.err(
                        Some(s.span()),
                        field,
                        format!("\"{}\"", s.get_ref()),
                        &format!("one of the materials: {}", names.join(", ")),
                    )
                })
        };

        let contact = self.contact(
            &raw.contact,
            ContactRules {
                plastic: true,
                rolling: true,
                system: "periodic chute",
            },
            materials.iter().any(|m| m.yield_stress.is_finite()),
        )?;
        // box
        let length = self.positive(&raw.sim_box.length, "box.length", " m")?;
        let width = self.positive(&raw.sim_box.width, "box.width", " m")?;

        let mut species = self.species(&raw, length, width, &material_index)?;
        let (d_small, d_large, tracer) = self.groups(&raw, &mut species)?;
        let d_max = species.iter().map(|s| s.diameter).fold(0.0, f64::max);

        // base
        let base_diameter = self.range(
            &raw.base.diameter,
            "base.diameter",
            End::Open(0.0),
            End::Closed(1.0),
            " m",
        )?;
        let base_coverage = self.range(
            &raw.base.coverage,
            "base.coverage",
            End::Closed(0.0),
            End::Closed(MAX_BASE_COVERAGE),
            " (random sequential placement jams at 0.547)",
        )?;
        let base_material = material_index(&raw.base.material, "base.material")?;

        // box size against the spheres (periodic images, cut-off about 2 d_max + skin)
        for (v, field, x) in [
            (&raw.sim_box.length, "box.length", length),
            (&raw.sim_box.width, "box.width", width),
        ] {
            if x < 3.0 * d_max {
                return Err(self.err(
                    Some(v.span()),
                    field,
                    x,
                    &format!(">= 3 x the largest diameter ({} m)", 3.0 * d_max),
                ));
            }
        }

        // flow
        let angle_deg = self.range(
            &raw.flow.angle,
            "flow.angle",
            End::Open(0.0),
            End::Closed(60.0),
            " degrees",
        )?;
        let gravity = self.opt(&raw.flow.gravity, 9.81, |v| {
            self.positive(v, "flow.gravity", " m/s^2")
        })?;

        // initial
        let packing = self.opt(&raw.initial.packing, 0.3, |v| {
            self.range(
                v,
                "initial.packing",
                End::Open(0.0),
                End::Closed(0.4),
                " (random placement)",
            )
        })?;
        let settle_time = self.opt(&raw.initial.settle_time, 0.3, |v| {
            self.range(
                v,
                "initial.settle_time",
                End::Closed(0.0),
                End::Closed(100.0),
                " s",
            )
        })?;

        // run
        let duration = self.range(
            &raw.run.duration,
            "run.duration",
            End::Open(0.0),
            End::Closed(1.0e4),
            " s",
        )?;
        let time_step = match &raw.run.time_step {
            None => None,
            Some(v) => Some(self.range(
                v,
                "run.time_step",
                End::Open(0.0),
                End::Closed(1.0e-2),
                " s",
            )?),
        };
        let rayleigh_fraction = self.opt(&raw.run.rayleigh_fraction, 0.2, |v| {
            self.range(
                v,
                "run.rayleigh_fraction",
                End::Open(0.0),
                End::Closed(1.0),
                "",
            )
        })?;

        let nominal = {
            let v: f64 = species
                .iter()
                .map(|s| s.count as f64 * sphere_volume(s.diameter))
                .sum();
            v / (NOMINAL_PACKING * length * width)
        };
        let sampling = self.sampling(&raw.output, &raw.run, duration, nominal, d_small, d_large)?;
        let replicas = match &raw.run.replicas {
            None => 1,
            Some(r) => {
                let v = *r.get_ref();
                if !(1..=64).contains(&v) {
                    return Err(self.err(Some(r.span()), "run.replicas", v, "[1, 64]"));
                }
                v as usize
            }
        };
        if nominal < 2.0 * d_max {
            return Err(self.err(
                None,
                "mixture",
                format!("bed depth about {nominal:.4} m"),
                &format!(
                    "at least 2 largest diameters ({} m): more spheres or a smaller box",
                    2.0 * d_max
                ),
            ));
        }
        let from_data = super::from_data::resolve(self, &raw, species.len())?;
        let settle_time = if from_data.is_some() {
            0.0
        } else {
            settle_time
        };
        let box_height = match &raw.sim_box.height {
            None => None,
            // The data file's box: checked against the file when the run starts.
            Some(h) if from_data.is_some() => Some(self.positive(h, "box.height", " m")?),
            Some(h) => {
                let need = nominal / packing * NOMINAL_PACKING + 2.0 * d_max + base_diameter;
                Some(self.range(
                    h,
                    "box.height",
                    End::Closed(need),
                    End::Open(f64::INFINITY),
                    " m (room for the random placement)",
                )?)
            }
        };

        Ok(ChuteCase {
            name,
            description: raw.description.unwrap_or_default(),
            seed: seed as u64,
            materials,
            contact,
            species,
            length,
            width,
            box_height,
            base_diameter,
            base_coverage,
            base_material,
            angle_deg,
            gravity,
            packing,
            settle_time,
            duration,
            time_step,
            rayleigh_fraction,
            sample_interval: sampling.sample_interval,
            profile_interval: sampling.profile_interval,
            bins: sampling.bins,
            bin_width: sampling.bin_width,
            width_study: raw.output.width_study.unwrap_or(false),
            replicas,
            vtk_interval: sampling.vtk_interval,
            vtk_encoding: sampling.vtk_encoding,
            checkpoint_interval: sampling.checkpoint_interval,
            tracer,
            d_small,
            d_large,
            fit: raw.analysis.fit.unwrap_or(true),
            from_data,
        })
    }

    /// `system` (or its older spelling `case`) must be `periodic_chute`.
    fn system_key(&self, raw: &RawCase) -> Result<(), CaseError> {
        self.version(&raw.version)?;
        match (&raw.system, &raw.case) {
            (Some(s), None) => self.system("system", s, "periodic_chute")?,
            (None, Some(c)) => self.system("case", c, "periodic_chute")?,
            (Some(s), Some(_)) => {
                return Err(self.err(
                    Some(s.span()),
                    "system",
                    format!("\"{}\"", s.get_ref()),
                    "one of `system` and `case` (the same key, older spelling), not both",
                ));
            }
            (None, None) => {
                return Err(self.err(None, "system", "(missing)", "system = \"periodic_chute\""));
            }
        }
        Ok(())
    }

    /// `[[mixture.species]]` and `mixture.depth`: the species with their counts (from
    /// `volume_fraction` and the bed depth when the species give fractions).
    fn species(
        &self,
        raw: &RawCase,
        length: f64,
        width: f64,
        material_index: &impl Fn(&Spanned<String>, &str) -> Result<usize, CaseError>,
    ) -> Result<Vec<SpeciesSpec>, CaseError> {
        let sp = &raw.mixture.species;
        if sp.len() < 2 {
            return Err(self.err(
                None,
                "mixture.species",
                format!("{} species", sp.len()),
                "at least 2 [[mixture.species]]",
            ));
        }
        let by_count = sp[0].count.is_some();
        let mut species = Vec::new();
        let mut fractions = Vec::new();
        for (k, s) in sp.iter().enumerate() {
            let f = |x: &str| format!("mixture.species[{k}].{x}");
            let name = s.name.get_ref().clone();
            if name.is_empty() || species.iter().any(|o: &SpeciesSpec| o.name == name) {
                return Err(self.err(
                    Some(s.name.span()),
                    &f("name"),
                    format!("\"{name}\""),
                    "a non-empty name not used by another species",
                ));
            }
            let diameter = self.range(
                &s.diameter,
                &f("diameter"),
                End::Open(0.0),
                End::Closed(1.0),
                " m",
            )?;
            let material = material_index(&s.material, &f("material"))?;
            let count = match (&s.count, &s.volume_fraction, by_count) {
                (Some(c), None, true) => {
                    let n = *c.get_ref();
                    if !(1..=10_000_000).contains(&n) {
                        return Err(self.err(Some(c.span()), &f("count"), n, "[1, 10000000]"));
                    }
                    n as usize
                }
                (None, Some(v), false) => {
                    fractions.push(self.range(
                        v,
                        &f("volume_fraction"),
                        End::Open(0.0),
                        End::Open(1.0),
                        "",
                    )?);
                    0
                }
                _ => {
                    return Err(self.err(
                        Some(s.name.span()),
                        &f("count"),
                        "(count and volume_fraction)",
                        "exactly one of `count` and `volume_fraction`, the same choice for every species",
                    ));
                }
            };
            species.push(SpeciesSpec {
                name,
                diameter,
                count,
                material,
                small: false,
            });
        }
        if by_count {
            if let Some(d) = &raw.mixture.depth {
                return Err(self.err(
                    Some(d.span()),
                    "mixture.depth",
                    d.get_ref(),
                    "only when the species give `volume_fraction`",
                ));
            }
        } else {
            let total: f64 = fractions.iter().sum();
            if (total - 1.0).abs() > 1e-6 {
                return Err(self.err(
                    Some(sp[0].name.span()),
                    "mixture.species[*].volume_fraction",
                    format!("sum {total}"),
                    "fractions that sum to 1",
                ));
            }
            let depth = match &raw.mixture.depth {
                Some(d) => self.positive(d, "mixture.depth", " m")?,
                None => {
                    return Err(self.err(
                        None,
                        "mixture.depth",
                        "(missing)",
                        "a bed depth > 0 m when the species give `volume_fraction`",
                    ));
                }
            };
            let v_total = NOMINAL_PACKING * length * width * depth;
            for (s, x) in species.iter_mut().zip(&fractions) {
                s.count = (x * v_total / sphere_volume(s.diameter)).round().max(1.0) as usize;
            }
        }
        Ok(species)
    }

    /// `analysis.small`, `analysis.d_small`, `analysis.d_large` and `analysis.tracer`: marks the
    /// small group in `species` and returns the two group diameters and the tracer.
    fn groups(
        &self,
        raw: &RawCase,
        species: &mut [SpeciesSpec],
    ) -> Result<(f64, f64, Tracer), CaseError> {
        match &raw.analysis.small {
            None => {
                let dmin = species
                    .iter()
                    .map(|s| s.diameter)
                    .fold(f64::INFINITY, f64::min);
                for s in species.iter_mut() {
                    s.small = s.diameter == dmin;
                }
            }
            Some(list) => {
                for n in list.get_ref() {
                    match species.iter_mut().find(|s| &s.name == n) {
                        Some(s) => s.small = true,
                        None => {
                            return Err(self.err(
                                Some(list.span()),
                                "analysis.small",
                                format!("\"{n}\""),
                                "names of species in [[mixture.species]]",
                            ));
                        }
                    }
                }
            }
        }
        let n_small = species.iter().filter(|s| s.small).count();
        if raw.analysis.small.is_none() && n_small == species.len() {
            // The small group was derived from the diameters: point at what the user wrote.
            let last = raw
                .mixture
                .species
                .last()
                .expect("species checked non-empty");
            return Err(self.err(
                Some(last.diameter.span()),
                &format!("mixture.species[{}].diameter", species.len() - 1),
                last.diameter.get_ref(),
                "a mixture of different diameters (all species have the same one, so none is \
                 large), or name the small species in `analysis.small`",
            ));
        }
        if n_small == 0 || n_small == species.len() {
            return Err(self.err(
                raw.analysis.small.as_ref().map(|s| s.span()),
                "analysis.small",
                format!("{n_small} of {} species", species.len()),
                "at least one species small and one not",
            ));
        }
        let group_mean = |small: bool| {
            let (mut v, mut vd) = (0.0, 0.0);
            for s in species.iter().filter(|s| s.small == small) {
                let w = s.count as f64 * sphere_volume(s.diameter);
                v += w;
                vd += w * s.diameter;
            }
            vd / v
        };
        let d_small = self.opt(&raw.analysis.d_small, group_mean(true), |v| {
            self.range(
                v,
                "analysis.d_small",
                End::Open(0.0),
                End::Closed(1.0),
                " m",
            )
        })?;
        let d_large = self.opt(&raw.analysis.d_large, group_mean(false), |v| {
            self.range(
                v,
                "analysis.d_large",
                End::Open(0.0),
                End::Closed(1.0),
                " m",
            )
        })?;
        if d_large <= d_small {
            return Err(self.err(
                raw.analysis.d_large.as_ref().map(|s| s.span()),
                "analysis.d_large",
                d_large,
                &format!("> d_small = {d_small} m (the small group must be the smaller spheres)"),
            ));
        }
        let tracer = match &raw.analysis.tracer {
            None => Tracer::Large,
            Some(t) => match t.get_ref().as_str() {
                "small" => Tracer::Small,
                "large" => Tracer::Large,
                other => {
                    return Err(self.err(
                        Some(t.span()),
                        "analysis.tracer",
                        format!("\"{other}\""),
                        "\"small\", \"large\"",
                    ));
                }
            },
        };
        Ok((d_small, d_large, tracer))
    }

    /// `[output]`: the sampling and profile intervals (whole numbers of each other and of the
    /// run), the depth bins against the bed depth `nominal`, VTK and checkpoint intervals.
    fn sampling(
        &self,
        o: &RawOutput,
        run: &RawRun,
        duration: f64,
        nominal: f64,
        d_small: f64,
        d_large: f64,
    ) -> Result<Sampling, CaseError> {
        let sample_interval = self.range(
            &o.sample_interval,
            "output.sample_interval",
            End::Open(0.0),
            End::Closed(duration),
            " s (<= run.duration)",
        )?;
        let profile_interval = self.range(
            &o.profile_interval,
            "output.profile_interval",
            End::Closed(sample_interval),
            End::Closed(duration),
            " s (>= sample_interval, <= run.duration)",
        )?;
        // Rounding to whole samples and windows must not shorten the run or drop a window:
        // the duration is a whole number of profile intervals, those of sample intervals.
        self.multiple(
            &o.profile_interval,
            "output.profile_interval",
            profile_interval,
            sample_interval,
            "sample intervals",
        )?;
        self.multiple(
            &run.duration,
            "run.duration",
            duration,
            profile_interval,
            "profile intervals",
        )?;
        // The samples of one profile window are held in memory: bound their number before the
        // run allocates them.
        if profile_interval / sample_interval > MAX_SAMPLES_PER_PROFILE {
            return Err(self.err(
                Some(o.sample_interval.span()),
                "output.sample_interval",
                sample_interval,
                &format!(
                    ">= profile_interval / {MAX_SAMPLES_PER_PROFILE} = {:e} s (at most \
                     {MAX_SAMPLES_PER_PROFILE} samples per profile)",
                    profile_interval / MAX_SAMPLES_PER_PROFILE
                ),
            ));
        }
        let bins = match &o.bins {
            None => None,
            Some(b) => {
                let bins = *b.get_ref();
                if !(2..=1000).contains(&bins) {
                    return Err(self.err(Some(b.span()), "output.bins", bins, "[2, 1000]"));
                }
                if nominal / (bins as f64) < 0.5 * d_small {
                    return Err(self.err(
                        Some(b.span()),
                        "output.bins",
                        bins,
                        &format!(
                            "bins at least half a small diameter thick: <= {} for a bed about \
                             {:.4} m deep",
                            (nominal / (0.5 * d_small)).floor(),
                            nominal
                        ),
                    ));
                }
                Some(bins as usize)
            }
        };
        let bin_width = self.opt(&o.bin_width, 0.5, |v| {
            self.range(
                v,
                "output.bin_width",
                End::Closed(0.25 * d_small / d_large),
                End::Closed(nominal / (2.0 * d_large)),
                " large diameters (at least a quarter small diameter, at most half the bed)",
            )
        })?;
        let vtk_interval = self.opt(&o.vtk_interval, 0.0, |v| {
            self.range(
                v,
                "output.vtk_interval",
                End::Closed(0.0),
                End::Closed(duration),
                " s (0: no VTK)",
            )
        })?;
        let vtk_encoding = self.vtk_encoding(&o.vtk_encoding, dem::io::vtk::VtkEncoding::Ascii)?;
        let checkpoint_interval = self.opt(&o.checkpoint_interval, 0.0, |v| {
            self.range(
                v,
                "output.checkpoint_interval",
                End::Closed(0.0),
                End::Closed(duration),
                " s (0: none)",
            )
        })?;
        Ok(Sampling {
            sample_interval,
            profile_interval,
            bins,
            bin_width,
            vtk_interval,
            vtk_encoding,
            checkpoint_interval,
        })
    }
}

/// The resolved `[output]` fields.
struct Sampling {
    sample_interval: f64,
    profile_interval: f64,
    bins: Option<usize>,
    bin_width: f64,
    vtk_interval: f64,
    vtk_encoding: dem::io::vtk::VtkEncoding,
    checkpoint_interval: f64,
}

/// Largest base coverage accepted (random sequential addition of disks jams at 0.547).
pub const MAX_BASE_COVERAGE: f64 = 0.5;
