//! Targets of the files segflow reads: datasets, LAMMPS/LIGGGHTS dumps and data files, STL
//! meshes, model files and the folder behind the HTML report.

use crate::engine::{Outcome, Target, chain, judge};
use crate::*;

pub(crate) fn dataset_target() -> Target {
    let dir = scratch().join("dataset");
    std::fs::create_dir_all(&dir).expect("dataset folder");
    Target {
        name: "dataset",
        seeds: vec![format!("{DATASET_TOML}{CSV_MARK}{PROFILES_CSV}").into_bytes()],
        dictionary: vec![
            "name",
            "description",
            "mixture",
            "d_small",
            "d_large",
            "c_mean",
            "flow",
            "height",
            "files",
            "profiles",
            "provenance",
            "t",
            "y",
            "c",
            "c_err",
            "gamma_dot",
            "T",
            "vx",
            "phi",
            "[mixture]",
            "[flow]",
        ],
        binary: false,
        fixup: no_fixup,
        exec: Box::new(move |input| {
            let s = text(input);
            let (toml, csv) = s.split_once(CSV_MARK).unwrap_or((&s, PROFILES_CSV));
            // The `files.profiles` path must stay inside the scratch folder.
            let toml = toml.replace("..", "_").replace('/', "_");
            std::fs::write(dir.join("dataset.toml"), toml).expect("write dataset.toml");
            std::fs::write(dir.join("profiles.csv"), csv).expect("write profiles.csv");
            match fitting::Dataset::load(&dir) {
                Ok(ds) => match ds.profiles() {
                    Ok(p) => Outcome::Ok(format!("{} x {}", p.times.len(), p.n_bins())),
                    Err(e) => judge(chain(&e), "dataset", true),
                },
                Err(e) => {
                    let m = chain(&e);
                    // Every message names dataset.toml or the profile file it read.
                    let names = m.contains("dataset.toml") || m.contains("dataset/");
                    if names {
                        judge(m, "", false)
                    } else {
                        Outcome::BadMessage(m)
                    }
                }
            }
        }),
    }
}

pub(crate) fn dump_target() -> Target {
    let mut n = 0u64;
    Target {
        name: "dump",
        seeds: vec![DUMP_SMALL.into(), DUMP_TWO.into()],
        dictionary: vec![
            "ITEM:", "TIMESTEP", "TIME", "UNITS", "NUMBER", "OF", "ATOMS", "BOX", "BOUNDS", "pp",
            "ff", "xy", "xz", "yz", "id", "type", "x", "y", "z", "xu", "xs", "vx", "vy", "vz",
            "radius", "diameter", "omegax",
        ],
        binary: false,
        fixup: no_fixup,
        exec: Box::new(move |input| {
            let path = Path::new("fuzz.dump");
            let frames = match dem::io::dump::dump_text(input, path)
                .and_then(|t| dem::io::dump::parse_dump(t, path))
            {
                Ok(f) => f,
                Err(e) => return judge(chain(&e), "fuzz.dump", true),
            };
            let opts = dem::io::dump::ImportOptions {
                wall_types: vec![3],
                timestep_size: Some(1.3e-5),
                time_offset: 0.0,
            };
            let snaps: Result<Vec<_>, _> = frames.iter().map(|f| f.to_snapshot(&opts)).collect();
            let snaps = match snaps {
                Ok(s) => s,
                Err(e) => return judge(chain(&e), "", false),
            };
            // The conversion to a dataset on one input in four (it is the slower part).
            n += 1;
            if n % 4 == 0 {
                let o = cases::dataset::DatasetOptions {
                    bins: 4,
                    ..Default::default()
                };
                if let Err(e) = cases::dataset::dataset_from_snapshots(&snaps, &o) {
                    return judge(chain(&e), "", false);
                }
            }
            Outcome::Ok(format!("{} frames", frames.len()))
        }),
    }
}

pub(crate) fn datafile_target() -> Target {
    Target {
        name: "datafile",
        seeds: vec![DATA_SMALL.into()],
        dictionary: vec![
            "atoms",
            "atom",
            "types",
            "xlo",
            "xhi",
            "ylo",
            "yhi",
            "zlo",
            "zhi",
            "Atoms",
            "Velocities",
            "Masses",
            "Pair",
            "Bonds",
        ],
        binary: false,
        fixup: no_fixup,
        exec: Box::new(|input| {
            match dem::setup::lammps_data::LammpsData::parse(&text(input), "fuzz.data") {
                Ok(d) => {
                    let t = d.tile(2, 1);
                    Outcome::Ok(format!("{} atoms", t.atoms.len() / 2))
                }
                Err(e) => judge(chain(&e), "fuzz.data", true),
            }
        }),
    }
}

/// The HTML report of a folder from its fit.json, diagnosis.json and summary.json.
pub(crate) fn report_target() -> Target {
    let dir = scratch().join("report");
    std::fs::create_dir_all(&dir).expect("report folder");
    let seed = format!(
        "{REPORT_FIT}{}{REPORT_DIAGNOSIS}{}{REPORT_SUMMARY}",
        REPORT_MARKS[0], REPORT_MARKS[1]
    );
    Target {
        name: "report",
        seeds: vec![seed.into()],
        dictionary: vec![
            "null",
            "[]",
            "{}",
            "1e308",
            "-1",
            "\"NaN\"",
            "true",
            "\"effects\"",
            "\"params\"",
            "\"steps\"",
            "\"verdict\"",
            "\"chi2_red\"",
            "\"analysis\"",
            "\"history\"",
            "\"rows\"",
            "\"name\"",
            "\"value\"",
            "\"std_err\"",
            "\"<script>alert(1)</script>\"",
        ],
        binary: false,
        fixup: no_fixup,
        exec: Box::new(move |input| {
            let t = text(input);
            let (fit, rest) = t.split_once(REPORT_MARKS[0]).unwrap_or((&t, ""));
            let (diag, summary) = rest.split_once(REPORT_MARKS[1]).unwrap_or((rest, ""));
            for (name, body) in [
                ("fit.json", fit),
                ("diagnosis.json", diag),
                ("summary.json", summary),
            ] {
                let p = dir.join(name);
                if body.is_empty() {
                    let _ = std::fs::remove_file(&p);
                } else {
                    std::fs::write(&p, body).expect("write report input");
                }
            }
            match cases::cli::report::render(&dir) {
                Ok(html) => {
                    // whatever the input, no raw markup from it reaches the page
                    if html.contains("<script>alert") {
                        Outcome::BadMessage("input markup reached the page unescaped".into())
                    } else {
                        Outcome::Ok(format!("{} bytes", html.len() / 1000 * 1000))
                    }
                }
                Err(e) => judge(format!("{e:#}"), ".json", true),
            }
        }),
    }
}

pub(crate) fn model_target() -> Target {
    let path = scratch().join("fuzz-model.toml");
    Target {
        name: "model",
        seeds: vec![MODEL.into()],
        dictionary: vec![
            "version",
            "mixture",
            "d_small",
            "d_large",
            "flow",
            "height",
            "bins",
            "shear_rate",
            "gamma_dot",
            "temperature",
            "initial",
            "c_mean",
            "c",
            "model",
            "effects",
            "params",
            "beta",
            "alpha",
            "k_d",
            "output",
            "times",
            "t_end",
            "n_times",
            "solver",
            "cells_per_bin",
            "chute",
            "velocity",
            "u_base",
            "length",
            "n_x",
            "fraction",
            "saturation",
            "asymmetric",
            "diffusion_scale",
            "linear",
            "[chute]",
            "[solver]",
        ],
        binary: false,
        fixup: no_fixup,
        exec: Box::new(move |input| {
            std::fs::write(&path, input).expect("write model");
            match cases::cli::solve::resolve(&path) {
                Ok(r) => Outcome::Ok(format!("{} times", r.times.len())),
                Err(e) => {
                    let m = format!("{e:#}");
                    judge(m, "fuzz-model.toml", true)
                }
            }
        }),
    }
}

/// STL meshes (ASCII and binary) read into a wall mesh: welded, its edges classified, its
/// triangle grid built, and scaled.
pub(crate) fn stl_target() -> Target {
    Target {
        name: "stl",
        seeds: vec![
            include_bytes!("../../corpus/cube_ascii.stl").to_vec(),
            include_bytes!("../../corpus/cube_binary.stl").to_vec(),
        ],
        dictionary: vec![
            "solid", "facet", "normal", "outer", "loop", "vertex", "endloop", "endfacet",
            "endsolid",
        ],
        binary: false,
        fixup: no_fixup,
        exec: Box::new(|input| {
            let path = std::path::Path::new("fuzz.stl");
            let mesh = match dem::mesh::stl::parse_stl(path, input)
                .and_then(|facets| dem::TriMesh::from_facets(&facets))
            {
                Ok(m) => m,
                Err(e) => return judge(chain(&e), "fuzz.stl", true),
            };
            // As a case file does: a mesh that the scale and offset make degenerate is
            // reported with the file it came from (cases::framework::mesh).
            match mesh.transformed(2.0, [0.1, 0.0, -0.1]) {
                Ok(m) => Outcome::Ok(format!("{} triangles", m.len().min(4))),
                Err(e) => judge(format!("fuzz.stl: {}", chain(&e)), "fuzz.stl", true),
            }
        }),
    }
}
