//! `segflow-fuzz TARGET [--execs N] [--seconds S] [--seed K]`: structure-aware fuzzing of one
//! parser or loader of segflow (or `all`, one after the other).
//!
//! Targets: `case` (case files of every system, each input through every system's parser), `dataset` (dataset.toml + profiles.csv), `dump`
//! (LAMMPS/LIGGGHTS dumps and their conversion to a dataset), `datafile` (LAMMPS data files),
//! `checkpoint` (DEM checkpoints, checksum re-summed so the content is reached), `framework`
//! (the case framework's checkpoints of both systems, from real stopped runs; checksum
//! re-summed), `model` (model files of `segflow solve`), `report` (the HTML report from a
//! folder's fit.json, diagnosis.json and summary.json), `cli` (the command line: every subcommand's options,
//! parsed; `predict` also run). A finding (panic, allocation over 1 GiB, execution over 20 s,
//! an error message that names no file, says line 0 or prints Rust debug text) is saved under
//! `fuzz/findings/` and counted; the exit status is 1 when there is one.

mod engine;

use arbitrary::Unstructured;
use clap::{CommandFactory, Parser};
use engine::{Outcome, Target, chain, judge};
use std::path::{Path, PathBuf};

#[global_allocator]
static ALLOC: engine::Guarded = engine::Guarded;

const CASE_DEMO: &str = include_str!("../corpus/case_demo.toml");
const CASE_FULL: &str = include_str!("../corpus/case_periodic_chute.toml");
const CASE_PEGS: &str = include_str!("../corpus/case_pegs.toml");
const DATASET_TOML: &str = include_str!("../corpus/dataset.toml");
const PROFILES_CSV: &str = include_str!("../corpus/profiles.csv");
const DUMP_SMALL: &str = include_str!("../corpus/small.dump");
const DUMP_TWO: &str = include_str!("../corpus/two_frames.dump");
const DATA_SMALL: &str = include_str!("../corpus/small.data");
const MODEL: &str = include_str!("../corpus/model.toml");
const CASE_TINY_CHUTE: &str = include_str!("../../cases/tests/data/tiny_chute.toml");
const REPORT_FIT: &str = include_str!("../corpus/report_fit.json");
const REPORT_DIAGNOSIS: &str = include_str!("../corpus/report_diagnosis.json");
const REPORT_SUMMARY: &str = include_str!("../corpus/report_summary.json");

/// Separates dataset.toml from profiles.csv in a `dataset` input.
const CSV_MARK: &str = "\n#### profiles.csv ####\n";
/// Separates the files of a `report` input.
const REPORT_MARKS: [&str; 2] = ["\n#### diagnosis.json ####\n", "\n#### summary.json ####\n"];

fn no_fixup(_: &mut [u8], _: &mut Unstructured<'_>) {}

fn text(input: &[u8]) -> std::borrow::Cow<'_, str> {
    String::from_utf8_lossy(input)
}

fn scratch() -> PathBuf {
    // A memory file system where there is one: the loaders read real files.
    let base = if Path::new("/dev/shm").is_dir() {
        PathBuf::from("/dev/shm")
    } else {
        std::env::temp_dir()
    };
    let d = base.join(format!("segflow-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("scratch folder");
    d
}

fn case_target() -> Target {
    Target {
        name: "case",
        seeds: [CASE_DEMO, CASE_FULL, CASE_PEGS]
            .into_iter()
            .chain(cases::systems::EMBEDDED.iter().map(|(_, t)| *t))
            .map(|t| t.as_bytes().to_vec())
            .collect(),
        dictionary: vec![
            "version",
            "case",
            "name",
            "seed",
            "materials",
            "contact",
            "mixture",
            "species",
            "box",
            "base",
            "flow",
            "initial",
            "run",
            "output",
            "analysis",
            "diameter",
            "volume_fraction",
            "count",
            "material",
            "depth",
            "length",
            "width",
            "coverage",
            "angle",
            "gravity",
            "packing",
            "settle_time",
            "duration",
            "time_step",
            "sample_interval",
            "profile_interval",
            "bins",
            "vtk_interval",
            "checkpoint_interval",
            "youngs_modulus",
            "poisson_ratio",
            "density",
            "friction",
            "restitution",
            "rolling_friction",
            "yield_stress",
            "model",
            "stiffness",
            "small",
            "tracer",
            "d_small",
            "d_large",
            "fit",
            "[[mixture.species]]",
            "[materials.x]",
            "system",
            "device",
            "dem",
            "particle_diameter",
            "peg_diameter",
            "spacing",
            "columns",
            "trials",
            "walk_trials",
            "bin_width",
        ]
        .into_iter()
        .chain(case_words())
        .collect(),
        binary: false,
        fixup: no_fixup,
        exec: Box::new(|input| {
            // Every system's parser on every input: a file mutated towards another system's
            // keys and back reaches them all.
            let path = Path::new("fuzz-case.toml");
            let t = text(input);
            let mut refused = Vec::new();
            let mut accepted = Vec::new();
            for (name, _) in cases::systems::SYSTEMS {
                let r = cases::systems::dispatch(name, ParseVisit { text: &t, path })
                    .expect("a listed system dispatches");
                match r {
                    Ok(()) => accepted.push(*name),
                    Err(m) => match judge(m, "fuzz-case.toml", true) {
                        Outcome::Err(m) => refused.push(format!("{name}: {m}")),
                        bad => return bad,
                    },
                }
            }
            if accepted.is_empty() {
                Outcome::Err(refused.join(" | "))
            } else {
                Outcome::Ok(accepted.join(", "))
            }
        }),
    }
}

/// Parses a case text with one system's parser (`S::parse`), its error chain as the message.
struct ParseVisit<'a> {
    text: &'a str,
    path: &'a Path,
}

impl cases::systems::Visit for ParseVisit<'_> {
    type Output = Result<(), String>;
    fn visit<S: cases::framework::System>(self) -> Result<(), String> {
        S::parse(self.text, self.path)
            .map(|_| ())
            .map_err(|e| chain(&e))
    }
}

/// The keys and table names of every embedded case file (the dictionary of `case`).
fn case_words() -> Vec<&'static str> {
    let mut words: Vec<&'static str> = Vec::new();
    for (_, text) in cases::systems::EMBEDDED {
        for line in text.lines() {
            let l = line.trim();
            let w = if l.starts_with('[') {
                l.split(']').next().map(|h| h.trim_start_matches('['))
            } else {
                l.split('=')
                    .next()
                    .map(str::trim)
                    .filter(|_| l.contains('='))
            };
            if let Some(w) = w.filter(|w| !w.is_empty() && !w.starts_with('#'))
                && !words.contains(&w)
            {
                words.push(w);
            }
        }
    }
    words
}

fn dataset_target() -> Target {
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

fn dump_target() -> Target {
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

fn datafile_target() -> Target {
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

/// A small system with walls, a plane and contacts, checkpointed after a few steps.
fn checkpoint_seed() -> Vec<u8> {
    use dem::setup::chute::{ChuteSetup, chute_builder};
    let data = dem::setup::lammps_data::LammpsData::parse(DATA_SMALL, "small.data")
        .expect("seed data file parses");
    let mut sys = chute_builder(&data, &ChuteSetup::default())
        .expect("seed builder")
        .build()
        .expect("seed system");
    sys.run(20, &mut []).expect("seed steps");
    sys.checkpoint_bytes()
}

use dem::checkpoint::fnv1a;

/// Re-sums the checksum (nine inputs in ten) so that mutations reach the content.
fn checkpoint_fixup(input: &mut [u8], u: &mut Unstructured<'_>) {
    if input.len() >= 28 && u.int_in_range(0..=9u8).unwrap_or(0) != 0 {
        let end = input.len() - 8;
        let sum = fnv1a(&input[20..end]);
        input[end..].copy_from_slice(&sum.to_le_bytes());
    }
}

fn checkpoint_target() -> Target {
    let mut n = 0u64;
    Target {
        name: "checkpoint",
        seeds: vec![checkpoint_seed()],
        dictionary: vec![],
        binary: true,
        fixup: checkpoint_fixup,
        exec: Box::new(move |input| {
            let path = Path::new("fuzz.ckpt");
            match dem::System::from_checkpoint_bytes(input, path) {
                Ok(mut sys) => {
                    let e = sys.energy();
                    // A restored state must also step (one input in eight: steps are slow).
                    n += 1;
                    if n % 8 == 0
                        && let Err(err) = sys.run(2, &mut [])
                    {
                        return judge(chain(&err), "", false);
                    }
                    Outcome::Ok(format!(
                        "{} particles, E finite {}",
                        sys.particles().len(),
                        e.kinetic.is_finite()
                    ))
                }
                Err(e) => judge(chain(&e), "fuzz.ckpt", true),
            }
        }),
    }
}

/// Framework checkpoints (`checkpoint.bin` of `segflow run`) of both systems, from real
/// runs stopped part way: the peg trials (recorders only) and a tiny chute (recorder in
/// progress and the engine state).
fn framework_seeds() -> Vec<Vec<u8>> {
    use cases::framework::{self, Mode, RunOptions, System};
    use cases::systems::{chute::PeriodicChute, pegs::PegSeparator};
    let dir = scratch().join("framework-seeds");
    let _ = std::fs::remove_dir_all(&dir);
    let opts = |name: &str, stop| RunOptions {
        out: dir.join(name),
        mode: Mode::Fresh,
        progress: false,
        stop_after: Some(stop),
    };
    let pegs = CASE_PEGS
        .replace("length = 0.208", "length = 0.03")
        .replace("\ntrials = 200", "\ntrials = 4");
    let pc = PegSeparator::parse(&pegs, Path::new("pegs.toml")).expect("seed pegs case");
    let p = framework::run::<PegSeparator>(&pc, &pegs, &opts("pegs", 2)).expect("seed pegs run");
    let cc = PeriodicChute::parse(CASE_TINY_CHUTE, Path::new("tiny.toml")).expect("seed chute");
    let c = framework::run::<PeriodicChute>(&cc, CASE_TINY_CHUTE, &opts("chute", 10))
        .expect("seed chute run");
    let seeds = [p.dir, c.dir]
        .iter()
        .map(|d| std::fs::read(d.join("checkpoint.bin")).expect("seed checkpoint"))
        .collect();
    let _ = std::fs::remove_dir_all(&dir);
    seeds
}

/// Re-sums the framework checkpoint's checksum (nine inputs in ten).
fn framework_fixup(input: &mut [u8], u: &mut Unstructured<'_>) {
    if input.len() >= 36 && u.int_in_range(0..=9u8).unwrap_or(0) != 0 {
        let sum = fnv1a(&input[36..]);
        input[28..36].copy_from_slice(&sum.to_le_bytes());
    }
}

fn framework_target() -> Target {
    use cases::framework::checkpoint::read;
    use cases::systems::{chute::PeriodicChute, pegs::PegSeparator};
    let path = scratch().join("fuzz-case.ckp");
    let mut n = 0u64;
    Target {
        name: "framework",
        seeds: framework_seeds(),
        dictionary: vec![
            "\"finished\"",
            "\"current\"",
            "\"case_json\"",
            "\"system\"",
            "\"pegs\"",
            "\"periodic_chute\"",
            "\"f:3ff0000000000000\"",
            "null",
            "[]",
        ],
        binary: true,
        fixup: framework_fixup,
        exec: Box::new(move |input| {
            std::fs::write(&path, input).expect("write checkpoint");
            let named = "fuzz-case.ckp";
            let pegs = read::<PegSeparator>(&path);
            let chute = read::<PeriodicChute>(&path);
            let mut ok = Vec::new();
            let mut refused = Vec::new();
            for (name, r) in [
                ("pegs", pegs.map(|(s, d)| (s.finished.len(), d))),
                ("chute", chute.map(|(s, d)| (s.finished.len(), d))),
            ] {
                match r {
                    Ok((k, sys)) => {
                        if let Some(mut sys) = sys {
                            n += 1;
                            if n % 8 == 0
                                && let Err(err) = sys.run(2, &mut [])
                            {
                                return judge(chain(&err), "", false);
                            }
                        }
                        ok.push(format!("{name}: {k} finished"));
                    }
                    Err(e) => match judge(e.to_string(), named, true) {
                        Outcome::Err(m) => refused.push(format!("{name}: {m}")),
                        bad => return bad,
                    },
                }
            }
            if ok.is_empty() {
                Outcome::Err(refused.join(" | "))
            } else {
                Outcome::Ok(ok.join(", "))
            }
        }),
    }
}

/// The HTML report of a folder from its fit.json, diagnosis.json and summary.json.
fn report_target() -> Target {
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

fn model_target() -> Target {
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

/// Every long option of every subcommand (and sub-subcommand), from the parser itself.
fn cli_words() -> (Vec<Vec<String>>, Vec<&'static str>) {
    let cmd = cases::cli::Cli::command();
    let mut paths: Vec<Vec<String>> = Vec::new();
    fn walk(c: &clap::Command, prefix: Vec<String>, out: &mut Vec<Vec<String>>) {
        let mut line = prefix.clone();
        for a in c.get_arguments() {
            if let Some(l) = a.get_long() {
                line.push(format!("--{l}"));
            }
        }
        out.push(line);
        for s in c.get_subcommands() {
            let mut p = prefix.clone();
            p.push(s.get_name().to_string());
            walk(s, p, out);
        }
    }
    walk(&cmd, Vec::new(), &mut paths);
    let dict: Vec<&'static str> = paths
        .iter()
        .flatten()
        .map(|s| &*Box::leak(s.clone().into_boxed_str()))
        .collect();
    (paths, dict)
}

/// Command lines are stored one argument a line.
fn cli_target() -> Target {
    let (paths, dict) = cli_words();
    let values = [
        "2.0", "-2.5", "0.5", "1e300", "-20", "0", "1e-320", "nan", "inf", "x",
    ];
    let mut seeds: Vec<Vec<u8>> = Vec::new();
    for p in &paths {
        let sub: Vec<&String> = p.iter().filter(|w| !w.starts_with("--")).collect();
        let opts: Vec<&String> = p.iter().filter(|w| w.starts_with("--")).collect();
        let mut line: Vec<String> = sub.iter().map(|s| s.to_string()).collect();
        for (i, o) in opts.iter().enumerate() {
            line.push(o.to_string());
            line.push(values[i % values.len()].to_string());
        }
        seeds.push(line.join("\n").into_bytes());
    }
    seeds.push(
        "predict\n--beta\n2.0\n--alpha\n2.1\n--c\n0.7467\n--size-ratio\n0.4286\n--shear-rate\n9.61"
            .into(),
    );
    Target {
        name: "cli",
        seeds,
        dictionary: dict,
        binary: false,
        fixup: no_fixup,
        exec: Box::new(|input| {
            let s = text(input);
            let args = std::iter::once("segflow").chain(s.lines());
            match cases::cli::Cli::try_parse_from(args) {
                Ok(cli) => match cli.command {
                    cases::cli::Command::Predict(a) => match cases::cli::predict::predict(&a) {
                        Ok(p) => {
                            let finite = p.t_s.is_finite() && p.t_s > 0.0 && p.f_crit.is_finite();
                            if finite {
                                Outcome::Ok("predict".into())
                            } else {
                                Outcome::BadMessage(format!("predict gave t_S = {}", p.t_s))
                            }
                        }
                        Err(e) => judge(format!("{e:#}"), "", false),
                    },
                    _ => Outcome::Ok("parsed".into()),
                },
                Err(e) => Outcome::Err(e.kind().to_string()),
            }
        }),
    }
}

fn target(name: &str) -> Option<Target> {
    Some(match name {
        "case" => case_target(),
        "dataset" => dataset_target(),
        "dump" => dump_target(),
        "datafile" => datafile_target(),
        "checkpoint" => checkpoint_target(),
        "model" => model_target(),
        "cli" => cli_target(),
        "framework" => framework_target(),
        "report" => report_target(),
        _ => return None,
    })
}

const TARGETS: [&str; 9] = [
    "case",
    "dataset",
    "dump",
    "datafile",
    "checkpoint",
    "framework",
    "model",
    "report",
    "cli",
];

fn main() -> std::process::ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: segflow-fuzz TARGET|all [--execs N] [--seconds S] [--seed K]\n\
                 targets: case dataset dump datafile checkpoint framework model report cli";
    let Some(which) = args.first() else {
        eprintln!("{usage}");
        return std::process::ExitCode::from(2);
    };
    let mut execs = u64::MAX;
    let mut seconds = f64::INFINITY;
    let mut seed = 1u64;
    let mut it = args[1..].iter();
    while let Some(a) = it.next() {
        let v = it.next().map(String::as_str).unwrap_or("");
        let ok = match a.as_str() {
            "--execs" => v.parse().map(|x| execs = x).is_ok(),
            "--seconds" => v.parse().map(|x| seconds = x).is_ok(),
            "--seed" => v.parse().map(|x| seed = x).is_ok(),
            _ => false,
        };
        if !ok {
            eprintln!("bad option `{a} {v}`\n{usage}");
            return std::process::ExitCode::from(2);
        }
    }
    if execs == u64::MAX && seconds.is_infinite() {
        eprintln!("give --execs N or --seconds S\n{usage}");
        return std::process::ExitCode::from(2);
    }
    let names: Vec<&str> = if which == "all" {
        TARGETS.to_vec()
    } else {
        vec![which.as_str()]
    };
    engine::start_watchdog();
    let mut any = false;
    for name in names {
        let Some(mut t) = target(name) else {
            eprintln!("unknown target `{name}`\n{usage}");
            return std::process::ExitCode::from(2);
        };
        let r = engine::campaign(&mut t, seed, execs, seconds);
        println!(
            "{name}: {} executions in {:.1} s ({:.0}/s), {} accepted, {} outcome classes, pool {}, {} findings",
            r.execs,
            r.seconds,
            r.execs as f64 / r.seconds.max(1e-9),
            r.accepted,
            r.classes,
            r.pool,
            r.findings.len()
        );
        for (what, path) in &r.findings {
            println!("  FINDING {what}\n    input: {}", path.display());
        }
        any |= !r.findings.is_empty();
    }
    let _ = std::fs::remove_dir_all(scratch());
    if any {
        std::process::ExitCode::from(1)
    } else {
        std::process::ExitCode::SUCCESS
    }
}
