//! `segflow case list|show` and the global `--threads` end to end.

use std::process::{Command, Output};

fn segflow(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_segflow"))
        .args(args)
        .output()
        .unwrap()
}

fn ok(args: &[&str]) -> String {
    let out = segflow(args);
    assert!(
        out.status.success(),
        "segflow {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn list_names_every_embedded_case_with_its_system_and_size() {
    let v: serde_json::Value = serde_json::from_str(&ok(&["case", "list", "--json"])).unwrap();
    let list = v.as_array().unwrap();
    let names: Vec<&str> = list.iter().map(|e| e["name"].as_str().unwrap()).collect();
    for (name, _) in cases::systems::EMBEDDED {
        assert!(names.contains(name), "{name} missing from {names:?}");
    }
    let demo = list.iter().find(|e| e["name"] == "demo").unwrap();
    assert_eq!(demo["system"], "periodic_chute");
    assert!(demo["particles"].as_u64().unwrap() > 100, "{demo}");
    assert!(!demo["description"].as_str().unwrap().is_empty());
    let table = ok(&["case", "list"]);
    assert!(table.starts_with("name"), "{table}");
    assert_eq!(table.lines().count(), list.len() + 2, "{table}");
}

#[test]
fn show_prints_a_case_that_runs_with_the_overrides_applied() {
    let text = ok(&["case", "show", "drum", "--set", "drum.rpm=10"]);
    assert!(text.lines().any(|l| l.trim() == "rpm = 10"), "{text}");
    // the printed text is a case file its system accepts
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("my_drum.toml");
    std::fs::write(&file, &text).unwrap();
    let again = ok(&["case", "show", file.to_str().unwrap()]);
    assert_eq!(again, text);
    // without overrides it is the embedded file itself
    let plain = ok(&["case", "show", "pegs"]);
    assert_eq!(
        plain.trim_end(),
        cases::systems::EMBEDDED
            .iter()
            .find(|(n, _)| *n == "pegs")
            .unwrap()
            .1
            .trim_end()
    );
}

#[test]
fn show_refuses_a_bad_override_and_an_unknown_case() {
    let out = segflow(&["case", "show", "drum", "--set", "drum.rpm=-3"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("drum.rpm") && err.contains("allowed"), "{err}");
    assert!(out.stdout.is_empty(), "nothing printed for a bad case");
    let out = segflow(&["case", "show", "no_such_case"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("embedded cases") && err.contains("drum"),
        "{err}"
    );
}

#[test]
fn threads_is_one_count_except_for_the_dem_benchmark() {
    let out = segflow(&["--threads", "0", "case", "list"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--threads must be >= 1"));
    let out = segflow(&["case", "list", "--threads", "1,2"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("bench dem"));
    // accepted before or after the subcommand
    ok(&["--threads", "1", "case", "list"]);
    ok(&["case", "list", "--threads", "2"]);
}

#[test]
fn the_dem_benchmark_takes_a_list_of_thread_counts_with_equal_results() {
    let out = ok(&[
        "bench",
        "dem",
        "--steps",
        "20",
        "--warmup",
        "5",
        "--tile",
        "1",
        "--threads",
        "1,2",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let runs = v["runs"]
        .as_array()
        .unwrap_or_else(|| v.as_array().unwrap());
    let threads: Vec<u64> = runs
        .iter()
        .map(|r| r["threads"].as_u64().unwrap())
        .collect();
    assert_eq!(threads, [1, 2]);
    assert_eq!(runs[0]["state_digest"], runs[1]["state_digest"]);
}

#[test]
fn the_dem_benchmark_steps_the_demo_system_on_request() {
    let out = ok(&[
        "bench",
        "dem",
        "--system",
        "demo",
        "--steps",
        "10",
        "--warmup",
        "2",
        "--threads",
        "1",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let run = &v.as_array().unwrap()[0];
    assert_eq!(run["system"], "demo");
    // the demo's 1,495 flowing spheres and its base of wall spheres
    assert_eq!(run["particles"].as_u64().unwrap(), 1622);
    assert_eq!(run["step_threads"].as_u64().unwrap(), 1);
    // --tile belongs to the benchmark chute
    let bad = segflow(&[
        "bench", "dem", "--system", "demo", "--tile", "3", "--steps", "1",
    ]);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--tile"));
}
