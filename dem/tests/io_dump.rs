//! LAMMPS/LIGGGHTS `dump custom` import: the LIGGGHTS sample, column order, optional
//! columns, scaled coordinates, series ordering, and errors that name file and line.

#![allow(clippy::needless_range_loop)] // index loops over bins read more plainly here

use dem::io::dump::{DumpError, ImportOptions, expand_pattern, parse_dump, read_dump, read_series};
use std::path::{Path, PathBuf};

fn sample_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/liggghts_dump")
}

#[test]
fn liggghts_sample_reads_with_box_types_and_trailing_spaces() {
    let frames = read_dump(sample_dir().join("flow_769231.dump")).unwrap();
    assert_eq!(frames.len(), 1);
    let f = &frames[0];
    assert_eq!(f.timestep, 769_231);
    assert_eq!(f.len(), 7916);
    assert_eq!(f.periodic, [true, true, false]);
    assert_eq!(f.box_lo, [0.0, 0.0, 0.0]);
    assert_eq!(f.box_hi, [0.06, 0.04, 0.2]);
    assert_eq!(
        f.columns,
        ["id", "type", "x", "y", "z", "vx", "vy", "vz", "radius"]
    );
    // Counts per type from the sample's README: 6600 small, 825 large, 491 base.
    let count = |t: u32| f.atom_type.iter().filter(|&&x| x == t).count();
    assert_eq!((count(1), count(2), count(3)), (6600, 825, 491));
    // Radii by type, base at rest.
    for i in 0..f.len() {
        let want = if f.atom_type[i] == 2 { 0.002 } else { 0.001 };
        assert_eq!(f.radius[i], want);
        if f.atom_type[i] == 3 {
            assert_eq!(f.velocity[i], [0.0; 3]);
            assert!(f.position[i][2] < 0.0011);
        }
    }
    assert_eq!(f.angular_velocity[0], [0.0; 3]);
    // Wrapped coordinates slightly outside the periodic box (README: x up to 0.0602129).
    let xmax = f.position.iter().map(|p| p[0]).fold(f64::MIN, f64::max);
    assert!((xmax - 0.0602129).abs() < 1e-12, "{xmax}");
    let opts = ImportOptions {
        wall_types: vec![3],
        timestep_size: Some(1.3e-5),
        time_offset: 0.0,
    };
    let s = f.to_snapshot(&opts).unwrap();
    assert!((s.time - 10.000_003).abs() < 1e-9);
    assert_eq!(s.is_wall.iter().filter(|&&w| w).count(), 491);
    assert_eq!(s.species.iter().filter(|&&x| x == 0).count(), 6600);
    s.validate().unwrap();
    // Every wrapped coordinate lies inside the box.
    for i in 0..s.len() {
        let x = s.coordinate(i, dem::fields::Axis::X);
        assert!((0.0..0.06).contains(&x));
    }
    // Without a time-step size and without ITEM: TIME the time is unknown.
    let e = f.to_snapshot(&ImportOptions::default()).unwrap_err();
    assert!(
        matches!(
            e,
            DumpError::NoTime {
                timestep: 769_231,
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn numbered_series_is_sorted_by_timestep_and_patterns_expand() {
    let d = sample_dir();
    let paths = vec![
        d.join("flow_771154.dump"),
        d.join("flow_767308.dump"),
        d.join("flow_769231.dump"),
    ];
    let frames = read_series(&paths).unwrap();
    let steps: Vec<u64> = frames.iter().map(|f| f.timestep).collect();
    assert_eq!(steps, vec![767_308, 769_231, 771_154]);
    let pat = expand_pattern(&d.join("flow_*.dump")).unwrap();
    assert_eq!(pat.len(), 3);
    let frames2 = read_series(&[d.join("flow_*.dump")]).unwrap();
    assert_eq!(frames2.len(), 3);
    assert_eq!(frames2[0].timestep, 767_308);
    let e = read_series(&[paths[0].clone(), paths[0].clone()]).unwrap_err();
    assert!(
        matches!(
            e,
            DumpError::DuplicateTimestep {
                timestep: 771_154,
                ..
            }
        ),
        "{e}"
    );
    assert!(matches!(
        expand_pattern(&d.join("nothing_*.xyz")),
        Err(DumpError::NoMatch(_))
    ));
}

const SHUFFLED: &str = "ITEM: TIME
0.5
ITEM: TIMESTEP
100
ITEM: NUMBER OF ATOMS
2
ITEM: BOX BOUNDS pp fm pp
-1 1
0 2
0 4
ITEM: ATOMS radius vz omegaz type xs ys zs id vx vy omegax omegay mass
0.1 3 9 2 0.5 0.25 0.5 7 1 2 7 8 1.0   
0.2 6 12 1 0 1 0.25 3 4 5 10 11 1.0
ITEM: TIMESTEP
200
ITEM: NUMBER OF ATOMS
1
ITEM: BOX BOUNDS pp pp ff
0 1
0 1
0 1
ITEM: ATOMS id type x y z vx vy vz diameter

5 1 0.1 0.2 0.3 0 0 0 0.05
";

#[test]
fn columns_in_any_order_optional_spin_scaled_positions_and_time_item() {
    let f = parse_dump(SHUFFLED, Path::new("mem.dump")).unwrap();
    assert_eq!(f.len(), 2);
    let a = &f[0];
    assert_eq!(a.time, Some(0.5));
    assert_eq!(a.periodic, [true, false, true]);
    assert_eq!(a.id, vec![7, 3]);
    assert_eq!(a.atom_type, vec![2, 1]);
    // Scaled: x = lo + xs (hi - lo).
    assert_eq!(a.position[0], [0.0, 0.5, 2.0]);
    assert_eq!(a.position[1], [-1.0, 2.0, 1.0]);
    assert_eq!(a.velocity[0], [1.0, 2.0, 3.0]);
    assert_eq!(a.angular_velocity[0], [7.0, 8.0, 9.0]);
    assert_eq!(a.radius, vec![0.1, 0.2]);
    // ITEM: TIME wins over the time-step size.
    let opts = ImportOptions {
        wall_types: vec![2],
        timestep_size: Some(1.0),
        time_offset: 0.25,
    };
    let s = a.to_snapshot(&opts).unwrap();
    assert_eq!(s.time, 0.25);
    assert_eq!(s.is_wall, vec![true, false]);
    assert_eq!(s.species, vec![1, 0]);
    let b = &f[1];
    assert_eq!(b.time, None);
    assert_eq!(b.radius, vec![0.025]);
    assert_eq!(b.to_snapshot(&opts).unwrap().time, 200.0 - 0.25);
}

fn err_of(text: &str) -> String {
    parse_dump(text, Path::new("bad.dump"))
        .unwrap_err()
        .to_string()
}

#[test]
fn errors_name_file_line_and_field() {
    let head =
        "ITEM: TIMESTEP\n1\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp pp ff\n0 1\n0 1\n0 1\n";
    // Missing radius column.
    let e = err_of(&format!(
        "{head}ITEM: ATOMS id type x y z vx vy vz\n1 1 0 0 0 0 0 0\n"
    ));
    assert!(e.contains("bad.dump:9") && e.contains("radius"), "{e}");
    // Bad number on line 11.
    let e = err_of(&format!(
        "{head}ITEM: ATOMS id type x y z vx vy vz radius\n1 1 0 0 0 0 0 0 0.1\n2 1 0 0 zz 0 0 0 0.1\n"
    ));
    assert!(
        e.contains("bad.dump:11") && e.contains("`zz`") && e.contains("z:"),
        "{e}"
    );
    // Too few atoms.
    let e = err_of(&format!(
        "{head}ITEM: ATOMS id type x y z vx vy vz radius\n1 1 0 0 0 0 0 0 0.1\n"
    ));
    assert!(
        e.contains("bad.dump:11") && e.contains("1 of 2 atoms"),
        "{e}"
    );
    // Wrong value count.
    let e = err_of(&format!(
        "{head}ITEM: ATOMS id type x y z vx vy vz radius\n1 1 0 0 0\n"
    ));
    assert!(e.contains("bad.dump:10") && e.contains("5 values"), "{e}");
    // Non-positive radius, type 0, triclinic box, inverted bounds, not a dump at all.
    let e = err_of(&format!(
        "{head}ITEM: ATOMS id type x y z vx vy vz radius\n1 1 0 0 0 0 0 0 0\n"
    ));
    assert!(e.contains("bad.dump:10") && e.contains("radius"), "{e}");
    let e = err_of(&format!(
        "{head}ITEM: ATOMS id type x y z vx vy vz radius\n1 0 0 0 0 0 0 0 1\n"
    ));
    assert!(e.contains("type `0`"), "{e}");
    let e =
        err_of("ITEM: TIMESTEP\n1\nITEM: NUMBER OF ATOMS\n0\nITEM: BOX BOUNDS xy xz yz pp pp pp\n");
    assert!(e.contains("bad.dump:5") && e.contains("triclinic"), "{e}");
    let e = err_of(
        "ITEM: TIMESTEP\n1\nITEM: NUMBER OF ATOMS\n0\nITEM: BOX BOUNDS pp pp pp\n0 1\n2 1\n",
    );
    assert!(
        e.contains("bad.dump:7") && e.contains("hi 1 <= lo 2"),
        "{e}"
    );
    let e = err_of("hello world\n");
    assert!(e.contains("bad.dump:1") && e.contains("ITEM:"), "{e}");
    let e = read_dump("/nonexistent/x.dump").unwrap_err().to_string();
    assert!(e.contains("/nonexistent/x.dump"), "{e}");
}
