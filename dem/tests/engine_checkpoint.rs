//! Checkpoint and restart: a run stopped and resumed from a checkpoint is bitwise identical
//! to an uninterrupted one; damaged checkpoints are refused with a clear error.

use dem::setup::chute::{ChuteSetup, chute_builder, chute_data};
use dem::{CheckpointWriter, DemError, System};

#[test]
fn restart_is_bitwise_identical() {
    let data = chute_data(1, 1).unwrap();
    let mut b = chute_builder(&data, &ChuteSetup::default()).unwrap();
    b.reorder_interval(3);
    let mut a = b.build().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("chute.ckpt");
    a.run(150, &mut []).unwrap();
    a.write_checkpoint(&path).unwrap();
    a.run(250, &mut []).unwrap();
    let mut r = System::read_checkpoint(&path).unwrap();
    assert_eq!(r.step_count(), 150);
    r.run(250, &mut []).unwrap();
    assert_eq!(r.step_count(), a.step_count());
    assert!(
        r.checkpoint_bytes() == a.checkpoint_bytes(),
        "resumed run differs from the uninterrupted one"
    );
    assert_eq!(r.snapshot(), a.snapshot());
    assert_eq!(r.energy(), a.energy());
}

#[test]
fn checkpoint_writer_observer_and_damaged_files() {
    let data = chute_data(1, 1).unwrap();
    let mut sys = chute_builder(&data, &ChuteSetup::default())
        .unwrap()
        .build()
        .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.ckpt");
    let mut w = CheckpointWriter {
        interval: 20,
        path: path.clone(),
    };
    sys.run(50, &mut [&mut w]).unwrap();
    let back = System::read_checkpoint(&path).unwrap();
    assert_eq!(back.step_count(), 40);
    // no temporary file is left behind
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    let bytes = std::fs::read(&path).unwrap();
    let bad = dir.path().join("bad.ckpt");
    std::fs::write(&bad, &bytes[..bytes.len() / 2]).unwrap();
    assert!(matches!(
        System::read_checkpoint(&bad),
        Err(DemError::BadCheckpoint { .. })
    ));
    let mut flipped = bytes.clone();
    flipped[1000] ^= 1;
    std::fs::write(&bad, &flipped).unwrap();
    let e = System::read_checkpoint(&bad).unwrap_err();
    assert!(e.to_string().contains("checksum"), "{e}");
    std::fs::write(&bad, b"not a checkpoint at all, really not").unwrap();
    assert!(
        System::read_checkpoint(&bad)
            .unwrap_err()
            .to_string()
            .contains("magic")
    );
}
