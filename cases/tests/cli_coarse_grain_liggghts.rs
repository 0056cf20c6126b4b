//! `segflow coarse-grain` on dumps in the shapes LIGGGHTS users have: the averaging output
//! `id type z vx vy vz` with `--radius-of-type`, gzip series, and `fx fy fz` columns
//! (`forces.csv`). Each is made from the LIGGGHTS sample by rewriting its atom lines, so the
//! depth profiles must equal those of the full sample.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn sample() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/liggghts_dump")
}

const NAMES: [&str; 3] = ["flow_767308.dump", "flow_769231.dump", "flow_771154.dump"];

/// The sample dump `name` with its atom lines (`id type x y z vx vy vz radius`) rewritten by
/// `row` into the columns `header`.
fn rewrite(name: &str, header: &str, row: impl Fn(&[&str]) -> String) -> String {
    let text = std::fs::read_to_string(sample().join(name)).unwrap();
    let mut out = String::new();
    let mut atoms = false;
    for l in text.lines() {
        if l.starts_with("ITEM: ATOMS") {
            assert_eq!(l.trim(), "ITEM: ATOMS id type x y z vx vy vz radius");
            out.push_str(&format!("ITEM: ATOMS {header}\n"));
            atoms = true;
        } else if atoms && !l.starts_with("ITEM:") && !l.trim().is_empty() {
            let v: Vec<&str> = l.split_whitespace().collect();
            out.push_str(&row(&v));
            out.push('\n');
        } else {
            atoms = false;
            out.push_str(l);
            out.push('\n');
        }
    }
    out
}

fn coarse_grain(dumps: &Path, out: &Path, extra: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_segflow"))
        .arg("coarse-grain")
        .arg(dumps)
        .args(["--small-type", "1", "--wall-types", "3", "--bins", "10"])
        .args(["--timestep-size", "1.3e-5", "--json"])
        .args(extra)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

fn ok(o: &Output) -> serde_json::Value {
    assert!(
        o.status.success(),
        "coarse-grain failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).unwrap()
}

fn profiles(dir: &Path) -> String {
    std::fs::read_to_string(dir.join("profiles.csv")).unwrap()
}

#[test]
fn depth_only_dump_with_radius_per_type_gives_the_full_dumps_profiles() {
    // Four snapshots (the sample's three and its first again one dump interval later), in
    // two windows of two: time-block errors, no strips along x (which the dump lacks).
    let d = tempfile::tempdir().unwrap();
    let (src, full_src) = (d.path().join("avg"), d.path().join("full-src"));
    std::fs::create_dir(&src).unwrap();
    std::fs::create_dir(&full_src).unwrap();
    let mut names: Vec<(String, String)> = NAMES
        .iter()
        .map(|n| (n.to_string(), n.to_string()))
        .collect();
    names.push((NAMES[0].into(), "flow_773077.dump".into()));
    for (n, to) in &names {
        let step = to.trim_start_matches("flow_").trim_end_matches(".dump");
        let fix =
            |t: String| t.replace("ITEM: TIMESTEP\n767308", &format!("ITEM: TIMESTEP\n{step}"));
        let t = rewrite(n, "id type z vx vy vz", |v| {
            format!("{} {} {} {} {} {}", v[0], v[1], v[4], v[5], v[6], v[7])
        });
        std::fs::write(src.join(to), fix(t)).unwrap();
        let t = rewrite(n, "id type x y z vx vy vz radius", |v| v.join(" "));
        std::fs::write(full_src.join(to), fix(t)).unwrap();
    }
    let window = ["--window", "0.03"];
    let full = d.path().join("full");
    let sf = ok(&coarse_grain(&full_src.join("flow_*.dump"), &full, &window));
    assert_eq!(sf["snapshots"], 4);
    assert_eq!(sf["spatial_block_errors"], false);
    let avg = d.path().join("from-avg");
    let radii = [
        "--radius-of-type",
        "1=0.001",
        "--radius-of-type",
        "2=0.002,3=0.001",
        "--window",
        "0.03",
    ];
    let s = ok(&coarse_grain(&src.join("flow_*.dump"), &avg, &radii));
    assert_eq!(s["forces"], serde_json::Value::Null);
    assert!(!avg.join("forces.csv").exists());
    assert_eq!(profiles(&avg), profiles(&full));
    assert_eq!(profiles(&avg).lines().count(), 1 + 2 * 10);
    // Without --window every snapshot is a window of its own: spatial blocks need x.
    let o = coarse_grain(&src.join("flow_*.dump"), &d.path().join("w"), &radii[..4]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success()
            && e.contains("strips along --flow-axis")
            && e.contains("`x (or xu, xs)`"),
        "{e}"
    );
    // A type without radius: the error names it, the file and the line of its first atom.
    let o = coarse_grain(
        &src.join("flow_*.dump"),
        &d.path().join("x"),
        &["--radius-of-type", "1=0.001,2=0.002"],
    );
    assert_eq!(o.status.code(), Some(1));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("flow_767308.dump:10:") && e.contains("atom type 3 has no radius"),
        "{e}"
    );
    // What needs the missing x says so, naming the column.
    let o = coarse_grain(
        &src.join("flow_*.dump"),
        &d.path().join("y"),
        &["--radius-of-type", "1=0.001,2=0.002,3=0.001", "--initial"],
    );
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success()
            && e.contains("strips along --flow-axis")
            && e.contains("`x (or xu, xs)`"),
        "{e}"
    );
    let o = coarse_grain(
        &src.join("flow_*.dump"),
        &d.path().join("v"),
        &["--radius-of-type", "1=0.001,2=0.002,3=0.001", "--vtk"],
    );
    assert!(!o.status.success());
    // Usage errors of the option itself.
    for bad in ["1:0.001", "0=0.001", "1=-2", "1=0.001,1=0.002"] {
        let o = coarse_grain(
            &src.join("flow_*.dump"),
            &d.path().join("z"),
            &["--radius-of-type", bad],
        );
        assert_eq!(o.status.code(), Some(2), "{bad}");
    }
}

#[test]
fn gzip_series_reads_like_the_text_series() {
    let d = tempfile::tempdir().unwrap();
    let src = d.path().join("gz");
    std::fs::create_dir(&src).unwrap();
    for n in NAMES {
        let bytes = std::fs::read(sample().join(n)).unwrap();
        let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        enc.write_all(&bytes).unwrap();
        std::fs::write(src.join(format!("{n}.gz")), enc.finish().unwrap()).unwrap();
    }
    let full = d.path().join("full");
    ok(&coarse_grain(&sample().join("flow_*.dump"), &full, &[]));
    let gz = d.path().join("from-gz");
    ok(&coarse_grain(&src.join("flow_*.dump.gz"), &gz, &[]));
    assert_eq!(profiles(&gz), profiles(&full));
}

#[test]
fn force_columns_give_forces_csv_with_per_species_bin_means() {
    let d = tempfile::tempdir().unwrap();
    let src = d.path().join("f");
    std::fs::create_dir(&src).unwrap();
    // fz by type (small -1 N, large -8 N, base 100 N: walls are left out), fx = 3 N
    // everywhere, fy = z / 1 m (a mean that varies with depth).
    for n in NAMES {
        let t = rewrite(n, "id type x y z vx vy vz radius fx fy fz", |v| {
            let fz = match v[1] {
                "1" => "-1",
                "2" => "-8",
                _ => "100",
            };
            format!("{} 3 {} {fz}", v.join(" "), v[4])
        });
        std::fs::write(src.join(n), t).unwrap();
    }
    let out = d.path().join("out");
    let s = ok(&coarse_grain(&src.join("flow_*.dump"), &out, &[]));
    assert_eq!(s["forces"], out.join("forces.csv").display().to_string());
    // Forces change nothing in the dataset.
    let full = d.path().join("full");
    ok(&coarse_grain(&sample().join("flow_*.dump"), &full, &[]));
    assert_eq!(profiles(&out), profiles(&full));
    let csv = std::fs::read_to_string(out.join("forces.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "timestep,t_s,y_m,fx_N,fy_N,fz_N,fx_small_N,fy_small_N,fz_small_N,fx_large_N,fy_large_N,fz_large_N"
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 3 * 10);
    let base = s["base"].as_f64().unwrap();
    let tol = s["height"].as_f64().unwrap() / 10.0 + 0.002;
    let mut z_prev = f64::NEG_INFINITY;
    let (mut small_bins, mut large_bins) = (0, 0);
    for (j, r) in rows.iter().enumerate() {
        assert_eq!(r[0], [767_308.0, 769_231.0, 771_154.0][j / 10]);
        assert!((r[3] - 3.0).abs() < 1e-12, "{r:?}");
        // A species absent from a bin has NaN there; where present its constant force.
        if !r[8].is_nan() {
            assert!((r[6] - 3.0).abs() < 1e-12 && r[8] == -1.0, "{r:?}");
            small_bins += 1;
        }
        if !r[11].is_nan() {
            assert!((r[9] - 3.0).abs() < 1e-12 && r[11] == -8.0, "{r:?}");
            large_bins += 1;
        }
        // The mixture's mean lies between its species' and the base's 100 N never enters.
        assert!((-8.0..=-1.0).contains(&r[5]), "{r:?}");
        // fy = z: the mean height of the particles in the bin, near the bin centre and
        // rising with it.
        let z = r[4];
        assert!((z - base - r[2]).abs() < tol, "{r:?}");
        if j % 10 == 0 {
            z_prev = f64::NEG_INFINITY;
        }
        assert!(z > z_prev, "{r:?}");
        z_prev = z;
    }
    assert!(
        small_bins >= 15 && large_bins >= 15,
        "{small_bins} {large_bins}"
    );
}
