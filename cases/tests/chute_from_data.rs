//! `initial.from_data`: a reduced periodic chute starts from a LAMMPS/LIGGGHTS data file
//! (written here from a short settling run, types 1 and 2 the species and 3 the base) with
//! the file's particles, runs a few steps through the framework, and refuses files and case
//! keys that do not fit.

use cases::chute::build::build_chute;
use cases::chute::from_data::build_from_data;
use cases::chute::{RunOptions, parse_case, run_dem};
use std::fmt::Write as _;
use std::path::Path;

const CASE: &str = r#"
version = 1
case = "periodic_chute"
name = "from-data"
seed = 3

[materials.soft]
youngs_modulus = 1.0e6
poisson_ratio = 0.3
density = 2500.0

[contact]
model = "hertz_restitution"

[[mixture.species]]
name = "small"
diameter = 0.002
count = 120
material = "soft"

[[mixture.species]]
name = "large"
diameter = 0.004
count = 15
material = "soft"

[box]
length = 0.016
width = 0.012

[base]
diameter = 0.002
coverage = 0.5
material = "soft"

[flow]
angle = 25.0

[initial]
INITIAL

[run]
duration = 0.1

[output]
sample_interval = 0.01
profile_interval = 0.05
bins = 4
"#;

/// The state of `sys` as a `write_data` file: flowing species k as type k + 1, walls type 3.
fn write_data(snap: &dem::fields::Snapshot) -> String {
    let mut s = String::from("LAMMPS data file via write_data (test)\n\n");
    let _ = writeln!(s, "{} atoms\n3 atom types\n", snap.len());
    for (k, a) in ["x", "y", "z"].iter().enumerate() {
        let _ = writeln!(s, "{} {} {a}lo {a}hi", snap.box_lo[k], snap.box_hi[k]);
    }
    s.push_str("\nAtoms # granular\n\n");
    for i in 0..snap.len() {
        let t = if snap.is_wall[i] {
            3
        } else {
            snap.species[i] + 1
        };
        let p = snap.position[i];
        let _ = writeln!(
            s,
            "{} {t} {} 2500 {} {} {} 0 0 0",
            i + 1,
            2.0 * snap.radius[i],
            p[0],
            p[1],
            p[2]
        );
    }
    s.push_str("\nVelocities\n\n");
    for i in 0..snap.len() {
        let (v, w) = (snap.velocity[i], snap.angular_velocity[i]);
        let _ = writeln!(
            s,
            "{} {} {} {} {} {} {}",
            i + 1,
            v[0],
            v[1],
            v[2],
            w[0],
            w[1],
            w[2]
        );
    }
    s
}

/// A settled state of the placed case, as a data file in `dir`; returns its snapshot.
fn settled_file(dir: &Path) -> dem::fields::Snapshot {
    let text = CASE.replace("INITIAL", "settle_time = 0.2");
    let case = parse_case(&text, Path::new("placed.toml")).unwrap();
    let (sys, _) = build_chute(&case, |_| {}).unwrap();
    let snap = sys.snapshot();
    std::fs::write(dir.join("start.data"), write_data(&snap)).unwrap();
    snap
}

#[test]
fn run_starts_from_the_data_files_particles() {
    let d = tempfile::tempdir().unwrap();
    let snap = settled_file(d.path());
    let text = CASE.replace("INITIAL", "from_data = \"start.data\"\nwall_types = [3]");
    let case_path = d.path().join("case.toml");
    let case = parse_case(&text, &case_path).unwrap();
    let fd = case.from_data.clone().unwrap();
    assert_eq!(fd.path, d.path().join("start.data"));
    assert_eq!(
        (fd.species_types.clone(), fd.wall_types.clone()),
        (vec![1, 2], vec![3])
    );
    let (sys, geo) = build_from_data(&case, &fd).unwrap();
    let s = sys.snapshot();
    assert_eq!(s.len(), snap.len());
    assert_eq!(geo.base_count, snap.is_wall.iter().filter(|&&w| w).count());
    assert!(geo.base_count > 0);
    // The top of the base: the mean z + r of the wall particles, as the placement puts it.
    assert!((geo.z0 - 0.002).abs() < 1e-12, "{}", geo.z0);
    for i in 0..s.len() {
        assert_eq!(s.position[i], snap.position[i], "particle {i}");
        assert_eq!(s.radius[i], snap.radius[i]);
        assert_eq!(
            (s.species[i], s.is_wall[i]),
            (snap.species[i], snap.is_wall[i])
        );
        if !s.is_wall[i] {
            assert_eq!(s.velocity[i], snap.velocity[i]);
            assert_eq!(s.angular_velocity[i], snap.angular_velocity[i]);
        }
    }
    assert!(
        snap.velocity.iter().any(|v| v[2] != 0.0),
        "the file has velocities"
    );
    // A few steps through the framework: two profile windows, no sphere lost.
    let out = tempfile::tempdir().unwrap();
    let rec = run_dem(
        &case,
        &text,
        &RunOptions {
            out: out.path().to_path_buf(),
            resume: false,
            progress: false,
            stop_after_windows: None,
        },
    )
    .unwrap();
    assert_eq!(rec.flowing_count, (135, 135));
    assert_eq!(rec.state.windows_done, 2);
}

#[test]
fn files_and_keys_that_do_not_fit_the_case_are_refused() {
    let d = tempfile::tempdir().unwrap();
    settled_file(d.path());
    let case_path = d.path().join("case.toml");
    let build_err = |initial: &str, edit: &dyn Fn(String) -> String| {
        let text = edit(CASE.replace("INITIAL", initial));
        let case = parse_case(&text, &case_path).unwrap();
        let fd = case.from_data.clone().unwrap();
        build_from_data(&case, &fd)
            .map(drop)
            .unwrap_err()
            .to_string()
    };
    let keys = "from_data = \"start.data\"\nwall_types = [3]";
    let same = |t: String| t;
    let e = build_err(keys, &|t| t.replace("length = 0.016", "length = 0.018"));
    assert!(
        e.contains("start.data") && e.contains("box.length") && e.contains("0.018"),
        "{e}"
    );
    let e = build_err(keys, &|t| t.replace("[box]", "[box]\nheight = 0.5"));
    assert!(e.contains("box.height is 0.5"), "{e}");
    let e = build_err("from_data = \"start.data\"", &same);
    assert!(
        e.contains("has type 3") && e.contains("wall type (none)"),
        "{e}"
    );
    let e = build_err(keys, &|t| t.replace("count = 120", "count = 119"));
    assert!(
        e.contains("120 atoms of type 1") && e.contains("count 119"),
        "{e}"
    );
    let e = build_err(keys, &|t| {
        t.replace("diameter = 0.004", "diameter = 0.0039")
    });
    assert!(e.contains("species `large` has 0.0039 m"), "{e}");
    let e = build_err(
        "from_data = \"start.data\"\nwall_types = [3]\nspecies_types = [2, 1]",
        &same,
    );
    assert!(e.contains("species `small` has 0.002 m"), "{e}");
    let e = build_err("from_data = \"missing.data\"", &same);
    assert!(e.contains("missing.data"), "{e}");
    // Case keys: checked when the case is read, with the line.
    for (initial, words) in [
        (
            "species_types = [1, 2]",
            "only together with initial.from_data",
        ),
        (
            "from_data = \"start.data\"\nsettle_time = 0.1",
            "no settling",
        ),
        (
            "from_data = \"start.data\"\nspecies_types = [1]",
            "one atom type per species (2)",
        ),
        (
            "from_data = \"start.data\"\nwall_types = [2]",
            "each atom type once",
        ),
        (
            "from_data = \"start.data\"\nwall_types = [0]",
            "integers >= 1",
        ),
    ] {
        let text = CASE.replace("INITIAL", initial);
        let e = parse_case(&text, &case_path).unwrap_err().to_string();
        assert!(
            e.contains("case.toml:") && e.contains(words),
            "{initial}: {e}"
        );
    }
    let text = CASE
        .replace("INITIAL", "from_data = \"start.data\"")
        .replace("duration = 0.1", "duration = 0.1\nreplicas = 2");
    let e = parse_case(&text, &case_path).unwrap_err().to_string();
    assert!(e.contains("run.replicas"), "{e}");
}
