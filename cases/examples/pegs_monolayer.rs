//! Binary monolayer in the peg array (seed Figs. 58-60): mean streamwise velocity of 2 and 4 mm
//! spheres and the extent of separation E_s for several loadings.
//! `cargo run --release -p segflow-cases --example pegs_monolayer -- [duration_s] [counts...]`
//! (default 3 s, 6 12 24 36 pairs in a 108 mm x 31.2 mm periodic box).

use cases::pegs::monolayer::{MonolayerConfig, run_monolayer};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let duration: f64 = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(3.0);
    let mut counts: Vec<usize> = args.iter().skip(2).filter_map(|a| a.parse().ok()).collect();
    if counts.is_empty() {
        counts = vec![6, 12, 24, 36];
    }
    println!("pairs  coverage  V_small (m/s)  V_large (m/s)  ratio  E_s (t = 30 s, L = 0.679 m)");
    for n in counts {
        let mut cfg = MonolayerConfig::seed(n);
        cfg.duration = duration;
        let r = run_monolayer(&cfg).expect("monolayer run");
        println!(
            "{n:>5}  {:>8.3}  {:>13.4}  {:>13.4}  {:>5.2}  {:.3}",
            r.area_coverage,
            r.steady_velocity_small,
            r.steady_velocity_large,
            r.steady_velocity_small / r.steady_velocity_large,
            r.extent_of_separation
        );
        let last = r.samples.last().expect("samples");
        let spread = |x: &[f64]| {
            let m = x.iter().sum::<f64>() / x.len() as f64;
            (
                m,
                (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / x.len() as f64).sqrt(),
            )
        };
        let (ms, ss) = spread(&last.x_small);
        let (ml, sl) = spread(&last.x_large);
        println!(
            "       at t = {:.2} s: small x = {ms:.3} +- {ss:.3} m, large x = {ml:.3} +- {sl:.3} m",
            last.time
        );
    }
}
