//! `segflow coarse-grain --overburden`: the pressure of dumps without stress columns as the
//! weight of the measured bed above each bin centre. On the LIGGGHTS fixture with its stress
//! columns stripped, `p` is `rho g cos(theta)` times the integral of the measured solid
//! fraction above each bin centre; the dataset says which source its `p` has; dumps with
//! stress columns and `--overburden` are refused, and so is `--overburden` without densities.

use fitting::data::Dataset;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::Command;

fn segflow() -> Command {
    Command::new(env!("CARGO_BIN_EXE_segflow"))
}

fn sample() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/liggghts_stress")
}

/// A fixture dump, decompressed.
fn fixture(name: &str) -> String {
    let mut text = String::new();
    flate2::read::GzDecoder::new(std::fs::File::open(sample().join(format!("{name}.gz"))).unwrap())
        .read_to_string(&mut text)
        .unwrap();
    text
}

/// A dump's text without its three stress columns.
fn strip_stress(text: &str) -> String {
    let mut out = String::new();
    let mut atoms = false;
    for line in text.lines() {
        let f: Vec<&str> = line.split_whitespace().collect();
        if line.starts_with("ITEM:") {
            atoms = line.starts_with("ITEM: ATOMS");
            if atoms {
                // "ITEM: ATOMS" and the nine columns before the stress.
                out.push_str(&f[..11].join(" "));
            } else {
                out.push_str(line);
            }
        } else if atoms {
            out.push_str(&f[..9].join(" "));
        } else {
            out.push_str(line);
        }
        out.push('\n');
    }
    out
}

const DUMPS: [&str; 2] = ["flow_769250.dump", "flow_769300.dump"];

/// The fixture's dumps without their three stress columns.
fn stripped_copy(dir: &Path) {
    for name in DUMPS {
        std::fs::File::create(dir.join(name))
            .unwrap()
            .write_all(strip_stress(&fixture(name)).as_bytes())
            .unwrap();
    }
}

fn coarse_grain(dumps: &Path, out: &Path, extra: &[&str]) -> (bool, String, String) {
    let o = segflow()
        .arg("coarse-grain")
        .arg(dumps)
        .args(["--small-type", "1", "--wall-types", "3"])
        .args(["--timestep-size", "1.3e-5", "--json", "--bins", "10"])
        .args(extra)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn the_overburden_is_the_weight_of_the_measured_bed() {
    let dir = tempfile::tempdir().unwrap();
    let dumps = dir.path().join("dumps");
    std::fs::create_dir(&dumps).unwrap();
    stripped_copy(&dumps);
    let out = dir.path().join("over");
    let (ok, stdout, stderr) = coarse_grain(
        &dumps.join("flow_*.dump"),
        &out,
        &["--overburden", "24", "--density", "1=2500,2=2500"],
    );
    assert!(ok, "{stderr}");
    let report: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(report["pressure"]["source"], "overburden", "{report}");
    assert_eq!(report["pressure"]["p"], true, "{report}");
    assert_eq!(report["pressure"]["inertial"], true, "{report}");
    let ds = Dataset::load(&out).unwrap();
    let source = ds.provenance.as_ref().unwrap()["pressure_source"]
        .as_str()
        .unwrap()
        .to_string();
    assert!(source.starts_with("overburden"), "{source}");
    let prof = ds.profiles().unwrap();
    let nb = prof.n_bins();
    let width = ds.height / nb as f64;
    let g = 9.81 * 24f64.to_radians().cos();
    for t in 0..prof.times.len() {
        let phi: Vec<f64> = prof.row[t]
            .iter()
            .map(|&i| ds.rows[i].phi.unwrap())
            .collect();
        let p = &prof.extra["p"][t];
        // Monotone: the deeper, the more weight above.
        assert!(p.windows(2).all(|w| w[0] > w[1]), "{p:?}");
        // rho g cos(theta) int_y^H phi dy with phi constant in each bin: the exact
        // sphere-slab weight differs by the profile's curvature within a bin and by the
        // spheres above H (a dilute few), so the interior bins agree to a few per cent. The
        // bin below the surface bin is left out: there phi falls to zero inside the bins
        // above it, and the bin-constant sum of this reference (not the sphere-slab weight
        // of the code) is off by about 10 %.
        for b in 1..nb - 2 {
            let want = 2500.0 * g * width * (0.5 * phi[b] + phi[b + 1..].iter().sum::<f64>());
            assert!(
                (p[b] / want - 1.0).abs() < 0.05,
                "time {t} bin {b}: p {} vs {want}",
                p[b]
            );
        }
    }
}

#[test]
fn one_source_of_pressure_at_a_time() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("both");
    let (ok, _, stderr) = coarse_grain(
        &sample().join("flow_*.dump.gz"),
        &out,
        &["--overburden", "24", "--density", "1=2500,2=2500"],
    );
    assert!(!ok);
    assert!(
        stderr.contains("--overburden") && stderr.contains("c_str[1]"),
        "{stderr}"
    );
    assert!(!out.join("dataset.toml").exists());
    let dumps = dir.path().join("dumps");
    std::fs::create_dir(&dumps).unwrap();
    stripped_copy(&dumps);
    let (ok, _, stderr) = coarse_grain(&dumps.join("flow_*.dump"), &out, &["--overburden", "24"]);
    assert!(!ok);
    assert!(stderr.contains("--density"), "{stderr}");
    let (ok, _, stderr) = coarse_grain(
        &dumps.join("flow_*.dump"),
        &out,
        &["--overburden", "95", "--density", "1=2500,2=2500"],
    );
    assert!(!ok);
    assert!(stderr.contains("--overburden 95"), "{stderr}");
    // Without a source the dataset has no p (and says so).
    let (ok, stdout, stderr) = coarse_grain(&dumps.join("flow_*.dump"), &out, &[]);
    assert!(ok, "{stderr}");
    let report: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert!(report["pressure"].is_null(), "{report}");
}

#[test]
fn a_series_whose_first_frame_has_no_stress_says_so() {
    // The first dump without the stress columns, the second with them (a run continued with
    // `compute stress/atom`): the concentration dataset is written, with a warning naming the
    // frame that carries the columns and the two ways to get p, and without a `p` column.
    let dir = tempfile::tempdir().unwrap();
    let dumps = dir.path().join("dumps");
    std::fs::create_dir(&dumps).unwrap();
    std::fs::write(dumps.join(DUMPS[0]), strip_stress(&fixture(DUMPS[0]))).unwrap();
    std::fs::write(dumps.join(DUMPS[1]), fixture(DUMPS[1])).unwrap();
    let out = dir.path().join("mixed");
    let (ok, stdout, stderr) = coarse_grain(&dumps.join("flow_*.dump"), &out, &["--initial"]);
    assert!(ok, "{stderr}");
    assert!(
        stderr.contains("mixed")
            && stderr.contains("flow_769300.dump")
            && stderr.contains("c_str[1]")
            && stderr.contains("--overburden"),
        "{stderr}"
    );
    let report: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert!(
        report["pressure"].is_null() || report["pressure"]["p"] == false,
        "{report}"
    );
    let ds = Dataset::load(&out).unwrap();
    assert!(
        ds.rows.iter().all(|r| !r.extra.contains_key("p")),
        "a p column was written"
    );
}
