//! `segflow coarse-grain` with per-atom stress columns (`compute stress/atom`) and its bins
//! from the large diameter: on two LIGGGHTS dumps of the bidisperse chute
//! (tests/data/liggghts_stress) with the stresses replaced by a known isotropic stress the
//! bin pressure is exactly that stress times the bin's solid fraction; with the dumps' own
//! stresses it lies near the overburden; `I` follows from `--density`; the default bins are
//! half a large diameter wide and `--bins` with `--bin-width` is refused.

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

fn gunzip(path: &Path) -> String {
    let mut s = String::new();
    flate2::read::GzDecoder::new(std::fs::File::open(path).unwrap())
        .read_to_string(&mut s)
        .unwrap();
    s
}

/// The fixture's dumps with every atom's stress-volume set to `-p0 V_i - m_i v_i v_i` on the
/// diagonal (an isotropic contact stress `p0` plus the kinetic part of `compute stress/atom`,
/// full velocity, `m_i = 2500 V_i`).
fn isotropic_copy(dir: &Path, p0: f64) {
    for name in ["flow_769250.dump", "flow_769300.dump"] {
        let text = gunzip(&sample().join(format!("{name}.gz")));
        let mut out = String::new();
        let mut atoms = false;
        for line in text.lines() {
            if line.starts_with("ITEM:") {
                atoms = line.starts_with("ITEM: ATOMS");
                out.push_str(line);
            } else if atoms {
                let mut f: Vec<String> = line.split_whitespace().map(String::from).collect();
                let r: f64 = f[8].parse().unwrap();
                let vol = 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
                let vel: Vec<f64> = f[5..8].iter().map(|x| x.parse().unwrap()).collect();
                for (k, v) in f[9..12].iter_mut().enumerate() {
                    let s = -p0 * vol - 2500.0 * vol * vel[k] * vel[k];
                    *v = format!("{s:e}");
                }
                out.push_str(&f.join(" "));
            } else {
                out.push_str(line);
            }
            out.push('\n');
        }
        std::fs::File::create(dir.join(name))
            .unwrap()
            .write_all(out.as_bytes())
            .unwrap();
    }
}

fn coarse_grain(dumps: &Path, out: &Path, extra: &[&str]) -> (bool, String, String) {
    let o = segflow()
        .arg("coarse-grain")
        .arg(dumps)
        .args(["--small-type", "1", "--wall-types", "3"])
        .args(["--timestep-size", "1.3e-5", "--json"])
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
fn an_isotropic_stress_gives_its_pressure_times_the_solid_fraction() {
    let dir = tempfile::tempdir().unwrap();
    let dumps = dir.path().join("dumps");
    std::fs::create_dir(&dumps).unwrap();
    let p0 = 1.0e5;
    isotropic_copy(&dumps, p0);
    let out = dir.path().join("iso");
    let (ok, stdout, stderr) = coarse_grain(
        &dumps.join("flow_*.dump"),
        &out,
        &["--bins", "8", "--initial", "--density", "1=2500,2=2500"],
    );
    assert!(ok, "{stderr}");
    let report: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(report["pressure"]["p"], true, "{report}");
    assert_eq!(report["pressure"]["inertial"], true, "{report}");
    let ds = Dataset::load(&out).unwrap();
    // p = -(trace of sum f_i s_i) / (3 V) with the streaming part of the kinetic stress
    // removed: p0 (solid volume in the bin) / V = p0 phi, plus the kinetic pressure of the
    // velocity fluctuations, about rho phi T (tens of Pa here). The streaming part, had it
    // been left in, would add rho phi u^2 / 3, over 100 Pa in the top bins.
    assert_eq!(ds.rows.len(), 16);
    let mut top_streaming = 0.0f64;
    for r in &ds.rows[8..] {
        let p = r.extra["p"];
        let phi = r.phi.unwrap();
        let kinetic = 2500.0 * phi * r.temperature.unwrap();
        assert!(
            (p - p0 * phi - kinetic).abs() < 1e-4 * p0,
            "p {p} vs p0 phi + rho phi T = {} + {kinetic}",
            p0 * phi
        );
        top_streaming = top_streaming.max(2500.0 * phi * r.vx.unwrap().powi(2) / 3.0);
        // I = gamma_dot d_mix / sqrt(p / rho).
        let c = r.c.clamp(0.0, 1.0);
        let d = c * ds.d_small + (1.0 - c) * ds.d_large;
        let want = r.gamma_dot * d / (p / 2500.0).sqrt();
        assert!((r.extra["I"] - want).abs() < 1e-12 * want.max(1.0));
        // One snapshot in the window: no error of p without the time-correlated model.
        assert!(!r.extra.contains_key("p_err"));
    }
    assert!(
        top_streaming > 1e-3 * p0,
        "streaming part {top_streaming} Pa"
    );
    assert_eq!(report["pressure"]["p_err"], false, "{report}");
    let notes = report["pressure"]["notes"].to_string();
    assert!(notes.contains("p_err"), "{notes}");
}

#[test]
fn the_contact_stress_of_a_steady_chute_is_near_its_overburden() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("lig");
    // Without densities the streaming part cannot be removed: no p, with a note.
    let (ok, stdout, stderr) = coarse_grain(&sample().join("flow_*.dump.gz"), &out, &[]);
    assert!(ok, "{stderr}");
    let report: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(
        report["pressure"]["columns"],
        serde_json::json!(["c_str[1]", "c_str[2]", "c_str[3]"])
    );
    assert_eq!(report["pressure"]["p"], false, "{report}");
    assert!(
        report["pressure"]["notes"]
            .to_string()
            .contains("--density")
    );
    let (ok, stdout, stderr) = coarse_grain(
        &sample().join("flow_*.dump.gz"),
        &out,
        &["--density", "1=2500,2=2500"],
    );
    assert!(ok, "{stderr}");
    let report: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(report["pressure"]["inertial"], true, "{report}");
    let ds = Dataset::load(&out).unwrap();
    let prof = ds.profiles().unwrap();
    let nb = prof.n_bins();
    // The default bins: half a large diameter (the nearest whole number of them).
    let width = ds.height / nb as f64;
    assert!(
        (width / ds.d_large - 0.5).abs() < 0.5 / (nb as f64 - 1.0),
        "{nb} bins of {width} m"
    );
    assert_eq!(report["bins"], nb);
    // Overburden of the measured solid fraction: rho g cos(24 deg) int_y^H phi dy (rho = 2500,
    // the deck's). The mean normal stress of a sheared bed is not sigma_yy, but close to it
    // (normal-stress differences of some per cent); one snapshot is noisy bin by bin, so the
    // sums over the interior bins (out of the boundary layers) are compared.
    let g = 9.81 * 24f64.to_radians().cos();
    let last = prof.times.len() - 1;
    let phi: Vec<f64> = prof.row[last]
        .iter()
        .map(|&i| ds.rows[i].phi.unwrap())
        .collect();
    let p: Vec<f64> = prof.extra["p"][last].clone();
    let flagged = prof.boundary_bins();
    let (mut sp, mut so) = (0.0, 0.0);
    for b in (0..nb).filter(|b| !flagged.contains(b)) {
        so += 2500.0 * g * width * (0.5 * phi[b] + phi[b + 1..].iter().sum::<f64>());
        sp += p[b];
    }
    assert!(nb - flagged.len() >= 10, "{flagged:?}");
    assert!((0.8..1.2).contains(&(sp / so)), "p {sp} vs overburden {so}");
}

#[test]
fn bins_and_bin_width_exclude_each_other() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x");
    let (ok, _, stderr) = coarse_grain(
        &sample().join("flow_*.dump.gz"),
        &out,
        &["--bins", "10", "--bin-width", "1"],
    );
    assert!(!ok);
    assert!(
        stderr.contains("--bins") && stderr.contains("--bin-width"),
        "{stderr}"
    );
    assert!(!out.exists(), "a refused run wrote {}", out.display());
    let (ok, _, stderr) = coarse_grain(
        &sample().join("flow_*.dump.gz"),
        &out,
        &["--bin-width", "0"],
    );
    assert!(!ok && stderr.contains("--bin-width 0"), "{stderr}");
    // One large diameter per bin: half as many bins as the default, to rounding.
    let (ok, stdout, stderr) = coarse_grain(
        &sample().join("flow_*.dump.gz"),
        &out,
        &["--bin-width", "1"],
    );
    assert!(ok, "{stderr}");
    let report: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let w = report["bin_width_d_large"].as_f64().unwrap();
    let n = report["bins"].as_u64().unwrap() as f64;
    assert!((w - 1.0).abs() < 0.5 / (n - 1.0), "{report}");
}
