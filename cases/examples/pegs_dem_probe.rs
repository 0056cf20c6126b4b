//! Runs a few single-particle DEM trials of the peg case and prints them with the walk's
//! numbers for the same device: `cargo run --release -p segflow-cases --example pegs_dem_probe
//! -- [trials] [length_m] [columns]`.

use cases::pegs::{DemPegCase, DemPegConfig, WalkModel};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let trials: usize = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(8);
    let length: f64 = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(0.208);
    let mut cfg = DemPegConfig::seed_simulation(4e-3);
    cfg.geometry.length = length;
    cfg.columns = args.get(3).and_then(|a| a.parse().ok()).unwrap_or(5);
    let case = DemPegCase::new(cfg).expect("valid case");
    println!(
        "dt = {:.3e} s, t_u = {:.4} s",
        case.dt,
        case.unhindered_time()
    );
    let t0 = std::time::Instant::now();
    let out = case.run(trials, 1).expect("DEM run");
    let wall = t0.elapsed().as_secs_f64();
    for (i, o) in out.iter().enumerate() {
        println!(
            "trial {i}: exit {:?} (scaled {:?}), collisions {}, dy {:.4} m, max z {:.4} m",
            o.exit_time,
            o.exit_time.map(|t| t / case.unhindered_time()),
            o.collisions,
            o.lateral_displacement,
            o.max_height
        );
    }
    let walk = WalkModel::seed_walk(cfg.geometry)
        .unwrap()
        .simulate(20000, 1, 0.1)
        .unwrap();
    println!(
        "walk: mean scaled {:.3}, mean collisions {:.2}; wall time {wall:.1} s for {trials} trials",
        walk.mean_scaled_exit_time, walk.mean_collisions
    );
}
