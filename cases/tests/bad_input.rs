//! Bad input on the command line never crashes, never misleads, never destroys: each test is
//! one input that once aborted the process, was silently accepted with a wrong result, wrote
//! over its own input, or gave a message a user could not act on.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn segflow() -> Command {
    Command::new(env!("CARGO_BIN_EXE_segflow"))
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn sample() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/liggghts_dump")
}

const MODEL: &str = r#"version = 1
[mixture]
d_small = 0.002
d_large = 0.004
[flow]
height = 0.03
bins = 10
shear_rate = 20.0
[initial]
c_mean = 0.5
[model]
effects = []
params = { beta = 3.0 }
[output]
times = [0, 60]
"#;

#[test]
fn solve_never_writes_over_its_model_file() {
    let d = tempfile::tempdir().unwrap();
    // The default output is the model file with extension .csv: here the model itself.
    let model = d.path().join("model.csv");
    std::fs::write(&model, MODEL).unwrap();
    let o = segflow().arg("solve").arg(&model).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("is the model file"), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&model).unwrap(), MODEL);
    // --out naming the model file (another spelling of the same path).
    let toml = d.path().join("m.toml");
    std::fs::write(&toml, MODEL).unwrap();
    let same = d.path().join(".").join("m.toml");
    let o = segflow()
        .arg("solve")
        .arg(&toml)
        .arg("--out")
        .arg(&same)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&toml).unwrap(), MODEL);
    // A distinct output still works.
    let o = segflow()
        .arg("solve")
        .arg(&toml)
        .arg("--out")
        .arg(d.path().join("c.csv"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
}

const PREDICT: [&str; 7] = [
    "predict",
    "--beta",
    "2.0",
    "--c",
    "0.5",
    "--size-ratio",
    "0.5",
];

#[test]
fn predict_reports_negative_values_as_out_of_range_and_refuses_overflow() {
    // A negative shear rate reaches the range check (as a negative --beta does), instead of
    // being taken for an unknown option.
    let o = segflow()
        .args(PREDICT)
        .args(["--shear-rate", "-20"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("gamma_dot = -20") && e.contains("allowed"),
        "{e}"
    );
    // The same for every numeric option: a negative angle is a range error of its own.
    let o = segflow()
        .args([
            "pegs",
            "walk",
            "--particle-diameter",
            "0.006",
            "--angle",
            "-5",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("angle") && !e.contains("unexpected argument"),
        "{e}"
    );
    // In range, but t_S = 100 / (Pe gamma_dot) overflows: refused, not `t_S = inf`, exit 0.
    let o = segflow()
        .args(PREDICT)
        .args(["--shear-rate", "1e-320"])
        .output()
        .unwrap();
    assert_ne!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    assert!(stderr(&o).contains("not representable"), "{}", stderr(&o));
    // Tiny but representable values are printed as numbers, not as 0.000000.
    let o = segflow()
        .args([
            "predict",
            "--beta",
            "1e300",
            "--c",
            "0.5",
            "--size-ratio",
            "0.5",
        ])
        .args(["--shear-rate", "20"])
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success() && out.contains("e-"), "{out}");
    assert!(!out.contains(" 0.000000 "), "{out}");
}

/// The first `n` atoms of a sample snapshot, with its header.
fn small_dump(n: usize, timestep: u64, box_x: f64) -> String {
    let text = std::fs::read_to_string(sample().join("flow_767308.dump")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let h = lines
        .iter()
        .position(|l| l.starts_with("ITEM: ATOMS"))
        .unwrap();
    let mut out: Vec<String> = lines[..=h].iter().map(|s| s.to_string()).collect();
    out[1] = timestep.to_string();
    out[3] = n.to_string();
    out[5] = format!("0 {box_x}");
    // Walls (type 3) come first in the sample; take some of each type.
    let atoms = &lines[h + 1..];
    for ty in ["3", "1", "2"] {
        out.extend(
            atoms
                .iter()
                .filter(|l| l.split_whitespace().nth(1) == Some(ty))
                .take(n / 3)
                .map(|s| s.to_string()),
        );
    }
    out.join("\n") + "\n"
}

fn coarse_grain(dir: &Path, files: &[&str], extra: &[&str]) -> Output {
    segflow()
        .arg("coarse-grain")
        .args(files.iter().map(|f| dir.join(f)))
        .args(["--timestep-size", "1e-5", "--bins", "2", "--out"])
        .arg(dir.join("out"))
        .args(extra)
        .output()
        .unwrap()
}

#[test]
fn dump_claiming_a_trillion_atoms_is_refused_not_an_abort() {
    let d = tempfile::tempdir().unwrap();
    let text = small_dump(30, 1, 0.06).replacen("\n30\n", "\n999999999999\n", 1);
    std::fs::write(d.path().join("huge.dump"), text).unwrap();
    let o = coarse_grain(d.path(), &["huge.dump"], &["--wall-types", "3"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("huge.dump:4: NUMBER OF ATOMS 999999999999"),
        "{e}"
    );
}

#[test]
fn compressed_dump_is_named_as_such() {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("a.dump.gz"), [0x1f, 0x8b, 8, 0, 1, 2, 3]).unwrap();
    let o = coarse_grain(d.path(), &["a.dump.gz"], &[]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(e.contains("gzip-compressed") && !e.contains("UTF-8"), "{e}");
}

#[test]
fn coarse_grain_refuses_a_frozen_type_left_out_of_wall_types() {
    // The sample's type 3 is the frozen base: without --wall-types it became the large
    // species (d_large 3.25 mm from 2 and 4 mm spheres).
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("out");
    let o = segflow()
        .arg("coarse-grain")
        .arg(sample().join("flow_767308.dump"))
        .args(["--timestep-size", "1.3e-5", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("type 3") && e.contains("--wall-types 3"), "{e}");
    assert!(!out.exists());
}

#[test]
fn coarse_grain_names_the_type_the_user_gave() {
    let d = tempfile::tempdir().unwrap();
    let o = segflow()
        .arg("coarse-grain")
        .arg(sample().join("flow_767308.dump"))
        .args(["--timestep-size", "1.3e-5", "--small-type", "9"])
        .args(["--wall-types", "3", "--out"])
        .arg(d.path().join("out"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("--small-type 9") && e.contains("types present: 1, 2, 3"),
        "{e}"
    );
    assert!(!e.contains("[8]"), "{e}");
}

#[test]
fn coarse_grain_refuses_snapshots_of_different_systems() {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("a.dump"), small_dump(30, 1, 0.06)).unwrap();
    std::fs::write(d.path().join("b.dump"), small_dump(27, 2, 0.06)).unwrap();
    std::fs::write(d.path().join("c.dump"), small_dump(30, 3, 0.08)).unwrap();
    let walls = ["--wall-types", "3"];
    let o = coarse_grain(d.path(), &["a.dump", "b.dump"], &walls);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("has 27 atoms"), "{}", stderr(&o));
    let o = coarse_grain(d.path(), &["a.dump", "c.dump"], &walls);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("different boxes"), "{}", stderr(&o));
}

#[test]
fn an_io_cause_is_printed_once_and_control_bytes_are_escaped() {
    let o = segflow()
        .args([
            "coarse-grain",
            "/nonexistent/d.1",
            "--timestep-size",
            "1e-5",
        ])
        .args(["--out", "/nonexistent/out"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert_eq!(e.matches("No such file or directory").count(), 1, "{e}");
    // A dump whose first line carries a terminal escape sequence: the message quotes the
    // line, escaped.
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("e.dump"), "\x1b[2J\x1b[31mhello\n").unwrap();
    let o = coarse_grain(d.path(), &["e.dump"], &[]);
    assert_eq!(o.status.code(), Some(1));
    assert!(!o.stderr.contains(&0x1b), "{:?}", stderr(&o));
    assert!(stderr(&o).contains("\\u{1b}[2J"), "{}", stderr(&o));
}

#[test]
fn a_walk_of_many_trials_runs_in_bounded_memory() {
    // 1.5 million trials held in memory took about 75 MB (10^8 took 5 GB and aborted under
    // a 2 GB limit); streamed they take a few MB. The data limit leaves room for the binary,
    // two threads and one chunk only.
    let exe = env!("CARGO_BIN_EXE_segflow");
    let o = Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ulimit -d 50000 && exec '{exe}' pegs walk --particle-diameter 0.006 \
             --trials 1500000 --json"
        ))
        .env("RAYON_NUM_THREADS", "2")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["trials"].as_u64(), Some(1_500_000));
    let e = stderr(&o);
    assert!(e.contains("streamed") && e.contains("in all"), "{e}");
}

#[test]
fn case_sample_interval_that_would_exhaust_memory_is_refused_at_parse() {
    // 1e-9 s asked for 4e8 samples per profile window: an abort after the settling phase.
    let text = cases::chute::DEMO_TOML.replace("sample_interval = 0.02", "sample_interval = 1e-9");
    let e = cases::chute::parse_case(&text, Path::new("c.toml")).unwrap_err();
    let m = e.to_string();
    assert!(
        m.contains("`output.sample_interval` = 0.000000001") && m.contains("samples per profile"),
        "{m}"
    );
    assert!(m.starts_with("c.toml:"), "{m}");
}

#[test]
fn case_errors_point_at_what_the_user_wrote() {
    // Two species of one diameter: the error was `c.toml:0: analysis.small ...`, a line that
    // does not exist and a key the file does not have.
    let text = cases::chute::DEMO_TOML.replace("diameter = 0.004", "diameter = 0.002");
    let m = cases::chute::parse_case(&text, Path::new("c.toml"))
        .unwrap_err()
        .to_string();
    assert!(!m.starts_with("c.toml:0:"), "{m}");
    assert!(m.contains("`mixture.species[1].diameter`"), "{m}");
    let line: usize = m.split(':').nth(1).unwrap().parse().unwrap();
    assert!(
        text.lines()
            .nth(line - 1)
            .unwrap()
            .contains("diameter = 0.002"),
        "{m}"
    );
    // An empty [materials] table.
    let demo = cases::chute::DEMO_TOML;
    let (a, b) = (
        demo.find("[materials.soft_glass]").unwrap(),
        demo.find("[contact]").unwrap(),
    );
    let text = format!("{}[materials]\n\n{}", &demo[..a], &demo[b..]);
    let m = cases::chute::parse_case(&text, Path::new("c.toml"))
        .unwrap_err()
        .to_string();
    assert!(!m.starts_with("c.toml:0:"), "{m}");
    assert!(
        m.contains("`materials`") && m.contains("at least one"),
        "{m}"
    );
}

/// A copy of the LIGGGHTS replica `a` with its profiles.csv rows filtered by `keep`.
fn replica_copy(to: &Path, keep: impl Fn(&str) -> bool) {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/liggghts-bidisperse/a");
    std::fs::create_dir_all(to).unwrap();
    std::fs::copy(src.join("dataset.toml"), to.join("dataset.toml")).unwrap();
    let csv = std::fs::read_to_string(src.join("profiles.csv")).unwrap();
    let mut lines = csv.lines();
    let mut out = format!("{}\n", lines.next().unwrap());
    for l in lines.filter(|l| keep(l)) {
        out.push_str(l);
        out.push('\n');
    }
    std::fs::write(to.join("profiles.csv"), out).unwrap();
}

#[test]
fn replicas_of_different_cases_are_refused_naming_the_file_and_the_column() {
    let d = tempfile::tempdir().unwrap();
    let a = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/liggghts-bidisperse/a");
    // fewer sampling times: the last time dropped
    let fewer = d.path().join("fewer");
    let csv = std::fs::read_to_string(a.join("profiles.csv")).unwrap();
    let last_t = csv
        .lines()
        .last()
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .to_string();
    replica_copy(&fewer, |l| l.split(',').next() != Some(last_t.as_str()));
    let o = segflow()
        .args(["diagnose", a.to_str().unwrap(), "--replica"])
        .arg(&fewer)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("replica") && e.contains("fewer") && e.contains("column `t`"),
        "{e}"
    );
    // other species: d_large changed
    let other = d.path().join("other");
    replica_copy(&other, |_| true);
    let toml = std::fs::read_to_string(other.join("dataset.toml")).unwrap();
    let changed: Vec<String> = toml
        .lines()
        .map(|l| {
            if l.trim_start().starts_with("d_large") {
                "d_large = 0.006".to_string()
            } else {
                l.to_string()
            }
        })
        .collect();
    std::fs::write(other.join("dataset.toml"), changed.join("\n")).unwrap();
    let o = segflow()
        .args(["diagnose", a.to_str().unwrap(), "--replica"])
        .arg(&other)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("other") && e.contains("d_large"), "{e}");
}
