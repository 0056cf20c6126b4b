//! LAMMPS/LIGGGHTS data files (`write_data`): the LIGGGHTS chute state, style comments,
//! and errors that name file, line and field.

use dem::error::DemError;
use dem::io::data::{LammpsData, read_data};
use std::path::{Path, PathBuf};

fn t6s() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/data/data.t6s")
}

/// A value as the file writes it (17 significant digits).
fn f(s: &str) -> f64 {
    s.parse().unwrap()
}

#[test]
fn liggghts_write_data_file_reads_with_box_types_and_velocities() {
    let d = read_data(t6s()).unwrap();
    assert_eq!(d.atoms.len(), 4374);
    assert_eq!(d.n_types, 2);
    assert_eq!(d.lo, [0.0; 3]);
    assert_eq!(
        d.hi,
        [
            f("4.0000000000000001e-02"),
            0.02,
            f("2.0000000000000001e-01")
        ]
    );
    let count = |t: u32| d.atoms.iter().filter(|a| a.atom_type == t).count();
    assert_eq!((count(1), count(2)), (4212, 162));
    assert!(
        d.atoms
            .iter()
            .all(|a| a.diameter == 0.002 && a.density == 2500.0)
    );
    // File order kept; atom 167 (the 12th line) has the first non-zero velocity.
    assert_eq!(d.atoms[0].id, 1);
    let a = d.atoms.iter().find(|a| a.id == 167).unwrap();
    assert_eq!(a.atom_type, 1);
    assert_eq!(a.position[0], f("1.1538845492942375e-02"));
    assert_eq!(
        a.velocity,
        [
            f("-4.2944799080098144e-03"),
            f("1.2460744627454739e-03"),
            f("5.8977372477098881e-04")
        ]
    );
    assert_eq!(a.angular_velocity[1], f("-7.0883676479550948e+00"));
}

const SMALL: &str = "title line
3 atoms
2 atom types
0 bonds
0 0.01 xlo xhi
0 0.01 ylo yhi
0 0.02 zlo zhi

Masses

1 1.3e-6
2 1.3e-6

Atoms # granular

1 1 0.001 2500 0.001 0.001 0.001 0 0 0
2 2 0.001 2500 0.003 0.001 0.001 0 0 0
3 1 0.001 2500 0.005 0.001 0.001 0 -1 0

Velocities

3 0.1 0 0 0 0 0
";

fn err(text: &str) -> (usize, String, String) {
    match LammpsData::parse(text, "in.data").unwrap_err() {
        e @ DemError::DataFile { line, .. } => {
            let DemError::DataFile { ref field, .. } = e else {
                unreachable!()
            };
            (line, field.clone(), e.to_string())
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn style_comments_granular_and_sphere_are_read_others_refused() {
    let d = LammpsData::parse(SMALL, "in.data").unwrap();
    assert_eq!(d.atoms.len(), 3);
    assert_eq!(d.atoms[2].velocity, [0.1, 0.0, 0.0]);
    assert_eq!(d.atoms[0].velocity, [0.0; 3]);
    let s = LammpsData::parse(&SMALL.replace("# granular", "# sphere"), "in.data").unwrap();
    assert_eq!(s, d);
    let s = LammpsData::parse(&SMALL.replace("# granular", ""), "in.data").unwrap();
    assert_eq!(s, d);
    let (line, field, m) = err(&SMALL.replace("# granular", "# atomic"));
    assert_eq!((line, field.as_str()), (14, "Atoms"));
    assert!(
        m.starts_with("in.data:14: Atoms:")
            && m.contains("`atomic`")
            && m.contains("granular, sphere"),
        "{m}"
    );
}

#[test]
fn errors_name_file_line_and_field() {
    let cases: Vec<(String, usize, &str, &str)> = vec![
        // Tilt factors: a triclinic box.
        (
            SMALL.replace("0 0.02 zlo zhi", "0 0.02 zlo zhi\n0 0 0 xy xz yz"),
            8,
            "xy xz yz",
            "triclinic",
        ),
        (
            SMALL.replace("0 bonds", "2 bonds"),
            4,
            "bonds",
            "allowed: 0",
        ),
        (
            SMALL.replace("0 bonds", "5 ellipsoids"),
            4,
            "header",
            "5 ellipsoids",
        ),
        // An atom count the file has no room for, before anything is allocated.
        (
            SMALL.replace("3 atoms", "99999999999 atoms"),
            2,
            "atoms",
            "room for at most",
        ),
        (
            SMALL.replace("3 atoms", "4 atoms"),
            22,
            "atoms",
            "header says 4 atoms",
        ),
        (
            SMALL.replace("3 atoms", "2 atoms"),
            18,
            "Atoms",
            "more atom lines",
        ),
        (
            SMALL.replace("\n2 1.3e-6", "\n3 1.3e-6"),
            12,
            "type",
            "outside 1..=2",
        ),
        (
            SMALL.replace("\n2 1.3e-6", "\n2 -1"),
            12,
            "mass",
            "allowed: > 0",
        ),
        (
            SMALL.replace("2 2 0.001", "2 3 0.001"),
            17,
            "type",
            "outside 1..=2",
        ),
        (
            SMALL.replace("2500 0.005", "0 0.005"),
            18,
            "density",
            "allowed: > 0",
        ),
        (
            SMALL.replace("0.005 0.001 0.001", "0.011 0.001 0.001"),
            18,
            "x",
            "outside the box",
        ),
        (
            SMALL.replace("0 -1 0", "0 -1.5 0"),
            18,
            "iy",
            "not a valid number",
        ),
        (
            SMALL.replace("0 0 0\n2 2", "0 0\n2 2"),
            16,
            "Atoms",
            "9 columns",
        ),
        (
            SMALL.replace("3 0.1 0 0 0 0 0", "3 0.1 0 0 0 0 0\n3 0 0 0 0 0 0"),
            23,
            "id",
            "given twice",
        ),
        (
            SMALL.replace("3 0.1 0 0 0 0 0", "4 0.1 0 0 0 0 0"),
            22,
            "id",
            "not in Atoms",
        ),
        (
            SMALL.replace("3 0.1 0 0", "3 0.1 nan 0"),
            22,
            "vy",
            "not a finite number",
        ),
        (
            SMALL.replace("Masses", "Ellipsoids"),
            9,
            "section",
            "known: Atoms",
        ),
        (
            SMALL.replace("0 0.01 ylo yhi\n", ""),
            21,
            "xlo xhi / ylo yhi / zlo zhi",
            "missing",
        ),
    ];
    for (text, line, field, words) in cases {
        let (l, f, m) = err(&text);
        assert_eq!((l, f.as_str()), (line, field), "{m}");
        assert!(
            m.starts_with(&format!("in.data:{line}: {field}:")) && m.contains(words),
            "{m}"
        );
    }
    // A file that is not there names its path.
    let e = read_data("/nonexistent/in.data").unwrap_err().to_string();
    assert!(e.starts_with("/nonexistent/in.data:1: file:"), "{e}");
}
