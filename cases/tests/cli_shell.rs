//! `segflow completions`, `segflow man` and `segflow --version` end to end.

use std::process::Command;

fn segflow() -> Command {
    Command::new(env!("CARGO_BIN_EXE_segflow"))
}

fn stdout_of(args: &[&str]) -> String {
    let out = segflow().args(args).output().unwrap();
    assert!(
        out.status.success(),
        "segflow {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

const SUBCOMMANDS: [&str; 15] = [
    "demo",
    "run",
    "sweep",
    "case",
    "coarse-grain",
    "solve",
    "predict",
    "fit",
    "diagnose",
    "discover",
    "pegs",
    "report",
    "bench",
    "completions",
    "man",
];

#[test]
fn bash_completions_name_every_subcommand_and_nested_options() {
    let script = stdout_of(&["completions", "bash"]);
    assert!(script.contains("complete -F _segflow"), "{script:.400}");
    // The top-level word list offers every subcommand.
    let top = script
        .lines()
        .find(|l| l.contains("opts=\"") && l.contains("coarse-grain"))
        .expect("a top-level opts line listing the subcommands");
    for sub in SUBCOMMANDS {
        assert!(
            top.split(|c: char| c == '"' || c.is_whitespace())
                .any(|w| w == sub),
            "`{sub}` missing from {top}"
        );
    }
    // Nested subcommands get their own case branch, e.g. `segflow pegs walk`.
    assert!(
        script.contains("segflow__subcmd__pegs__subcmd__walk"),
        "no pegs walk branch"
    );
}

#[test]
fn other_shells_and_a_bad_shell() {
    assert!(stdout_of(&["completions", "zsh"]).contains("#compdef segflow"));
    assert!(stdout_of(&["completions", "fish"]).contains("complete -c segflow"));
    let out = segflow().args(["completions", "tcsh"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("tcsh") && err.contains("bash"), "{err}");
}

/// Minimal roff checks: every line is text or a request/macro (`.XX`) or an escape, and the
/// page has the title and the sections of a man page.
fn check_roff(page: &str, name: &str) {
    let lines: Vec<&str> = page.lines().collect();
    let th = lines
        .iter()
        .find(|l| l.starts_with(".TH "))
        .unwrap_or_else(|| panic!("no .TH title line in {name}"));
    assert!(th.starts_with(&format!(".TH {name} 1 ")), "{th}");
    let sh: Vec<&str> = lines
        .iter()
        .filter_map(|l| l.strip_prefix(".SH "))
        .collect();
    for s in ["NAME", "SYNOPSIS", "DESCRIPTION", "OPTIONS"] {
        assert!(sh.contains(&s), "section {s} missing in {name}: {sh:?}");
    }
    // NAME is "name \- summary" on the line after `.SH NAME`.
    let i = lines.iter().position(|l| *l == ".SH NAME").unwrap();
    assert!(
        lines[i + 1].starts_with(&format!("{} \\- ", name.replace('-', "\\-"))),
        "NAME line: {}",
        lines[i + 1]
    );
    for l in &lines {
        if let Some(req) = l.strip_prefix('.') {
            let m: String = req
                .chars()
                .take_while(|c| c.is_ascii_alphabetic())
                .collect();
            assert!(
                [
                    "TH", "SH", "SS", "TP", "PP", "P", "IP", "B", "I", "RS", "RE", "br", "ie",
                    "el", "nh", "ad", "EX", "EE", "sp"
                ]
                .contains(&m.as_str())
                    || req.starts_with('\\')
                    || req.starts_with("\\\""),
                "unexpected roff request `.{req}` in {name}"
            );
        }
    }
}

#[test]
fn man_page_is_roff_with_name_section() {
    let page = stdout_of(&["man"]);
    check_roff(&page, "segflow");
    assert!(page.contains(".SH SUBCOMMANDS"));
    for sub in SUBCOMMANDS {
        let entry = format!("segflow\\-{}(1)", sub.replace('-', "\\-"));
        assert!(page.contains(&entry), "{entry}");
    }
}

#[test]
fn man_out_writes_one_page_per_subcommand() {
    let dir = tempfile::tempdir().unwrap();
    let out = segflow()
        .args(["man", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for name in [
        "segflow",
        "segflow-demo",
        "segflow-pegs-walk",
        "segflow-bench",
    ] {
        let page = std::fs::read_to_string(dir.path().join(format!("{name}.1"))).unwrap();
        check_roff(&page, name);
    }
    // A file where the directory should be is a usage error.
    let file = dir.path().join("segflow.1");
    let out = segflow()
        .args(["man", "--out"])
        .arg(&file)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn version_names_crate_version_and_commit() {
    let v = stdout_of(&["--version"]);
    let line = v.trim();
    let expected = format!("segflow {} (commit ", env!("CARGO_PKG_VERSION"));
    assert!(line.starts_with(&expected), "{line}");
    let commit = line[expected.len()..]
        .strip_suffix(')')
        .unwrap_or_else(|| panic!("no closing parenthesis: {line}"));
    let hash = commit.strip_suffix("-dirty").unwrap_or(commit);
    assert!(
        commit == "unknown" || (hash.len() >= 7 && hash.chars().all(|c| c.is_ascii_hexdigit())),
        "commit field `{commit}`"
    );
    // Built inside a git checkout with git at hand: the field is that checkout's HEAD.
    let head = std::process::Command::new("git")
        .args(["rev-parse", "--short", "HEAD"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output();
    if let Ok(out) = head
        && out.status.success()
    {
        let head = String::from_utf8_lossy(&out.stdout).trim().to_string();
        assert_eq!(hash, head, "{line}");
    }
}
