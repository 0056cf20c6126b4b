//! Removing particles from a running system: the other particles keep their ids and state,
//! the run stays bitwise independent of the thread count, and a checkpoint taken after a
//! removal restores to the same state (and the same continuation).

use dem::System;
use dem::setup::chute::{ChuteSetup, chute_builder, chute_data};

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

/// Every 5th free particle and every 11th wall particle, by stable id.
fn victims(sys: &System) -> Vec<u64> {
    let p = sys.particles();
    let mut ids: Vec<u64> = (0..p.len())
        .filter(|&k| {
            let id = p.id[k];
            if p.is_wall(k) {
                id % 11 == 3
            } else {
                id % 5 == 1
            }
        })
        .map(|k| p.id[k])
        .collect();
    ids.sort_unstable();
    ids
}

/// 200 steps, the removal, 300 steps: the final checkpoint bytes.
fn run_with_removal(threads: usize) -> (Vec<u8>, Vec<u8>) {
    in_pool(threads, || {
        let data = chute_data(1, 1).unwrap();
        let mut b = chute_builder(&data, &ChuteSetup::default()).unwrap();
        b.reorder_interval(2);
        let mut sys = b.build().unwrap();
        sys.run(200, &mut []).unwrap();
        let ids = victims(&sys);
        sys.remove_particles(&ids).unwrap();
        let after_removal = sys.checkpoint_bytes();
        sys.run(300, &mut []).unwrap();
        assert_eq!(sys.step_threads(), threads, "the step runs on every thread");
        (after_removal, sys.checkpoint_bytes())
    })
}

#[test]
fn removal_keeps_ids_and_state_of_the_others() {
    let data = chute_data(1, 1).unwrap();
    let mut sys = chute_builder(&data, &ChuteSetup::default())
        .unwrap()
        .build()
        .unwrap();
    sys.run(100, &mut []).unwrap();
    let before = sys.snapshot();
    let e_before = sys.energy();
    let ids = victims(&sys);
    assert!(ids.len() > 10);
    sys.remove_particles(&ids).unwrap();
    let after = sys.snapshot();
    assert_eq!(after.id.len(), before.id.len() - ids.len());
    assert_eq!(sys.particles().len(), after.id.len());
    assert_eq!(sys.id_count(), before.id.len());
    let mut a = 0;
    for (b, &id) in before.id.iter().enumerate() {
        if ids.binary_search(&id).is_ok() {
            assert!(!sys.contains(id));
            continue;
        }
        assert!(sys.contains(id));
        assert_eq!(after.id[a], id);
        assert_eq!(after.position[a], before.position[b]);
        assert_eq!(after.velocity[a], before.velocity[b]);
        assert_eq!(sys.particles().id[sys.index_of(id)], id);
        a += 1;
    }
    // the energy the removed particles carried leaves the budget: no jump in `dissipated`
    let e_after = sys.energy();
    assert!(
        (e_after.dissipated - e_before.dissipated).abs()
            <= 1e-9 * e_before.kinetic.abs().max(e_before.potential.abs()),
        "dissipated jumped from {} to {}",
        e_before.dissipated,
        e_after.dissipated
    );
    // no pair in the list refers to a removed particle: the run goes on
    sys.run(200, &mut []).unwrap();
    // a removed or never issued id is refused and changes nothing
    let bytes = sys.checkpoint_bytes();
    let e = sys.remove_particles(&[ids[0]]).unwrap_err().to_string();
    assert!(e.contains("remove_particles id"), "{e}");
    let e = sys
        .remove_particles(&[u64::MAX / 4])
        .unwrap_err()
        .to_string();
    assert!(e.contains("ids issued"), "{e}");
    assert!(sys.checkpoint_bytes() == bytes);
    // removing every particle is refused
    let all: Vec<u64> = sys.particles().id.clone();
    assert!(sys.remove_particles(&all).is_err());
    assert!(sys.checkpoint_bytes() == bytes);
}

#[test]
fn removal_is_bitwise_identical_for_one_and_two_threads() {
    let (r1, one) = run_with_removal(1);
    let (r2, two) = run_with_removal(2);
    assert!(r1 == r2, "state right after the removal differs");
    assert!(one == two, "state 300 steps after the removal differs");
}

#[test]
fn checkpoint_after_removal_round_trips() {
    let data = chute_data(1, 1).unwrap();
    let mut a = chute_builder(&data, &ChuteSetup::default())
        .unwrap()
        .build()
        .unwrap();
    a.run(150, &mut []).unwrap();
    let ids = victims(&a);
    a.remove_particles(&ids).unwrap();
    a.run(50, &mut []).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("removed.ckp");
    a.write_checkpoint(&path).unwrap();
    let mut r = System::read_checkpoint(&path).unwrap();
    assert!(r.checkpoint_bytes() == a.checkpoint_bytes());
    assert_eq!(r.id_count(), a.id_count());
    assert!(!r.contains(ids[0]));
    // a second removal after the restore, then both go on: still identical
    for s in [&mut a, &mut r] {
        let more: Vec<u64> = s
            .particles()
            .id
            .iter()
            .copied()
            .filter(|id| id % 13 == 2)
            .filter(|&id| !s.particles().is_wall(s.index_of(id)))
            .collect();
        s.remove_particles(&more).unwrap();
        s.run(200, &mut []).unwrap();
    }
    assert!(
        r.checkpoint_bytes() == a.checkpoint_bytes(),
        "the resumed run differs from the uninterrupted one"
    );
}
