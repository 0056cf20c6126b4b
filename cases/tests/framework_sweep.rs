//! `segflow run --set` and `segflow sweep` end to end on a tiny peg case: one run folder per
//! point with the edited case file, `sweep.json`, resume that keeps finished points, a bad
//! value reported before anything runs, and a refused non-empty folder.

use std::path::Path;
use std::process::Command;

fn tiny_pegs(dir: &Path) -> std::path::PathBuf {
    let text = cases::systems::pegs::PEGS_TOML
        .replace("length = 0.208", "length = 0.03")
        .replace("\ntrials = 200", "\ntrials = 3")
        .replace("walk_trials = 20000", "walk_trials = 500");
    let p = dir.join("pegs.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn segflow(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_segflow"))
        .args(args)
        .output()
        .unwrap()
}

fn text(o: &std::process::Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

#[test]
fn set_changes_the_case_the_run_records() {
    let dir = tempfile::tempdir().unwrap();
    let case = tiny_pegs(dir.path());
    let out = dir.path().join("run");
    let o = segflow(&[
        "run",
        case.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--set",
        "device.angle=20",
        "--set",
        "run.trials=2",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let written = std::fs::read_to_string(out.join("case.toml")).unwrap();
    assert!(written.contains("angle = 20 "), "{written}");
    assert!(
        written.contains("# degrees from the horizontal"),
        "comments kept"
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["trials"].as_array().unwrap().len(), 2);
    // an out-of-range value is the system's error, naming the field
    let o = segflow(&[
        "run",
        case.to_str().unwrap(),
        "--out",
        dir.path().join("bad").to_str().unwrap(),
        "--set",
        "device.angle=95",
    ]);
    assert!(!o.status.success());
    assert!(text(&o).contains("device.angle"), "{}", text(&o));
    let o = segflow(&["run", case.to_str().unwrap(), "--set", "device.angle"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("KEY=VALUE"), "{}", text(&o));
}

#[test]
fn sweep_runs_every_point_resumes_and_refuses_bad_values_first() {
    let dir = tempfile::tempdir().unwrap();
    let case = tiny_pegs(dir.path());
    let out = dir.path().join("sweep");
    let run = |extra: &[&str]| {
        let mut a = vec![
            "sweep",
            case.to_str().unwrap(),
            "--vary",
            "device.angle=12,18",
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ];
        a.extend_from_slice(extra);
        segflow(&a)
    };
    let o = run(&[]);
    assert!(o.status.success(), "{}", text(&o));
    let sweep: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("sweep.json")).unwrap()).unwrap();
    assert_eq!(sweep["system"], "pegs");
    assert_eq!(sweep["key"], "device.angle");
    let points = sweep["points"].as_array().unwrap();
    assert_eq!(points.len(), 2);
    for (p, (label, v)) in points.iter().zip([("12", 12.0), ("18", 18.0)]) {
        assert_eq!(p["label"], label);
        assert_eq!(p["value"].as_f64(), Some(v));
        let folder = out.join(format!("device.angle={label}"));
        let written = std::fs::read_to_string(folder.join("case.toml")).unwrap();
        assert!(written.contains(&format!("angle = {label} ")), "{written}");
        assert_eq!(p["summary"]["trials"].as_array().unwrap().len(), 3);
    }
    // the two angles give different trials (the field really changed)
    assert_ne!(
        points[0]["summary"]["trials"],
        points[1]["summary"]["trials"]
    );
    assert!(
        std::fs::read_to_string(out.join("sweep.txt"))
            .unwrap()
            .contains("2 points")
    );

    // a fresh sweep into the same folder is refused; --resume keeps the points
    let o = run(&[]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("--force"), "{}", text(&o));
    let o = run(&["--resume"]);
    assert!(o.status.success(), "{}", text(&o));
    let again: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("sweep.json")).unwrap()).unwrap();
    for (a, b) in points.iter().zip(again["points"].as_array().unwrap()) {
        assert_eq!(a["summary"]["trials"], b["summary"]["trials"]);
    }

    // a bad value anywhere in the list is reported before any point runs
    let fresh = dir.path().join("never");
    let o = segflow(&[
        "sweep",
        case.to_str().unwrap(),
        "--vary",
        "device.angle=12,95",
        "--out",
        fresh.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let t = text(&o);
    assert!(t.contains("device.angle") && t.contains("95"), "{t}");
    assert!(!fresh.exists(), "nothing was written");
    let o = segflow(&[
        "sweep",
        case.to_str().unwrap(),
        "--vary",
        "device.angle=1,1",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("twice"), "{}", text(&o));
}
