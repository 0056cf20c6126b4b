//! The continuum subcommands end to end: `segflow predict`, `segflow solve`,
//! `segflow bench continuum`.

use std::process::Command;

fn segflow() -> Command {
    Command::new(env!("CARGO_BIN_EXE_segflow"))
}

fn json(out: &std::process::Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn predict_reproduces_tables_7_and_8() {
    let base = [
        "predict",
        "--beta",
        "2.0",
        "--alpha",
        "2.1",
        "--c",
        "0.7467",
        "--size-ratio",
        "0.4286",
    ];
    let out = segflow()
        .args(base)
        .args(["--shear-rate", "9.61", "--json"])
        .output()
        .unwrap();
    let v = json(&out);
    let ts = v["t_S"].as_f64().unwrap();
    assert!((ts - 7.19).abs() < 0.005, "{ts}");
    assert!((v["f_crit"].as_f64().unwrap() * ts - 1.0).abs() < 1e-12);
    assert!(v.get("L_crit").is_none());
    let out = segflow()
        .args(base)
        .args(["--shear-rate", "22", "--u-avg", "1.275", "--json"])
        .output()
        .unwrap();
    let l = json(&out)["L_crit"].as_f64().unwrap();
    assert!((l - 4.0).abs() < 0.05, "{l}");
    // Table output names the quantities.
    let out = segflow()
        .args(base)
        .args(["--shear-rate", "22", "--height", "0.1"])
        .output()
        .unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("t_S") && text.contains("L_crit"), "{text}");
}

#[test]
fn predict_rejects_out_of_range_input_with_usage_error() {
    let out = segflow()
        .args([
            "predict",
            "--beta",
            "2",
            "--c",
            "1.5",
            "--size-ratio",
            "0.5",
            "--shear-rate",
            "10",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("c = 1.5") && err.contains("[0, 1]"), "{err}");
}

const MODEL: &str = r#"version = 1
[mixture]
d_small = 0.002
d_large = 0.004
[flow]
height = 0.03
bins = 20
shear_rate = 20.0
[initial]
c_mean = 0.6
[model]
effects = ["saturation"]
params = { beta = 3.0 }
[output]
t_end = 240.0
n_times = 13
[chute]
u_base = 0.1
shear_rate = 20.0
length = 20.0
n_x = 11
"#;

#[test]
fn solve_writes_profiles_and_the_chute_field() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("m.toml");
    std::fs::write(&model, MODEL).unwrap();
    let out = segflow()
        .args(["solve", model.to_str().unwrap(), "--json"])
        .output()
        .unwrap();
    let v = json(&out);
    assert_eq!(v["left_unit_interval"], false);
    assert!(v["L_crit_model"].as_f64().unwrap() > 0.0);
    let csv = std::fs::read_to_string(dir.path().join("m.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows[0], "t_s,y_m,c");
    assert_eq!(rows.len(), 1 + 13 * 20);
    // Mass is conserved at every output time.
    for k in 0..13 {
        let mean: f64 = rows[1 + 20 * k..1 + 20 * (k + 1)]
            .iter()
            .map(|r| r.split(',').nth(2).unwrap().parse::<f64>().unwrap())
            .sum::<f64>()
            / 20.0;
        assert!((mean - 0.6).abs() < 1e-9, "t index {k}: {mean}");
    }
    let chute = std::fs::read_to_string(dir.path().join("m.chute.csv")).unwrap();
    assert!(chute.starts_with("x_m,y_m,c\n"));
    assert_eq!(chute.lines().count(), 1 + 11 * 20);
    // Explicit --out.
    let other = dir.path().join("other.csv");
    let out = segflow()
        .args([
            "solve",
            model.to_str().unwrap(),
            "--out",
            other.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    assert!(
        std::fs::read_to_string(&other)
            .unwrap()
            .starts_with("t_s,y_m,c\n")
    );
}

#[test]
fn solve_errors_name_file_line_field_and_range() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("bad.toml");
    std::fs::write(&model, MODEL.replace("height = 0.03", "height = -0.03")).unwrap();
    let out = segflow()
        .args(["solve", model.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad.toml, line 6") && err.contains("[flow] height") && err.contains("> 0"),
        "{err}"
    );
    std::fs::write(
        &model,
        MODEL.replace("d_large = 0.004", "d_large = 0.004\ncolour = 1"),
    )
    .unwrap();
    let out = segflow()
        .args(["solve", model.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("colour"));
    std::fs::write(&model, MODEL.replace("\"saturation\"", "\"saturaton\"")).unwrap();
    let out = segflow()
        .args(["solve", model.to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("saturaton") && err.contains("local_shear_diffusion"),
        "{err}"
    );
    std::fs::write(
        &model,
        MODEL.replace("beta = 3.0", "beta = 3.0, alpha = 1.0"),
    )
    .unwrap();
    let out = segflow()
        .args(["solve", model.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&out.stderr).contains("alpha"));
}

#[test]
fn predict_asks_the_model_of_a_model_file() {
    let dir = tempfile::tempdir().unwrap();
    let run = |name: &str, text: &str| {
        let path = dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        json(
            &segflow()
                .args(["predict", "--model", path.to_str().unwrap(), "--json"])
                .output()
                .unwrap(),
        )
    };
    // The base model: its own t_S is eq. 4.8 (k_D = 0.01, c = 0.6, dbar = 0.5, gbar = 20).
    let linear = run(
        "lin.toml",
        &MODEL.replace("[\"saturation\"]", "[\"linear\"]"),
    );
    let t = linear["t_S"].as_f64().unwrap();
    let want = 100.0 / (3.0 * 0.5 * 20.0);
    assert!((t - want).abs() < 1e-9 * want, "{t} vs {want}");
    let cf = linear["closed_form"]["t_S"].as_f64().unwrap();
    assert!((cf - t).abs() < 1e-9 * t, "{cf} vs {t}");
    // U_avg from the [chute] velocity: u_base + shear * y, its mean over the bin centres.
    assert_eq!(linear["l_crit_from"], "velocity");
    let u = 0.1 + 20.0 * 0.015;
    assert!((linear["L_crit"].as_f64().unwrap() - u * t).abs() < 1e-9 * u * t);
    // Saturation slows the mixture's sinking by 1 - c: its own t_S, no closed form.
    let sat = run("sat.toml", MODEL);
    assert!(sat["closed_form"].is_null(), "{sat}");
    let ts = sat["t_S"].as_f64().unwrap();
    assert!(
        (ts - want / 0.4).abs() < 1e-9 * ts,
        "{ts} vs {}",
        want / 0.4
    );
    // The table names both columns; --model excludes the closed-form inputs.
    let path = dir.path().join("sat.toml");
    let out = segflow()
        .args(["predict", "--model", path.to_str().unwrap()])
        .output()
        .unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("does not apply") && text.contains("t_S"),
        "{text}"
    );
    let out = segflow()
        .args(["predict", "--model", path.to_str().unwrap(), "--beta", "2"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn bench_continuum_reports_every_case() {
    let out = segflow()
        .args(["bench", "continuum", "--repeat", "2", "--json"])
        .output()
        .unwrap();
    let v = json(&out);
    let cases = v.as_array().unwrap();
    assert_eq!(cases.len(), 7);
    assert!(cases.iter().all(|c| c["min_s"].as_f64().unwrap() > 0.0));
    // the benchmarks share the name `--repeat`; the old `--repeats` still reads
    let old = segflow()
        .args(["bench", "continuum", "--repeats", "1", "--json"])
        .output()
        .unwrap();
    assert_eq!(json(&old).as_array().unwrap().len(), 7);
}
