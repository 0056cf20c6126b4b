//! `segflow case`: the embedded cases, listed and printed.
//!
//! `segflow case list` names every embedded case with its system, size and the first line of
//! its description; `segflow case show NAME [--set KEY=VALUE]...` prints a case (an embedded
//! name or a file) with the overrides applied, after its system has parsed and validated it,
//! so the text printed is a case file that `segflow run` accepts: the starting point for a
//! user's own case (`segflow case show drum --set drum.rpm=10 > my_drum.toml`).

use crate::cli::output::{print_json, table};
use crate::cli::run::{read_case, unknown_system};
use crate::framework::System;
use crate::framework::casefile::read_header;
use crate::framework::overrides::{self, Override};
use crate::systems::{self, EMBEDDED, Visit};
use clap::{Args, Subcommand};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Arguments of `segflow case`.
#[derive(Debug, Args)]
pub struct CaseArgs {
    /// What to do with the cases.
    #[command(subcommand)]
    pub command: CaseCommand,
}

/// The subcommands of `segflow case`.
#[derive(Debug, Subcommand)]
pub enum CaseCommand {
    /// List the embedded cases: name, system, particles, realisations and description.
    List {
        /// One JSON document on stdout instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Print a case (embedded name or file) with `--set` overrides applied, checked by its
    /// system.
    Show(ShowArgs),
}

/// Arguments of `segflow case show`.
#[derive(Debug, Args)]
pub struct ShowArgs {
    /// An embedded case name (`segflow case list`) or a case file.
    pub case: PathBuf,
    /// Override a case field before printing: KEY is a dotted path (`drum.rpm`,
    /// `species[0].diameter`), VALUE a TOML literal; repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = overrides::parse_set)]
    pub set: Vec<Override>,
}

/// One line of `segflow case list`.
#[derive(Debug, Serialize)]
pub struct CaseEntry {
    /// The embedded name (what `segflow run NAME` takes).
    pub name: &'static str,
    /// The system the case runs on.
    pub system: String,
    /// Particles of one realisation.
    pub particles: u64,
    /// Independent realisations.
    pub realisations: u64,
    /// The first line of the case file's leading comment.
    pub description: String,
}

/// Parses and validates `text` with system `S`, giving its sizes.
struct Check<'a> {
    text: &'a str,
    origin: &'a Path,
}

impl Visit for Check<'_> {
    type Output = anyhow::Result<crate::framework::Sizes>;
    fn visit<S: System>(self) -> Self::Output {
        let case = S::parse(self.text, self.origin)?;
        Ok(S::sizes(&case))
    }
}

/// Checks `text` (from `origin`) with the system its header names; gives the system's name
/// and the case's sizes.
fn check(text: &str, origin: &Path) -> anyhow::Result<(String, crate::framework::Sizes)> {
    let header = read_header(text, origin)?;
    let sizes = systems::dispatch(&header.system, Check { text, origin })
        .unwrap_or_else(|| Err(unknown_system(text, origin, &header)))?;
    Ok((header.system, sizes))
}

/// The first line of a case file's leading comment block (without `# `).
fn description(text: &str) -> String {
    text.lines()
        .map(str::trim)
        .take_while(|l| l.starts_with('#'))
        .map(|l| l.trim_start_matches('#').trim())
        .find(|l| !l.is_empty())
        .unwrap_or("")
        .to_string()
}

/// The embedded cases, each checked by its system.
pub fn entries() -> anyhow::Result<Vec<CaseEntry>> {
    EMBEDDED
        .iter()
        .map(|&(name, text)| {
            let origin = PathBuf::from(format!("<embedded {name}.toml>"));
            let (system, sizes) = check(text, &origin)?;
            Ok(CaseEntry {
                name,
                system,
                particles: sizes.particles,
                realisations: sizes.realisations,
                description: description(text),
            })
        })
        .collect()
}

/// Runs `segflow case`.
pub fn run(args: CaseArgs) -> anyhow::Result<()> {
    match args.command {
        CaseCommand::List { json } => {
            let list = entries()?;
            if json {
                return print_json(&list);
            }
            let head = ["name", "system", "particles", "realisations", "description"];
            let mut rows: Vec<Vec<String>> = vec![head.iter().map(|h| h.to_string()).collect()];
            rows.extend(list.iter().map(|e| {
                vec![
                    e.name.to_string(),
                    e.system.clone(),
                    e.particles.to_string(),
                    e.realisations.to_string(),
                    e.description.clone(),
                ]
            }));
            print!("{}", table(&rows));
            Ok(())
        }
        CaseCommand::Show(a) => {
            let (text, origin) = read_case(&a.case)?;
            let text = overrides::apply(&text, &origin, &a.set)?;
            check(&text, &origin)?;
            print!("{text}");
            if !text.ends_with('\n') {
                println!();
            }
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every case file shipped in `cases/cases/` (embedded or not) parses and validates with
    /// the system its header names, so a documented command never starts on a broken file.
    #[test]
    fn every_shipped_case_file_checks() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases");
        let mut n = 0;
        for e in std::fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            if p.extension().and_then(|x| x.to_str()) != Some("toml") {
                continue;
            }
            let text = std::fs::read_to_string(&p).unwrap();
            check(&text, &p).unwrap_or_else(|e| panic!("{}: {e:#}", p.display()));
            n += 1;
        }
        assert!(n >= 10, "{n} case files in {}", dir.display());
    }
}
