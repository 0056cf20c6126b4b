//! Loader tests: every kind of bad input is rejected with the file, line and column, and a
//! written dataset reads back identically.

use fitting::data::{DataError, Dataset};
use std::path::{Path, PathBuf};

const TOML: &str = r#"name = "t"
description = "test"

[mixture]
d_small = 0.002
d_large = 0.004
c_mean = 0.5

[flow]
height = 0.03

[files]
profiles = "profiles.csv"
"#;

/// A valid CSV: 3 equal bins of a 0.03 m layer at t = 0, 10, 20.
fn good_csv() -> String {
    let mut s = String::from("t,y,c,c_err,gamma_dot\n");
    for t in [0, 10, 20] {
        for y in [0.005, 0.015, 0.025] {
            s.push_str(&format!("{t},{y},0.5,0.01,20\n"));
        }
    }
    s
}

fn write(dir: &Path, toml: &str, csv: &str) -> PathBuf {
    std::fs::write(dir.join("dataset.toml"), toml).unwrap();
    std::fs::write(dir.join("profiles.csv"), csv).unwrap();
    dir.to_path_buf()
}

fn load(toml: &str, csv: &str) -> Result<Dataset, DataError> {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), toml, csv);
    Dataset::load(&p)
}

fn err(toml: &str, csv: &str) -> String {
    let e = load(toml, csv).expect_err("must be rejected");
    e.to_string()
}

/// Replaces line `line` (1-based) of the good CSV.
fn with_line(line: usize, text: &str) -> String {
    let mut lines: Vec<String> = good_csv().lines().map(String::from).collect();
    lines[line - 1] = text.to_string();
    lines.join("\n") + "\n"
}

#[test]
fn a_good_dataset_loads_from_folder_or_toml() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), TOML, &good_csv());
    let a = Dataset::load(dir.path()).unwrap();
    let b = Dataset::load(&dir.path().join("dataset.toml")).unwrap();
    assert_eq!(a, b);
    let p = a.profiles().unwrap();
    assert_eq!(p.times, vec![0.0, 10.0, 20.0]);
    assert_eq!(p.n_bins(), 3);
    assert_eq!(p.n_fitted(), 6);
}

#[test]
fn the_reference_datasets_load() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data");
    for name in [
        "shared-asymmetric",
        "shared-control",
        "shared-local-shear-diffusion",
        "shared-saturation",
    ] {
        let d = Dataset::load(&root.join(name)).unwrap();
        let p = d.profiles().unwrap();
        assert_eq!(p.n_bins(), 20, "{name}");
        assert_eq!(p.times.len(), 13, "{name}");
    }
}

#[test]
fn missing_column_is_named() {
    let csv = good_csv().replace("t,y,c,c_err,gamma_dot", "t,y,c,gamma_dot");
    let csv: String = csv
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i == 0 {
                l.to_string()
            } else {
                let f: Vec<&str> = l.split(',').collect();
                format!("{},{},{},{}", f[0], f[1], f[2], f[4])
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let e = err(TOML, &csv);
    assert!(
        e.contains("profiles.csv, line 1: missing column `c_err`"),
        "{e}"
    );
}

#[test]
fn unknown_and_duplicate_columns_are_named() {
    let csv = good_csv()
        .replace("gamma_dot\n", "gamma_dot,foo\n")
        .replace(",20\n", ",20,1\n");
    let e = err(TOML, &csv);
    assert!(e.contains("line 1: unknown column `foo`"), "{e}");
    let csv = good_csv()
        .replace("gamma_dot\n", "gamma_dot,c\n")
        .replace(",20\n", ",20,1\n");
    let e = err(TOML, &csv);
    assert!(e.contains("column `c` appears twice"), "{e}");
}

#[test]
fn non_numbers_nan_and_infinity_are_rejected_with_line_and_column() {
    let e = err(TOML, &with_line(3, "0,0.015,abc,0.01,20"));
    assert!(
        e.contains("profiles.csv, line 3, column `c`: `abc` is not a finite number"),
        "{e}"
    );
    let e = err(TOML, &with_line(6, "10,0.015,NaN,0.01,20"));
    assert!(e.contains("line 6, column `c`: `NaN`"), "{e}");
    let e = err(TOML, &with_line(7, "10,0.025,0.5,0.01,inf"));
    assert!(e.contains("line 7, column `gamma_dot`: `inf`"), "{e}");
    let e = err(TOML, &with_line(4, "0,0.025,0.5,0.01"));
    assert!(e.contains("profiles.csv, line 4"), "{e}");
}

#[test]
fn non_positive_error_bar_is_rejected() {
    let e = err(TOML, &with_line(5, "10,0.005,0.5,0,20"));
    assert!(
        e.contains("line 5, column `c_err`: 0 is out of range (allowed: > 0)"),
        "{e}"
    );
    let e = err(TOML, &with_line(5, "10,0.005,0.5,-0.01,20"));
    assert!(e.contains("column `c_err`"), "{e}");
}

#[test]
fn height_outside_the_layer_is_rejected() {
    let e = err(TOML, &with_line(4, "0,0.031,0.5,0.01,20"));
    assert!(
        e.contains(
            "line 4, column `y`: 0.031 is out of range (allowed: 0 <= y <= height = 0.03 m)"
        ),
        "{e}"
    );
    let e = err(TOML, &with_line(4, "0,-0.001,0.5,0.01,20"));
    assert!(e.contains("column `y`"), "{e}");
}

#[test]
fn bins_that_do_not_tile_the_depth_are_rejected() {
    // Unequal bins in the initial profile.
    let e = err(TOML, &with_line(3, "0,0.012,0.5,0.01,20"));
    assert!(
        e.contains("line 3, column `y`") && e.contains("do not tile [0, 0.03] m"),
        "{e}"
    );
    // A later profile with a shifted bin.
    let e = err(TOML, &with_line(6, "10,0.016,0.5,0.01,20"));
    assert!(
        e.contains("line 6, column `y`") && e.contains("same bins"),
        "{e}"
    );
    // A later profile with a bin missing.
    let csv: String = good_csv()
        .lines()
        .enumerate()
        .filter(|(i, _)| *i != 8)
        .map(|(_, l)| l.to_string() + "\n")
        .collect();
    let e = err(TOML, &csv);
    assert!(e.contains("has 2 bins") && e.contains("t = 20 s"), "{e}");
    // A duplicated row.
    let mut csv = good_csv();
    csv.push_str("20,0.025,0.5,0.01,20\n");
    let e = err(TOML, &csv);
    assert!(
        e.contains("column `y`") && e.contains("t = 20 s has 4 bins"),
        "{e}"
    );
}

#[test]
fn a_missing_initial_or_later_profile_is_rejected() {
    // Initial profile incomplete (only two bins at the earliest time): not a tiling.
    let csv: String = good_csv()
        .lines()
        .enumerate()
        .filter(|(i, _)| *i != 2)
        .map(|(_, l)| l.to_string() + "\n")
        .collect();
    let e = err(TOML, &csv);
    assert!(e.contains("initial profile (t = 0 s)"), "{e}");
    // Only one profile: nothing to fit.
    let csv: String = good_csv()
        .lines()
        .take(4)
        .map(|l| l.to_string() + "\n")
        .collect();
    let e = err(TOML, &csv);
    assert!(e.contains("only one profile (t = 0 s)"), "{e}");
    // No rows at all.
    let e = err(TOML, "t,y,c,c_err,gamma_dot\n");
    assert!(e.contains("no data rows"), "{e}");
}

#[test]
fn toml_with_unknown_missing_or_out_of_range_keys_is_rejected() {
    let e = err(
        &TOML.replace("c_mean = 0.5", "c_mean = 0.5\nc_max = 1"),
        &good_csv(),
    );
    assert!(
        e.contains("dataset.toml") && e.contains("unknown field `c_max`"),
        "{e}"
    );
    let e = err(&TOML.replace("height = 0.03", ""), &good_csv());
    assert!(
        e.contains("dataset.toml") && e.contains("missing field `height`"),
        "{e}"
    );
    let e = err(&TOML.replace("c_mean = 0.5", "c_mean = 1.5"), &good_csv());
    assert!(
        e.contains("key `mixture.c_mean` = 1.5 is out of range"),
        "{e}"
    );
    let e = err(
        &TOML.replace("d_large = 0.004", "d_large = 0.001"),
        &good_csv(),
    );
    assert!(e.contains("key `mixture.d_large`"), "{e}");
    let e = err(
        &TOML.replace("profiles = \"profiles.csv\"", "profiles = \"none.csv\""),
        &good_csv(),
    );
    assert!(e.contains("none.csv"), "{e}");
}

#[test]
fn a_provenance_table_is_allowed_and_kept() {
    let toml = format!("{TOML}\n[provenance]\ncode = \"segflow-dem\"\nseed = 7\n");
    let d = load(&toml, &good_csv()).unwrap();
    let prov = d.provenance.as_ref().unwrap();
    assert_eq!(prov["code"].as_str(), Some("segflow-dem"));
    assert_eq!(prov["seed"].as_integer(), Some(7));
}

#[test]
fn optional_columns_are_range_checked_and_round_trip() {
    let csv = good_csv()
        .replace("gamma_dot\n", "gamma_dot,T,vx,phi\n")
        .replace(",20\n", ",20,0.001,0.5,0.58\n");
    let d = load(TOML, &csv).unwrap();
    assert!(d.has_temperature());
    assert_eq!(d.rows[0].vx, Some(0.5));
    let bad = csv.replacen(",0.001,0.5,0.58", ",-1,0.5,0.58", 1);
    let e = err(TOML, &bad);
    assert!(e.contains("line 2, column `T`: -1 is out of range"), "{e}");
    let bad = csv.replacen(",0.001,0.5,0.58", ",0.001,0.5,1.2", 1);
    let e = err(TOML, &bad);
    assert!(e.contains("line 2, column `phi`"), "{e}");

    let dir = tempfile::tempdir().unwrap();
    let mut d2 = d.clone();
    d2.rows[3].c = 0.123_456_789_012_345_6;
    d2.write(dir.path()).unwrap();
    let back = Dataset::load(dir.path()).unwrap();
    assert_eq!(back, d2);
    // Only the two files, no temporaries left behind.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
}

#[test]
fn an_in_memory_dataset_is_checked_before_writing() {
    let d = load(TOML, &good_csv()).unwrap();
    let mut bad = d.clone();
    bad.rows[4].temperature = Some(1e-3);
    let dir = tempfile::tempdir().unwrap();
    let e = bad.write(dir.path()).unwrap_err().to_string();
    assert!(e.contains("dataset `t`") && e.contains("column `T`"), "{e}");
    let mut bad = d;
    bad.rows[0].c_err = -1.0;
    let e = bad.profiles().unwrap_err().to_string();
    assert!(e.contains("line 2, column `c_err`"), "{e}");
}
