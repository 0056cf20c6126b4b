//! Steady periodic chute against LIGGGHTS: the 20 d x 10 d x ~20 d cell of the peer set-up
//! (4,374 spheres, 24 degrees), started from the LIGGGHTS steady state `data.t6s`, relaxed
//! under our dynamics, then sampled like the peer's `profile.py` (layers of thickness d from
//! the flat wall; solid fraction by exact sphere-slab intersection of all spheres; mean vx and
//! streamwise temperature <(vx - <vx>)^2> of the flowing spheres by centre layer).
//!
//! ```sh
//! cargo run --release -p segflow-dem --example chute_profile -- [relax_s] [sample_s] [out.csv] [liggghts-cap]
//! ```
//! Defaults: 1 s of relaxation, 2 s of sampling (400 snapshots, one every 385 steps), Coulomb
//! cap on the total tangential force (`liggghts-cap`: on the spring only, as LIGGGHTS).

use dem::setup::chute::{ChuteSetup, chute_builder, chute_data};
use std::fmt::Write as _;

const D: f64 = 0.002;
const NBINS: usize = 40;
const LIGGGHTS: &str = include_str!("data/liggghts_chute_profile.csv");

/// Volume of a sphere of radius r centred at zc between the planes z = a and z = b.
fn slab_volume(zc: f64, r: f64, a: f64, b: f64) -> f64 {
    let lo = (a - zc).clamp(-r, r);
    let hi = (b - zc).clamp(-r, r);
    let prim = |u: f64| std::f64::consts::PI * (r * r * u - u * u * u / 3.0);
    prim(hi) - prim(lo)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let relax: f64 = args.get(1).map_or(Ok(1.0), |a| a.parse())?;
    let sample: f64 = args.get(2).map_or(Ok(2.0), |a| a.parse())?;
    let out = args.get(3).cloned();
    let mut setup = ChuteSetup::default();
    if args.get(4).is_some_and(|a| a == "liggghts-cap") {
        setup.coulomb_cap = dem::CoulombCap::Spring;
    }
    let data = chute_data(1, 1)?;
    let mut sys = chute_builder(&data, &setup)?.build()?;
    let n_relax = (relax / setup.dt).round() as u64;
    let every = 385u64;
    let n_frames = (sample / setup.dt / every as f64).round() as u64;
    let t0 = std::time::Instant::now();
    sys.run(n_relax, &mut [])?;
    eprintln!(
        "relaxed {relax} s ({n_relax} steps) in {:.0} s",
        t0.elapsed().as_secs_f64()
    );
    let area = (data.hi[0] - data.lo[0]) * (data.hi[1] - data.lo[1]);
    let mut phi = [0.0; NBINS];
    let (mut n, mut sx, mut sxx) = ([0.0f64; NBINS], [0.0f64; NBINS], [0.0f64; NBINS]);
    let mut vx_cm = Vec::new();
    for _ in 0..n_frames {
        sys.run(every, &mut [])?;
        let s = sys.snapshot();
        let (mut mv, mut m) = (0.0, 0.0);
        for k in 0..s.len() {
            let z = s.position[k][2];
            let r = s.radius[k];
            let k0 = ((z - r) / D).floor().max(0.0) as usize;
            let k1 = (((z + r) / D).floor() as usize).min(NBINS - 1);
            for (b, p) in phi.iter_mut().enumerate().take(k1 + 1).skip(k0) {
                *p += slab_volume(z, r, b as f64 * D, (b + 1) as f64 * D) / (area * D);
            }
            if !s.is_wall[k] {
                let b = (z / D).floor();
                if b >= 0.0 && (b as usize) < NBINS {
                    let b = b as usize;
                    let vx = s.velocity[k][0];
                    n[b] += 1.0;
                    sx[b] += vx;
                    sxx[b] += vx * vx;
                }
                mv += s.velocity[k][0];
                m += 1.0;
            }
        }
        vx_cm.push(mv / m);
    }
    let nf = n_frames as f64;
    let lig: Vec<Vec<f64>> = LIGGGHTS
        .lines()
        .skip(1)
        .map(|l| {
            l.split(',')
                .map(|v| v.parse().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    let mut csv = String::from("z_over_d,solid_fraction,vx_m_s,granular_temperature\n");
    println!(
        "sampled {sample} s ({n_frames} frames), vx_cm = {:.4} m/s (LIGGGHTS 0.707)",
        vx_cm.iter().sum::<f64>() / vx_cm.len() as f64
    );
    println!("z/d   phi     phi_LIG  vx      vx_LIG   T         T_LIG");
    let (mut e_phi, mut e_vx, mut e_t) = (Vec::new(), Vec::new(), Vec::new());
    for b in 0..NBINS {
        if phi[b] / nf <= 1e-4 && n[b] == 0.0 {
            continue;
        }
        let p = phi[b] / nf;
        let vx = sx[b] / n[b];
        let t = sxx[b] / n[b] - vx * vx;
        writeln!(csv, "{:.1},{p:.5},{vx:.5},{t:.5e}", b as f64 + 0.5)?;
        let l = lig.iter().find(|r| (r[0] - (b as f64 + 0.5)).abs() < 1e-9);
        if let Some(l) = l {
            println!(
                "{:4.1}  {p:.4}  {:.4}   {vx:.4}  {:.4}   {t:.3e} {:.3e}",
                b as f64 + 0.5,
                l[1],
                l[2],
                l[3]
            );
            // bulk layers (1.5 <= z/d <= 19.5) for the summary
            if (1.5..=19.5).contains(&(b as f64 + 0.5)) {
                e_phi.push((p - l[1]) / l[1]);
                e_vx.push((vx - l[2]) / l[2]);
                e_t.push((t - l[3]) / l[3]);
            }
        }
    }
    let stats = |v: &[f64]| {
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        let max = v.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
        (mean, max)
    };
    for (name, v) in [
        ("solid fraction", &e_phi),
        ("vx", &e_vx),
        ("temperature", &e_t),
    ] {
        let (mean, max) = stats(v);
        println!(
            "{name:15}: mean relative difference {:+.1} %, largest {:.1} % (layers 1.5-19.5 d)",
            100.0 * mean,
            100.0 * max
        );
    }
    if let Some(path) = out {
        std::fs::write(path, csv)?;
    }
    eprintln!("total {:.0} s", t0.elapsed().as_secs_f64());
    Ok(())
}
