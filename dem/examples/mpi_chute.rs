//! The benchmark chute (the LIGGGHTS `bench_chute.in` cell tiled 2 x 2: 17,496 spheres) on
//! MPI ranks, with where each rank's time went (docs/performance.md, "MPI"):
//!
//! ```text
//! cargo build --release -p segflow-dem --features mpi --example mpi_chute
//! mpirun --oversubscribe -np 2 -x RAYON_NUM_THREADS=1 target/release/examples/mpi_chute 2000
//! RAYON_NUM_THREADS=2 target/release/examples/mpi_chute 2000 serial   # the thread team alone
//! ```
//!
//! Arguments: steps (default 2000), then `serial` for the plain engine on the rayon pool, and
//! `tile NX NY` for another tiling.

use dem::parallel::{Comm, Decomposed, MpiComm};
use dem::setup::chute::{ChuteSetup, chute_builder, chute_data};
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let steps: u64 = args.first().map_or(2000, |s| s.parse().expect("steps"));
    let serial = args.iter().any(|a| a == "serial");
    let (nx, ny) = match args.iter().position(|a| a == "tile") {
        Some(i) => (args[i + 1].parse().unwrap(), args[i + 2].parse().unwrap()),
        None => (2, 2),
    };
    let data = chute_data(nx, ny).unwrap();
    let mut b = chute_builder(&data, &ChuteSetup::default()).unwrap();
    b.reorder_interval(0);
    let global = b.build().unwrap();
    let n = global.particles().len();
    if serial {
        let mut s = global;
        let t0 = Instant::now();
        s.run(steps, &mut []).unwrap();
        let wall = t0.elapsed().as_secs_f64();
        println!(
            "serial engine, {} threads: {n} spheres, {steps} steps in {wall:.3} s: {:.1} us/step, \
             {:.3e} sphere-steps/s",
            rayon::current_num_threads(),
            wall / steps as f64 * 1e6,
            n as f64 * steps as f64 / wall
        );
        return;
    }
    let comm = MpiComm::init().unwrap();
    let mut d = Decomposed::new(global, &comm, None).unwrap();
    comm.barrier();
    let t0 = Instant::now();
    d.run(steps).unwrap();
    comm.barrier();
    let wall = t0.elapsed().as_secs_f64();
    let t = d.timings();
    let us = |x: std::time::Duration| x.as_secs_f64() / steps as f64 * 1e6;
    let mine = vec![
        d.owned_count() as u64,
        d.ghost_count() as u64,
        us(t.compute).to_bits(),
        us(t.halo).to_bits(),
        us(t.reduce).to_bits(),
        us(t.rebuild).to_bits(),
        t.halo_words / steps,
        t.rebuilds,
    ];
    if let Some(all) = comm.gather(mine) {
        println!(
            "{} ranks (grid {:?}), {} threads each: {n} spheres, {steps} steps in {wall:.3} s: \
             {:.1} us/step, {:.3e} sphere-steps/s",
            comm.size(),
            d.layout().grid.dims,
            rayon::current_num_threads(),
            wall / steps as f64 * 1e6,
            n as f64 * steps as f64 / wall
        );
        println!(
            "rank  owned  ghosts  compute_us  halo_us  reduce_us  rebuild_us  halo_words/step  rebuilds"
        );
        for (r, w) in all.iter().enumerate() {
            let f = |k: usize| f64::from_bits(w[k]);
            println!(
                "{r:>4}  {:>5}  {:>6}  {:>10.1}  {:>7.1}  {:>9.1}  {:>10.1}  {:>15}  {:>8}",
                w[0],
                w[1],
                f(2),
                f(3),
                f(4),
                f(5),
                w[6],
                w[7]
            );
        }
    }
}
