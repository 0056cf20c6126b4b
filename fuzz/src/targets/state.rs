//! Targets of the saved state: the engine's checkpoints (`checkpoint`) and the case
//! framework's (`framework`), checksums re-summed so that mutations reach the content.

use crate::engine::{Outcome, Target, chain, judge};
use crate::*;
use arbitrary::Unstructured;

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

pub(crate) fn checkpoint_target() -> Target {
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

pub(crate) fn framework_target() -> Target {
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
