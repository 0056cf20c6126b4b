//! `segflow run` on a tiny case through the binary: exit codes, the JSON summary and the
//! files of the output folder. (`segflow demo` itself runs the same code on a larger case
//! and is too slow for the suite; it is run by hand for docs/performance.md.)

use std::path::Path;
use std::process::Command;

const TINY: &str = r#"
version = 1
case = "periodic_chute"
name = "tiny"
seed = 3

[materials.soft]
youngs_modulus = 1.0e6
poisson_ratio = 0.3
density = 2500.0

[contact]
model = "hertz_restitution"

[mixture]
depth = 0.014

[[mixture.species]]
name = "small"
diameter = 0.002
volume_fraction = 0.5
material = "soft"

[[mixture.species]]
name = "large"
diameter = 0.004
volume_fraction = 0.5
material = "soft"

[box]
length = 0.02
width = 0.012

[base]
diameter = 0.002
coverage = 0.5
material = "soft"

[flow]
angle = 25.0

[initial]
settle_time = 0.2

[run]
duration = 1.2

[output]
sample_interval = 0.02
profile_interval = 0.3
bins = 6
vtk_interval = 0.6
checkpoint_interval = 0.6
"#;

fn segflow(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_segflow"))
        .args(args)
        .output()
        .expect("runs the binary")
}

#[test]
fn run_writes_the_whole_output_folder_and_a_json_summary() {
    let dir = tempfile::tempdir().unwrap();
    let case = dir.path().join("tiny.toml");
    std::fs::write(&case, TINY).unwrap();
    let out = dir.path().join("out");
    let o = segflow(&[
        "run",
        case.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert!(
        o.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("one JSON document");
    assert_eq!(v["run"]["case"], "tiny");
    assert_eq!(v["run"]["complete"], true);
    let a = &v["analysis"];
    assert!(
        a["seed_params"]["beta"]["name"] == "beta" && a["seed_params"]["beta"]["value"].is_f64()
    );
    assert!(a["gbar"].as_f64().unwrap() > 0.0);
    assert!(a["dem_onset"]["is"].is_object(), "{a}");
    for f in [
        "case.toml",
        "dataset/dataset.toml",
        "dataset/profiles.csv",
        "indices.csv",
        "shear.csv",
        "fit.json",
        "diagnosis.json",
        "summary.json",
        "summary.txt",
        "checkpoint.bin",
        "vtk/particles.pvd",
        "vtk/particles_000000.vtp",
        "plots/is.svg",
        "plots/profiles.svg",
        "plots/residuals.svg",
        "plots/history.svg",
        "model_source.csv",
        "model_final.csv",
    ] {
        assert!(out.join(f).is_file(), "missing {f}");
    }
    // Data out: both models against the DEM profiles, units in the column names; the
    // source's model is the one fit.json holds.
    let fit_json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("fit.json")).unwrap()).unwrap();
    let src = std::fs::read_to_string(out.join("model_source.csv")).unwrap();
    let mut lines = src.lines();
    assert_eq!(
        lines.next().unwrap(),
        fitting::export::MODEL_CSV_HEADER,
        "model_source.csv"
    );
    let z2: f64 = lines
        .map(|l| l.split(',').nth(6).unwrap().parse::<f64>().unwrap().powi(2))
        .sum();
    let chi2 = fit_json["chi2"].as_f64().unwrap();
    assert!((z2 - chi2).abs() < 1e-6 * chi2, "{z2} vs {chi2}");
    assert!(a["seed_params"]["beta"]["unit"] == "1", "{a}");
    let pictures = std::fs::read_to_string(out.join("plots/profiles.svg")).unwrap();
    assert!(pictures.contains("source's model `"), "profiles.svg");
    // the dataset written is a valid `fitting` dataset of 1 + 4 times x 6 bins
    let ds = fitting::Dataset::load(&out.join("dataset")).unwrap();
    let pr = ds.profiles().unwrap();
    assert_eq!((pr.times.len(), pr.n_bins()), (5, 6));
    // resuming a finished run redoes only the analysis and gives the same dataset
    let o2 = segflow(&[
        "run",
        case.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--resume",
        "--quiet",
    ]);
    assert!(
        o2.status.success(),
        "{}",
        String::from_utf8_lossy(&o2.stderr)
    );
    let text = String::from_utf8_lossy(&o2.stdout);
    assert!(
        text.contains("segregation time") && text.contains("onset of IS, DEM"),
        "{text}"
    );
    assert_eq!(
        fitting::Dataset::load(&out.join("dataset")).unwrap().rows,
        ds.rows
    );
    // the report of the run folder (what `segflow demo` writes at its end) shows its summary,
    // its run facts, the diagnosis's history and every picture of plots/
    let o3 = segflow(&["report", out.to_str().unwrap()]);
    assert!(
        o3.status.success(),
        "{}",
        String::from_utf8_lossy(&o3.stderr)
    );
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    let summary = std::fs::read_to_string(out.join("summary.txt")).unwrap();
    let first = summary
        .lines()
        .next()
        .unwrap()
        .replace('<', "&lt;")
        .replace('>', "&gt;");
    assert!(html.contains(&first), "summary.txt in the page");
    assert!(html.contains("run facts (summary.json)") && html.contains("<code>beta</code>"));
    for svg in std::fs::read_dir(out.join("plots")).unwrap() {
        let name = svg.unwrap().file_name().to_string_lossy().into_owned();
        assert!(
            html.contains(&format!("<figcaption>plots/{name}</figcaption>")),
            "{name}"
        );
    }
    assert!(
        !html.contains("no error history"),
        "the run's diagnosis has steps"
    );
}

#[test]
fn bad_input_gives_clear_errors_and_exit_codes() {
    let dir = tempfile::tempdir().unwrap();
    // missing file: usage error
    let o = segflow(&["run", "no-such-case.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no-such-case.toml"));
    // invalid value: failure naming file, line and field
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, TINY.replace("angle = 25.0", "angle = 95.0")).unwrap();
    let o = segflow(&["run", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let e = String::from_utf8_lossy(&o.stderr);
    let line = TINY
        .lines()
        .position(|l| l.contains("angle = 25.0"))
        .unwrap()
        + 1;
    assert!(
        e.contains(&format!("bad.toml:{line}")) && e.contains("flow.angle") && e.contains("60"),
        "{e}"
    );
    // --resume without a checkpoint: usage error
    let case = dir.path().join("tiny.toml");
    std::fs::write(&case, TINY).unwrap();
    let out = dir.path().join("empty");
    let o = segflow(&[
        "run",
        case.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--resume",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no checkpoint"));
    assert!(!Path::new(&out).join("summary.json").exists());
}
