//! Bad input to the DEM crate's readers is refused with a located message, never with an
//! abort on an allocation sized from the file, a hang, or a state that crashes later.

use dem::io::dump::{DumpError, dump_text, parse_dump};
use dem::setup::chute::{ChuteSetup, chute_builder};
use dem::setup::lammps_data::LammpsData;
use dem::{DemError, System};
use std::path::Path;

const SAMPLE: &str = include_str!("../../tests/data/liggghts_dump/flow_767308.dump");

/// The sample dump cut to its first `n` atoms.
fn small_dump(n: usize) -> String {
    let lines: Vec<&str> = SAMPLE.lines().collect();
    let header = lines
        .iter()
        .position(|l| l.starts_with("ITEM: ATOMS"))
        .unwrap();
    let mut out: Vec<String> = lines[..=header].iter().map(|s| s.to_string()).collect();
    out[3] = n.to_string();
    out.extend(
        lines[header + 1..header + 1 + n]
            .iter()
            .map(|s| s.to_string()),
    );
    out.join("\n") + "\n"
}

#[test]
fn dump_claiming_more_atoms_than_the_file_holds_is_refused_before_allocating() {
    let text = small_dump(5).replacen("\n5\n", "\n999999999999\n", 1);
    let e = parse_dump(&text, Path::new("big.dump")).unwrap_err();
    let m = e.to_string();
    assert!(
        m.starts_with("big.dump:4:") && m.contains("NUMBER OF ATOMS 999999999999"),
        "{m}"
    );
}

#[test]
fn compressed_and_binary_dumps_are_named_as_such() {
    let gz = [0x1f, 0x8b, 8, 0, 0, 0, 0, 0, 0, 3, 1, 2, 3];
    let m = dump_text(&gz, Path::new("flow.dump.gz"))
        .unwrap_err()
        .to_string();
    assert!(m.contains("gzip-compressed") && m.contains("gunzip"), "{m}");
    let mut text = small_dump(3).into_bytes();
    text[40] = 0xff;
    let m = dump_text(&text, Path::new("x.dump"))
        .unwrap_err()
        .to_string();
    assert!(m.starts_with("x.dump:3:") && m.contains("not UTF-8"), "{m}");
}

#[test]
fn a_radius_larger_than_the_box_is_refused() {
    // Found by fuzzing: a radius of 1e12 m made the coarse-graining count periodic images
    // without end.
    let text = small_dump(3);
    let last = text.lines().last().unwrap().to_string();
    let bad = last.replace(" 0.001 ", " 1e12 ");
    assert_ne!(bad, last);
    let text = text.replace(&last, &bad);
    match parse_dump(&text, Path::new("r.dump")) {
        Err(DumpError::Parse { line, message, .. }) => {
            assert_eq!(line, 12);
            assert!(message.contains("larger than the box"), "{message}");
        }
        other => panic!("{other:?}"),
    }
}

const DATA: &str = "title line

3 atoms
1 atom types
0 0.01 xlo xhi
0 0.01 ylo yhi
0 0.01 zlo zhi

Atoms

1 1 0.001 2500 0.001 0.001 0.001
2 1 0.001 2500 0.003 0.001 0.001
3 1 0.001 2500 0.005 0.001 0.001
";

#[test]
fn data_files_refuse_non_finite_values_duplicate_ids_and_never_say_line_0() {
    assert_eq!(LammpsData::parse(DATA, "d").unwrap().atoms.len(), 3);
    let e = LammpsData::parse(&DATA.replace("0.003 0.001", "inf 0.001"), "d").unwrap_err();
    assert!(e.to_string().contains("not a finite number"), "{e}");
    let e = LammpsData::parse(&DATA.replace("0 0.01 xlo", "-inf 0.01 xlo"), "d").unwrap_err();
    assert!(e.to_string().contains("not a finite number"), "{e}");
    let e = LammpsData::parse(&DATA.replace("\n2 1 0.001", "\n1 1 0.001"), "d").unwrap_err();
    assert!(e.to_string().contains("appears twice"), "{e}");
    let e =
        LammpsData::parse(&DATA.replace("0.001 2500 0.005", "1e6 2500 0.005"), "d").unwrap_err();
    assert!(e.to_string().contains("larger than the box"), "{e}");
    assert!(
        matches!(e, DemError::DataFile { line: 13, .. }),
        "the atom's own line: {e:?}"
    );
    // Found by fuzzing: an empty file was reported at line 0.
    match LammpsData::parse("", "empty.data").unwrap_err() {
        DemError::DataFile { line, .. } => assert!(line >= 1),
        other => panic!("{other:?}"),
    }
}

/// The checkpoint of a small chute after a few steps.
fn checkpoint() -> Vec<u8> {
    let data =
        LammpsData::parse(include_str!("../../fuzz/corpus/small.data"), "small.data").unwrap();
    let mut sys = chute_builder(&data, &ChuteSetup::default())
        .unwrap()
        .build()
        .unwrap();
    sys.run(20, &mut []).unwrap();
    sys.checkpoint_bytes()
}

use dem::checkpoint::fnv1a;

/// Re-sums the checksum, as a program writing its own checkpoints would.
fn resum(mut b: Vec<u8>) -> Vec<u8> {
    let end = b.len() - 8;
    let s = fnv1a(&b[20..end]);
    b[end..].copy_from_slice(&s.to_le_bytes());
    b
}

#[test]
fn checkpoint_with_a_valid_checksum_but_impossible_content_is_refused() {
    let good = checkpoint();
    let path = Path::new("c.ckpt");
    let restored = System::from_checkpoint_bytes(&good, path).unwrap();
    assert_eq!(restored.checkpoint_bytes(), good);
    // The material count sits after the box (7 x 3 f64 + 3 flags), dt, skin, overlap limit,
    // reorder interval and six law bytes (the elastic/plastic/Hertz tags take one byte).
    let nm_at = 20 + 24 * 2 + 3 + 24 + 8 * 4 + 1 + 1 + 1 + 1 + 1 + 1;
    let nm = u64::from_le_bytes(good[nm_at..nm_at + 8].try_into().unwrap());
    assert_eq!(nm, 1, "layout of the test");
    // A count whose square overflows the pair table: refused, not an abort.
    let mut b = good.clone();
    b[nm_at..nm_at + 8].copy_from_slice(&(1u64 << 33).to_le_bytes());
    let e = System::from_checkpoint_bytes(&resum(b), path).unwrap_err();
    assert!(matches!(e, DemError::BadCheckpoint { .. }), "{e}");
    // A time step of NaN (the f64 after the box and gravity).
    let mut b = good.clone();
    let dt_at = 20 + 24 * 2 + 3 + 24;
    b[dt_at..dt_at + 8].copy_from_slice(&f64::NAN.to_le_bytes());
    let e = System::from_checkpoint_bytes(&resum(b), path).unwrap_err();
    assert!(e.to_string().contains("time step"), "{e}");
}
