//! The DPD droplet (appendix A of the source) on the case framework, on a test-sized box:
//! 176 droplet beads (1/128 of Fig. 75), 704 solvent beads (the source's ratio) or 1,584 (a
//! droplet volume fraction of 10 %, below the 15.5 % where a cylinder spanning the periodic
//! box has less interface than the sphere), the eight stabilisers, droplet radius 2.4 r_c,
//! 300 steps. `segflow run` writes the shape against time
//! with its units, the summary and VTK frames of the droplet and stabiliser beads; the
//! uncharged droplet stays nearly spherical; an interrupted run resumed gives the same files
//! as an uninterrupted one; bad input is refused naming the file, line, field and range, and
//! a time step that heats the fluid stops the run with the measured temperature.

use cases::framework::{self, Mode, RunOptions, System};
use cases::systems::droplet::{DROPLET_REDUCED_TOML, Droplet};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The reduced case shrunk to a test: 1/8 of its beads, 12 time units, a sample per unit.
fn tiny(charge: f64) -> String {
    let mut t = DROPLET_REDUCED_TOML.to_string();
    for (from, to) in [
        ("droplet = 1408", "droplet = 176".to_string()),
        ("solvent = 5632", "solvent = 704".into()),
        ("duration = 200.0", "duration = 12.0".into()),
        ("sample_interval = 2.0", "sample_interval = 1.0".into()),
        ("vtk_interval = 20.0", "vtk_interval = 6.0".into()),
        ("charge = 10.0", format!("charge = {charge:?}")),
    ] {
        assert!(t.contains(from), "the reduced case has no `{from}`");
        t = t.replace(from, &to);
    }
    t
}

fn write_case(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn segflow(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_segflow"))
        .args(args)
        .env("RAYON_NUM_THREADS", "2")
        .output()
        .unwrap()
}

fn column(csv: &str, name: &str) -> Vec<f64> {
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = head.iter().position(|h| *h == name).unwrap();
    lines
        .map(|l| l.split(',').nth(k).unwrap().parse().unwrap())
        .collect()
}

#[test]
fn segflow_run_writes_the_shape_and_an_uncharged_droplet_stays_round() {
    let tmp = tempfile::tempdir().unwrap();
    let text = tiny(0.0).replace("solvent = 704", "solvent = 1584");
    assert!(
        Droplet::parse(&text, Path::new("t.toml"))
            .unwrap()
            .warnings
            .is_empty()
    );
    let case = write_case(tmp.path(), "tiny.toml", &text);
    let out = tmp.path().join("out");
    let o = segflow(&[
        "run",
        case.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("kappa^2"), "{stdout}");

    let shape = std::fs::read_to_string(out.join("shape.csv")).unwrap();
    assert_eq!(
        shape.lines().next().unwrap(),
        "t,rg_rc,lambda1_rc2,lambda2_rc2,lambda3_rc2,asphericity_rc2,kappa2,acylindricity_rc2,\
         cubic,kT,stabiliser_distance_R"
    );
    assert_eq!(shape.lines().count(), 1 + 13, "t = 0, 1, ..., 12");
    let t = column(&shape, "t");
    assert_eq!(t[0], 0.0);
    assert!((t[12] - 12.0).abs() < 1e-12);
    // the eigenvalues are ordered and add up to rg^2
    let (rg, l1, l2, l3) = (
        column(&shape, "rg_rc"),
        column(&shape, "lambda1_rc2"),
        column(&shape, "lambda2_rc2"),
        column(&shape, "lambda3_rc2"),
    );
    for (i, g) in rg.iter().enumerate() {
        assert!(l1[i] >= l2[i] && l2[i] >= l3[i] && l3[i] > 0.0);
        assert!((l1[i] + l2[i] + l3[i] - g * g).abs() < 1e-9);
    }
    // a uniform sphere of radius R = 2.41 has rg = sqrt(3/5) R = 1.87; the interface is
    // diffuse over about r_c, which adds a little
    let r = (3.0 * 176.0 / (4.0 * std::f64::consts::PI * 3.0)).cbrt();
    for &g in &rg[6..] {
        assert!(
            g > 0.95 * (0.6f64).sqrt() * r && g < 1.2 * (0.6f64).sqrt() * r,
            "rg {g}"
        );
    }
    // the thermostat holds k_B T (a few per cent on 1768 beads)
    let kt = column(&shape, "kT");
    let mean_kt = kt[1..].iter().sum::<f64>() / 12.0;
    assert!((mean_kt - 1.0).abs() < 0.05, "kT {mean_kt}");
    // the warning of the source's ratio (20 % of the box is droplet) is not given here
    assert!(!String::from_utf8_lossy(&o.stderr).contains("4 pi/81"));
    // the uncharged droplet stays round: kappa2 below 0.1, that of a uniform prolate
    // ellipsoid of axis ratio 1.55 (176 random points in a sphere give ~0.01; the thermal
    // shape fluctuations of a droplet this small reach a few 1e-2; at the source's droplet
    // fraction this tiny droplet elongates towards a cylinder, kappa2 ~ 0.2)
    let k2 = column(&shape, "kappa2");
    let late = k2[6..].iter().sum::<f64>() / 7.0;
    assert!(late < 0.1, "kappa2 over the second half {late}: {k2:?}");

    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["beads"], 1768);
    assert!((summary["kappa2"]["mean"].as_f64().unwrap() - late).abs() < 0.02);
    let asph = std::fs::read_to_string(out.join("asphericity.csv")).unwrap();
    assert!(asph.starts_with("t,kappa2_mean,kappa2_sem,"));
    assert_eq!(asph.lines().count(), 14);
    // VTK: frames at t = 0, 6, 12 of the 176 droplet and 8 stabiliser beads
    let pvd = std::fs::read_to_string(out.join("vtk/droplet.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet").count(), 3, "{pvd}");
    let vtp = std::fs::read(out.join("vtk/droplet_000002.vtp")).unwrap();
    let head = String::from_utf8_lossy(&vtp[..vtp.len().min(2000)]);
    assert!(head.contains("NumberOfPoints=\"184\""), "{head}");
}

fn opts(out: &Path, mode: Mode, stop: Option<u64>) -> RunOptions {
    RunOptions {
        out: out.to_path_buf(),
        mode,
        progress: false,
        stop_after: stop,
    }
}

fn tree(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    fn walk(root: &Path, d: &Path, out: &mut BTreeMap<PathBuf, Vec<u8>>) {
        for e in std::fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                out.insert(
                    p.strip_prefix(root).unwrap().to_path_buf(),
                    std::fs::read(&p).unwrap(),
                );
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

#[test]
fn charged_run_interrupted_and_resumed_gives_the_same_files() {
    let text = tiny(4.0).replace("replicas = 1", "replicas = 2");
    let case = Droplet::parse(&text, Path::new("tiny.toml")).unwrap();
    assert!(case.charged() && case.replicas == 2);
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let full = framework::run::<Droplet>(&case, &text, &opts(&a, Mode::Fresh, None)).unwrap();
    assert!(full.complete());
    // stop inside the first replica, then inside the second, then run to the end
    let p = framework::run::<Droplet>(&case, &text, &opts(&b, Mode::Fresh, Some(5))).unwrap();
    assert!(!p.complete() && p.current.is_some());
    let p = framework::run::<Droplet>(&case, &text, &opts(&b, Mode::Resume, Some(12))).unwrap();
    assert!(!p.complete() && p.finished.len() == 1);
    framework::run::<Droplet>(&case, &text, &opts(&b, Mode::Resume, None)).unwrap();
    let (ta, tb) = (tree(&a), tree(&b));
    assert_eq!(ta.keys().collect::<Vec<_>>(), tb.keys().collect::<Vec<_>>());
    for (k, v) in &ta {
        assert!(v == &tb[k], "{} differs after resume", k.display());
    }
    assert!(ta.contains_key(Path::new("replica_1/shape.csv")));
    // the two replicas differ (their own seeds)
    assert_ne!(
        ta[Path::new("replica_0/shape.csv")],
        ta[Path::new("replica_1/shape.csv")]
    );
}

#[test]
fn bad_input_names_file_line_field_and_range() {
    let p = Path::new("d.toml");
    let base = tiny(4.0);
    let err = |from: &str, to: &str| {
        let t = base.replace(from, to);
        assert_ne!(t, base, "{from}");
        Droplet::parse(&t, p).unwrap_err().to_string()
    };
    // a time step too large for a_max = 50 and sigma = 3
    let e = err("time_step = 0.04", "time_step = 0.2");
    assert!(
        e.contains("d.toml:") && e.contains("run.time_step") && e.contains("a_max = 50"),
        "{e}"
    );
    let e = err("droplet_solvent = 50.0", "droplet_solvent = 400.0");
    assert!(e.contains("run.time_step") && e.contains("0.035"), "{e}");
    // a density that blows up the cell list
    let e = err("density = 3.0", "density = 40.0");
    assert!(e.contains("beads.density") && e.contains("(0, 10]"), "{e}");
    // charges without a screening length
    let e = err("debye_length = 2.0\n", "");
    assert!(
        e.contains("coulomb.debye_length") && e.contains("screening length"),
        "{e}"
    );
    let e = err("[coulomb]", "[no_coulomb]");
    assert!(e.contains("d.toml:") && e.contains("no_coulomb"), "{e}");
    let t = base
        .replace("[coulomb]\n", "")
        .replace("prefactor = 1.0\n", "")
        .replace("debye_length = 2.0\n", "");
    let e = Droplet::parse(&t, p).unwrap_err().to_string();
    assert!(
        e.contains("coulomb.debye_length") && e.contains("[coulomb]"),
        "{e}"
    );
    // the Coulomb cut-off beyond the minimum image
    let e = err("debye_length = 2.0", "debye_length = 2.0\ncutoff = 5.0");
    assert!(
        e.contains("coulomb.cutoff") && e.contains("half the box"),
        "{e}"
    );
    // the stabilisers' cube outside the box, too little solvent
    let e = err("half_edge = 1.0", "half_edge = 1.5");
    assert!(e.contains("stabilisers.half_edge"), "{e}");
    let e = err("solvent = 704", "solvent = 100");
    assert!(
        e.contains("beads.solvent") && e.contains("periodic image"),
        "{e}"
    );
    // a sample interval that is not a whole number of steps
    let e = err("sample_interval = 1.0", "sample_interval = 1.01");
    assert!(e.contains("output.sample_interval"), "{e}");
    // uncharged stabilisers need no screening length
    let t = tiny(0.0).replace("debye_length = 2.0\n", "");
    assert!(!Droplet::parse(&t, p).unwrap().charged());
}

#[test]
fn a_time_step_that_heats_the_fluid_stops_the_run_with_the_measured_temperature() {
    // dt = 0.1 passes the pair-stability limit of a_max = 50 (0.1) but Groot and Warren's
    // integrator heats the fluid there; the check over windows of 40 steps sees it
    let text = tiny(0.0)
        .replace("time_step = 0.04", "time_step = 0.1")
        .replace(
            "lambda = 0.65",
            "lambda = 0.65\ntemperature_tolerance = 0.03\ntemperature_window = 40",
        )
        .replace("sample_interval = 1.0", "sample_interval = 2.0")
        .replace("vtk_interval = 6.0", "vtk_interval = 0.0");
    let case = Droplet::parse(&text, Path::new("hot.toml")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let e = framework::run::<Droplet>(
        &case,
        &text,
        &opts(&dir.path().join("h"), Mode::Fresh, None),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("DPD engine")
            && e.contains("kinetic temperature")
            && e.contains("time step 0.1"),
        "{e}"
    );
}
