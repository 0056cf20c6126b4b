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

/// The rows of a model CSV as (header, numeric columns, model name).
fn model_rows(path: &Path) -> (String, Vec<Vec<f64>>, Vec<String>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
    let mut lines = text.lines();
    let header = lines.next().unwrap().to_string();
    let (mut num, mut names) = (Vec::new(), Vec::new());
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        num.push(f[..7].iter().map(|x| x.parse::<f64>().unwrap()).collect());
        names.push(f[7].to_string());
    }
    (header, num, names)
}

#[test]
fn out_folders_hold_the_json_the_model_csvs_and_the_pictures() {
    let dir = tempfile::tempdir().unwrap();
    let ds = data("shared-saturation");
    // segflow fit --out: fit.json (the --json document), model_fit.csv, two pictures.
    let fit_dir = dir.path().join("fit");
    let v = json(&[
        "fit",
        ds.to_str().unwrap(),
        "--effects",
        "saturation",
        "--json",
        "--quiet",
        "--out",
        fit_dir.to_str().unwrap(),
    ]);
    let saved: serde_json::Value =
        serde_json::from_slice(&std::fs::read(fit_dir.join("fit.json")).unwrap()).unwrap();
    assert_eq!(saved, v);
    // Parameters in the one shape: by name, each with name, value, std_err, ci95, unit.
    let beta = &v["params"]["beta"];
    assert_eq!(beta["name"], "beta");
    assert_eq!(beta["unit"], "1");
    assert!(beta["value"].is_f64() && beta["std_err"].is_f64() && beta["ci95"].is_array());
    let (header, rows, names) = model_rows(&fit_dir.join("model_fit.csv"));
    assert_eq!(
        header,
        "t_s,y_m,c,c_err,c_model,residual,residual_over_c_err,model"
    );
    assert_eq!(rows.len() as u64, v["n_points"].as_u64().unwrap());
    assert!(names.iter().all(|n| n == "saturation"));
    let chi2: f64 = rows.iter().map(|r| r[6] * r[6]).sum();
    let want = v["chi2"].as_f64().unwrap();
    assert!((chi2 - want).abs() < 1e-6 * want, "{chi2} vs {want}");
    for f in ["plots/profiles.svg", "plots/residuals.svg"] {
        assert!(fit_dir.join(f).is_file(), "missing {f}");
    }

    // segflow diagnose --auto --out: the start and the final model, both named.
    let diag_dir = dir.path().join("diag");
    let v = json(&[
        "diagnose",
        ds.to_str().unwrap(),
        "--auto",
        "--json",
        "--quiet",
        "--out",
        diag_dir.to_str().unwrap(),
    ]);
    let saved: serde_json::Value =
        serde_json::from_slice(&std::fs::read(diag_dir.join("diagnosis.json")).unwrap()).unwrap();
    assert_eq!(saved, v);
    let (_, start, start_names) = model_rows(&diag_dir.join("model_start.csv"));
    let (_, fin, fin_names) = model_rows(&diag_dir.join("model_final.csv"));
    assert!(start_names.iter().all(|n| n == "linear"));
    let final_name = v["final"]["effects"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e.as_str().unwrap())
        .collect::<Vec<_>>()
        .join("+");
    assert!(fin_names.iter().all(|n| *n == final_name));
    // Same data, different models: the final one fits better.
    let ss = |r: &[Vec<f64>]| r.iter().map(|x| x[6] * x[6]).sum::<f64>();
    assert!(ss(&fin) < ss(&start) / 10.0);
    for f in [
        "plots/profiles.svg",
        "plots/residuals.svg",
        "plots/residuals_start.svg",
        "plots/history.svg",
    ] {
        assert!(diag_dir.join(f).is_file(), "missing {f}");
    }
    let profiles = std::fs::read_to_string(diag_dir.join("plots/profiles.svg")).unwrap();
    assert!(
        profiles.contains(">start model `linear`</text>")
            && profiles.contains(&format!(
                ">final model `{}`</text>",
                final_name.replace('+', " + ")
            )),
        "legend names both models"
    );
    // The folder is one `segflow report` reads.
    let (rc, _, err) = segflow(&["report", diag_dir.to_str().unwrap()]);
    assert_eq!(rc, 0, "{err}");
    assert!(diag_dir.join("report.html").is_file());
}

#[test]
fn diagnose_replicas_out_writes_the_document_and_every_realisations_models() {
    let d = tempfile::tempdir().unwrap();
    let a = data("shared-control");
    let b = d.path().join("second");
    std::fs::create_dir_all(&b).unwrap();
    for f in ["dataset.toml", "profiles.csv"] {
        std::fs::copy(a.join(f), b.join(f)).unwrap();
    }
    let out = d.path().join("out");
    let v = json(&[
        "diagnose",
        a.to_str().unwrap(),
        "--replica",
        b.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--json",
    ]);
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("diagnosis.json")).unwrap())
            .unwrap();
    assert_eq!(written, v, "diagnosis.json is the document --json prints");
    // identical data: nothing disputed, so the joint round has nothing to join or flag
    for key in ["joined", "flagged", "resolved", "not_joined", "restarted"] {
        assert_eq!(v[key], serde_json::json!([]), "{key}: {}", v[key]);
    }
    let rows = |p: &Path| std::fs::read_to_string(p).unwrap();
    for k in 0..2 {
        for m in ["model_start.csv", "model_final.csv", "model_consensus.csv"] {
            let text = rows(&out.join(format!("replica_{k}")).join(m));
            let mut lines = text.lines();
            assert_eq!(
                lines.next(),
                Some("t_s,y_m,c,c_err,c_model,residual,residual_over_c_err,model"),
                "replica_{k}/{m}"
            );
            assert!(lines.count() > 10, "replica_{k}/{m}: {text:.300}");
        }
    }
    // the two realisations are the same data, so their consensus files are equal
    assert_eq!(
        rows(&out.join("replica_0/model_consensus.csv")),
        rows(&out.join("replica_1/model_consensus.csv"))
    );
}
