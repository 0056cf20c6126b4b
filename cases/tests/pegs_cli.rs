//! `segflow pegs` from the outside: JSON keys, value checks with exit code 2, and the
//! subcommands that are not built yet.

use std::process::Command;

fn segflow(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_segflow"))
        .args(args)
        .output()
        .expect("running segflow")
}

#[test]
fn walk_json_has_the_documented_keys() {
    let out = segflow(&[
        "pegs",
        "walk",
        "--particle-diameter",
        "4.88e-3",
        "--peg-diameter",
        "3.18e-3",
        "--spacing",
        "19.05e-3",
        "--length",
        "0.726",
        "--angle",
        "26",
        "--trials",
        "2000",
        "--seed",
        "5",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "mean_exit_time",
        "most_probable_exit_time",
        "unhindered_time",
        "mean_collisions",
        "collisions_histogram",
        "exit_time_histogram",
    ] {
        assert!(v.get(key).is_some(), "missing key {key}");
    }
    let counts: u64 = v["collisions_histogram"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_u64().unwrap())
        .sum();
    assert_eq!(counts, 2000);
    assert!(v["mean_exit_time"].as_f64().unwrap() > v["unhindered_time"].as_f64().unwrap());
    // Same seed, same output.
    let again = segflow(&[
        "pegs",
        "walk",
        "--particle-diameter",
        "4.88e-3",
        "--trials",
        "2000",
        "--seed",
        "5",
        "--json",
    ]);
    assert_eq!(out.stdout, again.stdout);
}

#[test]
fn out_of_range_values_exit_2_with_the_allowed_range() {
    let out = segflow(&[
        "pegs",
        "walk",
        "--particle-diameter",
        "4e-3",
        "--angle",
        "95",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--angle") && err.contains("(0, 90)"), "{err}");

    let out = segflow(&["pegs", "walk", "--particle-diameter", "0.02"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--particle-diameter") && err.contains("d_eff"),
        "{err}"
    );

    let out = segflow(&[
        "pegs",
        "walk",
        "--particle-diameter",
        "4e-3",
        "--speed-carryover",
        "2",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("[-1, 1]"));

    let out = segflow(&["pegs", "s-curve", "--d-eff-max", "1.2"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn s_curve_and_readings_run_and_bad_dem_values_exit_2() {
    let out = segflow(&[
        "pegs", "s-curve", "--points", "4", "--trials", "500", "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v.as_array().unwrap().len(), 4);

    let out = segflow(&[
        "pegs",
        "readings",
        "--particle-diameter",
        "5e-3",
        "--trials",
        "500",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v.as_array().unwrap().len(), 8);

    let out = segflow(&["pegs", "dem", "--restitution", "0"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("(0, 1]"));
    let out = segflow(&["pegs", "compare", "--fit", "gravity_waves"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("transverse_jitter"));
}

#[test]
fn dem_runs_a_short_device_and_writes_its_trials() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("dem.json");
    let out = segflow(&[
        "pegs",
        "dem",
        "--trials",
        "3",
        "--length",
        "0.03",
        "--json",
        "--out",
        path.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "mean_exit_time",
        "most_probable_exit_time",
        "unhindered_time",
        "mean_collisions",
        "ks_walk_vs_dem",
    ] {
        assert!(v.get(key).is_some(), "missing key {key}");
    }
    assert_eq!(v["trials"].as_array().unwrap().len(), 3);
    let saved: serde_json::Value = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    assert_eq!(saved, v);
}

#[test]
fn table10_fits_every_subset_of_effects() {
    let out = segflow(&[
        "pegs",
        "table10",
        "--trials",
        "300",
        "--max-evaluations",
        "30",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let fits = v["fits"].as_array().unwrap();
    assert_eq!(fits.len(), 15);
    for f in fits {
        let fit = &f["fit"];
        assert!(
            fit["objective"].as_f64().unwrap() <= fit["start_objective"].as_f64().unwrap() + 1e-9
        );
    }
    assert_eq!(v["theory"].as_array().unwrap().len(), 2);
}

#[test]
fn compare_reports_the_fits_progress_in_plain_lines_when_stderr_is_not_a_terminal() {
    let args = [
        "pegs",
        "compare",
        "--spacings",
        "0.0104",
        "--length",
        "0.03",
        "--trials",
        "3",
        "--walk-trials",
        "200",
        "--max-evaluations",
        "20",
        "--bootstrap",
        "0",
        "--fit",
        "transverse_jitter",
    ];
    let out = segflow(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let err = String::from_utf8_lossy(&out.stderr);
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| l.starts_with("pegs compare: fit of the walk effects:"))
        .collect();
    assert!(lines.len() >= 5, "{err}");
    assert!(lines.iter().any(|l| l.contains(" 50 %")), "{err}");
    // --json keeps stderr free of progress
    let mut quiet = args.to_vec();
    quiet.push("--json");
    let out = segflow(&quiet);
    assert!(out.status.success());
    assert!(
        !String::from_utf8_lossy(&out.stderr).contains("fit of the walk effects"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}
