//! The command-line contract of `segflow fit` and `segflow diagnose` (scripts depend on it):
//! JSON keys, exit codes, error messages that name the file, pictures.

use std::path::{Path, PathBuf};
use std::process::Command;

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../tests/data")
        .join(name)
}

fn segflow(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_segflow"))
        .args(args)
        .output()
        .expect("segflow runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn json(args: &[&str]) -> serde_json::Value {
    let (rc, out, err) = segflow(args);
    assert_eq!(rc, 0, "{args:?}: {err}");
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("{args:?}: not JSON ({e}): {out}"))
}

fn assert_fit_keys(v: &serde_json::Value) {
    for k in [
        "effects",
        "params",
        "chi2",
        "chi2_red",
        "rmse",
        "aic",
        "bic",
        "predictions",
    ] {
        assert!(v.get(k).is_some(), "missing key {k} in {v}");
    }
    for (name, p) in v["params"].as_object().unwrap() {
        for k in ["value", "std_err", "ci95"] {
            assert!(p.get(k).is_some(), "param {name} lacks {k}");
        }
    }
    for k in ["t_S", "f_crit", "L_crit"] {
        assert!(v["predictions"].get(k).is_some(), "missing prediction {k}");
    }
}

#[test]
fn fit_json_has_the_contract_keys_and_accepts_the_toml_path() {
    let ds = data("shared-asymmetric");
    let toml = ds.join("dataset.toml");
    let v = json(&[
        "fit",
        toml.to_str().unwrap(),
        "--effects",
        "linear,asymmetric",
        "--json",
    ]);
    assert_fit_keys(&v);
    assert_eq!(v["effects"], serde_json::json!(["asymmetric"]));
    let alpha = &v["params"]["alpha"];
    let [lo, hi] = [
        alpha["ci95"][0].as_f64().unwrap(),
        alpha["ci95"][1].as_f64().unwrap(),
    ];
    assert!(lo <= 3.0 && 3.0 <= hi, "alpha interval [{lo}, {hi}]");
    assert!(v["chi2_red"].as_f64().unwrap() < 1.3);
}

#[test]
fn fit_table_is_readable() {
    let (rc, out, err) = segflow(&["fit", data("shared-control").to_str().unwrap()]);
    assert_eq!(rc, 0, "{err}");
    assert!(
        out.contains("beta") && out.contains("chi2_red") && out.contains("t_S"),
        "{out}"
    );
}

#[test]
fn diagnose_json_has_the_contract_keys() {
    let v = json(&[
        "diagnose",
        data("shared-asymmetric").to_str().unwrap(),
        "--json",
    ]);
    for k in [
        "base",
        "candidates",
        "indistinguishable",
        "regions",
        "verdict",
        "suggested",
    ] {
        assert!(v.get(k).is_some(), "missing key {k}");
    }
    assert_fit_keys(&v["base"]);
    assert_eq!(v["verdict"], "add");
    assert_eq!(v["suggested"], "asymmetric");
    let c0 = &v["candidates"][0];
    for k in ["effect", "delta_aic", "p_value", "chi2_red", "params"] {
        assert!(c0.get(k).is_some(), "candidate lacks {k}");
    }
    assert_eq!(c0["effect"], "asymmetric");
    // A candidate that adds no parameter has a null p-value.
    let sat = v["candidates"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["effect"] == "saturation")
        .unwrap();
    assert!(sat["p_value"].is_null());
    assert!(!v["regions"].as_array().unwrap().is_empty());
}

#[test]
fn diagnose_auto_json_and_pictures() {
    let dir = tempfile::tempdir().unwrap();
    let plots = dir.path().join("plots");
    let v = json(&[
        "diagnose",
        data("shared-saturation").to_str().unwrap(),
        "--auto",
        "--json",
        "--plots",
        plots.to_str().unwrap(),
    ]);
    let steps = v["steps"].as_array().unwrap();
    assert!(steps.len() >= 2, "{steps:?}");
    for s in steps {
        for k in ["effects", "chi2_red", "rmse"] {
            assert!(s.get(k).is_some());
        }
    }
    assert_fit_keys(&v["final"]);
    assert_eq!(v["verdict"], "adequate");
    assert!(v["suggested"].is_null());
    for f in ["profiles.svg", "residuals.svg", "history.svg"] {
        let text = std::fs::read_to_string(plots.join(f)).unwrap();
        assert!(
            text.starts_with("<?xml") && text.trim_end().ends_with("</svg>"),
            "{f}"
        );
    }
}

#[test]
fn errors_name_the_file_and_usage_errors_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(
        data("shared-control").join("dataset.toml"),
        dir.path().join("dataset.toml"),
    )
    .unwrap();
    let csv = std::fs::read_to_string(data("shared-control").join("profiles.csv")).unwrap();
    std::fs::write(
        dir.path().join("profiles.csv"),
        csv.replacen("0.015,20", "-0.015,20", 1),
    )
    .unwrap();
    let (rc, _, err) = segflow(&["fit", dir.path().to_str().unwrap()]);
    assert_eq!(rc, 1);
    assert!(
        err.contains("profiles.csv, line 2, column `c_err`"),
        "{err}"
    );
    let (rc, _, err) = segflow(&[
        "diagnose",
        data("shared-control").to_str().unwrap(),
        "--effects",
        "nonsense",
    ]);
    assert_eq!(rc, 2);
    assert!(err.contains("unknown effect `nonsense`"), "{err}");
}
