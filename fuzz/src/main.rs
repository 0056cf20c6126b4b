//! `segflow-fuzz TARGET [--execs N] [--seconds S] [--seed K]`: structure-aware fuzzing of one
//! parser or loader of segflow (or `all`, one after the other).
//!
//! Targets: `case` (case files of every system, each input through every system's parser), `dataset` (dataset.toml + profiles.csv), `dump`
//! (LAMMPS/LIGGGHTS dumps and their conversion to a dataset), `datafile` (LAMMPS data files),
//! `stl` (STL meshes, ASCII and binary, into wall meshes),
//! `checkpoint` (DEM checkpoints, checksum re-summed so the content is reached), `framework`
//! (the case framework's checkpoints of both systems, from real stopped runs; checksum
//! re-summed), `model` (model files of `segflow solve`), `report` (the HTML report from a
//! folder's fit.json, diagnosis.json and summary.json), `cli` (the command line: every subcommand's options,
//! parsed; `predict` also run). A finding (panic, allocation over 1 GiB, execution over 20 s,
//! an error message that names no file, says line 0 or prints Rust debug text) is saved under
//! `fuzz/findings/` and counted; the exit status is 1 when there is one.

mod engine;

use arbitrary::Unstructured;
use clap::Parser;
use engine::Target;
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

mod targets;
use targets::{files::*, input::*, state::*};

fn target(name: &str) -> Option<Target> {
    Some(match name {
        "case" => case_target(),
        "dataset" => dataset_target(),
        "dump" => dump_target(),
        "datafile" => datafile_target(),
        "stl" => stl_target(),
        "checkpoint" => checkpoint_target(),
        "model" => model_target(),
        "cli" => cli_target(),
        "framework" => framework_target(),
        "report" => report_target(),
        _ => return None,
    })
}

const TARGETS: [&str; 10] = [
    "case",
    "dataset",
    "dump",
    "datafile",
    "stl",
    "checkpoint",
    "framework",
    "model",
    "report",
    "cli",
];

fn main() -> std::process::ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: segflow-fuzz TARGET|all [--execs N] [--seconds S] [--seed K]\n\
                 targets: case dataset dump datafile stl checkpoint framework model report cli";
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
