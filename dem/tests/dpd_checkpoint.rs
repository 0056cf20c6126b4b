//! DPD checkpoint: running 2n steps equals running n, checkpointing, restoring and running n,
//! bitwise; damaged checkpoints are refused with the file named.

use dem::dpd::{Coulomb, DpdBuilder, DpdSystem};
use std::path::Path;

/// Three bead types, unlike repulsions, eight charged beads, 6^3 box at density 3, with the
/// temperature guard on a short window so that its running state is part of the checkpoint.
fn mixture() -> DpdSystem {
    let mut b = DpdBuilder::new([6.0, 6.0, 6.0]);
    let drop = b.bead_type("droplet");
    let solv = b.bead_type("solvent");
    let stab = b.bead_type("stabiliser");
    b.repulsion(drop, drop, 25.0)
        .repulsion(solv, solv, 25.0)
        .repulsion(drop, solv, 40.0)
        .repulsion(stab, stab, 25.0)
        .repulsion(stab, drop, 25.0)
        .repulsion(stab, solv, 25.0)
        .seed(7)
        .temperature_guard(Some(dem::dpd::TemperatureGuard {
            tolerance: 0.5,
            window: 30,
            skip: 1,
        }))
        .coulomb(Coulomb::screened(5.0, 1.0, 2.9));
    b.fill_random(320, drop);
    b.fill_random(320, solv);
    for k in 0..8 {
        let c = [
            1.5 + 3.0 * (k & 1) as f64,
            1.5 + 3.0 * ((k >> 1) & 1) as f64,
            1.5 + 3.0 * ((k >> 2) & 1) as f64,
        ];
        b.add_charged_bead(c, stab, 1.0);
    }
    b.build().unwrap()
}

fn same(a: &DpdSystem, b: &DpdSystem) {
    assert_eq!(a.steps(), b.steps());
    assert_eq!(a.time().to_bits(), b.time().to_bits());
    for i in 0..a.len() {
        for k in 0..3 {
            assert_eq!(
                a.positions()[i][k].to_bits(),
                b.positions()[i][k].to_bits(),
                "bead {i}"
            );
            assert_eq!(
                a.velocities()[i][k].to_bits(),
                b.velocities()[i][k].to_bits(),
                "bead {i}"
            );
            assert_eq!(
                a.forces()[i][k].to_bits(),
                b.forces()[i][k].to_bits(),
                "bead {i}"
            );
        }
    }
    assert_eq!(a.pressure().to_bits(), b.pressure().to_bits());
    assert_eq!(
        a.potential_energy().to_bits(),
        b.potential_energy().to_bits()
    );
}

#[test]
fn restart_is_bitwise_identical() {
    let n = 45; // the guard window (30) is half full at the checkpoint
    let mut straight = mixture();
    straight.run(2 * n).unwrap();

    let mut first = mixture();
    first.run(n).unwrap();
    let bytes = first.checkpoint_bytes();
    let mut resumed = DpdSystem::from_checkpoint_bytes(&bytes, Path::new("x.ckp")).unwrap();
    same(&first, &resumed);
    resumed.run(n).unwrap();
    same(&straight, &resumed);
    // the run is not trivially static
    assert!(straight.positions()[0] != mixture().positions()[0]);
}

#[test]
fn checkpoint_round_trips_through_a_file() {
    let mut s = mixture();
    s.run(5).unwrap();
    let dir = std::env::temp_dir().join(format!("dpd-ckp-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("state.ckp");
    s.write_checkpoint(&p).unwrap();
    let r = DpdSystem::from_checkpoint_bytes(&std::fs::read(&p).unwrap(), &p).unwrap();
    same(&s, &r);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn damaged_checkpoints_are_refused_naming_the_file() {
    let s = mixture();
    let good = s.checkpoint_bytes();
    let p = Path::new("run/state.ckp");
    let err = |b: &[u8]| {
        DpdSystem::from_checkpoint_bytes(b, p)
            .unwrap_err()
            .to_string()
    };
    let mut flipped = good.clone();
    flipped[100] ^= 1;
    let e = err(&flipped);
    assert!(e.contains("run/state.ckp") && e.contains("checksum"), "{e}");
    let e = err(&good[..good.len() / 2]);
    assert!(e.contains("run/state.ckp"), "{e}");
    let mut magic = good.clone();
    magic[0] = b'X';
    assert!(err(&magic).contains("magic"));
    let mut version = good.clone();
    version[16] = 9;
    assert!(err(&version).contains("version 9"));
    assert!(err(&[]).contains("run/state.ckp"));
}
