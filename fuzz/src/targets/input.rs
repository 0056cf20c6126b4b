//! Targets of what a user types: case files of every system (`case`) and the command line
//! (`cli`).

use crate::engine::{Outcome, Target, chain, judge};
use crate::*;
use clap::CommandFactory;

pub(crate) fn case_target() -> Target {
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
pub(crate) fn cli_target() -> Target {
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
