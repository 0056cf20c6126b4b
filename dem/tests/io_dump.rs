//! LAMMPS/LIGGGHTS `dump custom` import: the LIGGGHTS sample, column order, optional
//! columns, scaled coordinates, series ordering, and errors that name file and line.

#![allow(clippy::needless_range_loop)] // index loops over bins read more plainly here

use dem::io::dump::{
    DumpError, ImportOptions, ReadOptions, expand_pattern, parse_dump, parse_dump_with, read_dump,
    read_series, read_series_with,
};
use std::collections::BTreeMap;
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
    // Missing radius column and no radius per type: named at the first atom, with its type.
    let e = err_of(&format!(
        "{head}ITEM: ATOMS id type x y z vx vy vz\n1 1 0 0 0 0 0 0\n"
    ));
    assert!(
        e.contains("bad.dump:10") && e.contains("atom type 1 has no radius"),
        "{e}"
    );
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

/// LIGGGHTS' averaging output: `id type z vx vy vz`, no x, y or radius.
const DEPTH_ONLY: &str = "ITEM: TIMESTEP
10
ITEM: NUMBER OF ATOMS
3
ITEM: BOX BOUNDS pp pp ff
0 0.04
-0.01 0.01
0 0.1
ITEM: ATOMS id type z vx vy vz
1 1 0.003 0.1 0 0
2 2 0.007 0.2 0 0
3 3 0.001 0 0 0
";

fn radii(pairs: &[(u32, f64)]) -> ReadOptions {
    ReadOptions {
        radius_of_type: pairs.iter().copied().collect::<BTreeMap<_, _>>(),
    }
}

#[test]
fn depth_only_dump_reads_with_a_radius_per_type_and_names_missing_axes() {
    let opts = radii(&[(1, 0.001), (2, 0.002), (3, 0.0005)]);
    let f = &parse_dump_with(DEPTH_ONLY, Path::new("avg.dump"), &opts).unwrap()[0];
    assert_eq!(f.has_position, [false, false, true]);
    assert_eq!(f.radius_column, None);
    assert_eq!(f.radius, vec![0.001, 0.002, 0.0005]);
    // Missing axes sit at the box mid-plane; z is the data.
    assert_eq!(f.position[1], [0.02, 0.0, 0.007]);
    let s = f.to_snapshot(&ImportOptions {
        timestep_size: Some(1e-3),
        ..Default::default()
    });
    s.unwrap().validate().unwrap();
    f.require_position(2, "a depth profile").unwrap();
    let e = f
        .require_position(0, "strips along x")
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("avg.dump:1:")
            && e.contains("strips along x")
            && e.contains("`x (or xu, xs)`")
            && e.contains("id type z vx vy vz"),
        "{e}"
    );
    // A type without a radius: named with file and line of its first atom.
    let e = parse_dump_with(
        DEPTH_ONLY,
        Path::new("avg.dump"),
        &radii(&[(1, 0.001), (2, 0.002)]),
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            DumpError::NoRadius {
                line: 12,
                atom_type: 3,
                ..
            }
        ),
        "{e}"
    );
    let m = e.to_string();
    assert!(
        m.starts_with("avg.dump:12:") && m.contains("types with a radius: 1, 2"),
        "{m}"
    );
    // Radii out of range are refused before anything is read.
    let e = parse_dump_with(DEPTH_ONLY, Path::new("avg.dump"), &radii(&[(1, -1.0)])).unwrap_err();
    assert!(e.to_string().contains("1=-1"), "{e}");
    // No position axis at all.
    let e = err_of(&DEPTH_ONLY.replace(" z vx", " vx").replace(" 0.003 ", " "));
    assert!(e.contains("bad.dump:9") && e.contains("a position"), "{e}");
}

#[test]
fn a_radius_column_wins_over_the_radius_per_type() {
    let text = DEPTH_ONLY
        .replace("vz\n", "vz diameter\n")
        .replace("0.1 0 0\n", "0.1 0 0 0.003\n")
        .replace("0.2 0 0\n", "0.2 0 0 0.003\n")
        .replace("0.001 0 0 0\n", "0.001 0 0 0 0.003\n");
    let f = &parse_dump_with(&text, Path::new("d.dump"), &radii(&[(1, 0.009)])).unwrap()[0];
    assert_eq!(f.radius_column.as_deref(), Some("diameter"));
    assert_eq!(f.radius, vec![0.0015; 3]);
}

#[test]
fn forces_are_read_when_present_and_need_all_three_columns() {
    let text = DEPTH_ONLY
        .replace("vz\n", "vz fx fy fz\n")
        .replace("0.1 0 0\n", "0.1 0 0 1 2 3\n")
        .replace("0.2 0 0\n", "0.2 0 0 4 5 6\n")
        .replace("0.001 0 0 0\n", "0.001 0 0 0 -1 -2 -3.5\n");
    let opts = radii(&[(1, 0.001), (2, 0.002), (3, 0.0005)]);
    let f = &parse_dump_with(&text, Path::new("f.dump"), &opts).unwrap()[0];
    assert_eq!(
        f.force.as_deref(),
        Some(&[[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [-1.0, -2.0, -3.5]][..])
    );
    // Without force columns nothing changes.
    let g = &parse_dump_with(DEPTH_ONLY, Path::new("f.dump"), &opts).unwrap()[0];
    assert_eq!(g.force, None);
    let e = parse_dump_with(&text.replace(" fy ", " fq "), Path::new("f.dump"), &opts)
        .unwrap_err()
        .to_string();
    assert!(e.contains("f.dump:9") && e.contains("`fy"), "{e}");
}

fn gzip(bytes: &[u8]) -> Vec<u8> {
    use std::io::Write;
    let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    enc.write_all(bytes).unwrap();
    enc.finish().unwrap()
}

#[test]
fn gzip_dumps_and_series_read_like_the_text_files() {
    let d = tempfile::tempdir().unwrap();
    let src = sample_dir();
    let names = ["flow_767308.dump", "flow_769231.dump", "flow_771154.dump"];
    for n in names {
        let bytes = std::fs::read(src.join(n)).unwrap();
        std::fs::write(d.path().join(format!("{n}.gz")), gzip(&bytes)).unwrap();
    }
    let plain = read_series(&[src.join("flow_*.dump")]).unwrap();
    let packed = read_series(&[d.path().join("flow_*.dump.gz")]).unwrap();
    assert_eq!(packed.len(), 3);
    for (a, b) in plain.iter().zip(&packed) {
        assert_eq!(
            (a.timestep, &a.id, &a.position, &a.radius),
            (b.timestep, &b.id, &b.position, &b.radius)
        );
    }
    // Detected by the magic bytes, not the name; two gzip members read as one text (`cat
    // a.gz b.gz`, as gunzip does).
    let text = DEPTH_ONLY.as_bytes();
    let (head, tail) = text.split_at(40);
    let mut two = gzip(head);
    two.extend(gzip(tail));
    let p = d.path().join("avg.txt");
    std::fs::write(&p, two).unwrap();
    let opts = radii(&[(1, 0.001), (2, 0.002), (3, 0.0005)]);
    let f = read_series_with(std::slice::from_ref(&p), &opts).unwrap();
    assert_eq!(f[0].len(), 3);
    // A broken stream names the file and says it is gzip.
    let mut bad = gzip(text);
    bad.truncate(bad.len() / 2);
    std::fs::write(&p, bad).unwrap();
    let e = read_series_with(std::slice::from_ref(&p), &opts)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("avg.txt") && e.contains("gzip-compressed"),
        "{e}"
    );
}
