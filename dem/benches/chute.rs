#![allow(missing_docs)] // criterion_group!/criterion_main! generate undocumented functions
//! Criterion benchmark `dem::chute`: the peer benchmark chute (17,496 spheres, see
//! `segflow bench dem`), throughput in particle-steps (elements = particles x steps).
//! Runs on the global rayon pool (all cores; `RAYON_NUM_THREADS=1` for one thread).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use dem::setup::chute::{ChuteSetup, chute_builder, chute_data};

/// Steps per benchmark iteration.
const STEPS: u64 = 100;

fn chute(c: &mut Criterion) {
    let data = chute_data(2, 2).expect("embedded chute state");
    let mut sys = chute_builder(&data, &ChuteSetup::default())
        .expect("chute set-up")
        .build()
        .expect("chute system");
    // untimed warm-up: rebuilds the contact history, as in the peer deck
    sys.run(2_000, &mut []).expect("warm-up");
    let mut g = c.benchmark_group("dem");
    g.throughput(Throughput::Elements(sys.particles().len() as u64 * STEPS));
    g.sample_size(10);
    g.bench_function("chute", |b| {
        b.iter(|| sys.run(STEPS, &mut []).expect("chute steps"))
    });
    g.finish();
}

criterion_group!(benches, chute);
criterion_main!(benches);
