//! The analysis across replicas: each replica's shape over the second half of its run (the
//! late window, after the initial random placement has relaxed), then the mean and the
//! standard error across replicas; the mean shape against time (`asphericity.csv`).

use super::case::DropletCase;
use super::record::DropletRecorder;
use serde::Serialize;
use std::fmt::Write as _;

/// Mean and standard error across replicas (`sem` 0 for one replica).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Estimate {
    /// Mean.
    pub mean: f64,
    /// Standard error of the mean (NaN for one replica).
    pub sem: f64,
}

fn estimate(x: &[f64]) -> Estimate {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let sem = if x.len() > 1 {
        (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt()
    } else {
        f64::NAN
    };
    Estimate { mean, sem }
}

/// One replica's late-window means.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplicaShape {
    /// Replica.
    pub replica: usize,
    /// Seed.
    pub seed: u64,
    /// `kappa^2` at t = 0.
    pub kappa2_initial: f64,
    /// Mean `kappa^2` over the late window.
    pub kappa2: f64,
    /// Mean `b / rg^2` over the late window.
    pub asphericity_rel: f64,
    /// Mean cubic descriptor over the late window.
    pub cubic: f64,
    /// Mean radius of gyration over the late window [r_c].
    pub rg: f64,
    /// Mean stabiliser distance from the droplet centre over the late window [R].
    pub stabiliser_distance: f64,
    /// Mean kinetic temperature over the late window.
    pub kt: f64,
}

/// The result of a droplet run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DropletSummary {
    /// Case name.
    pub name: String,
    /// Beads per replica.
    pub beads: usize,
    /// Box edge [r_c].
    pub box_edge: f64,
    /// Initial droplet radius [r_c].
    pub radius: f64,
    /// Stabiliser charge.
    pub charge: f64,
    /// Replicas.
    pub replicas: usize,
    /// Simulated time per replica.
    pub duration: f64,
    /// Steps per replica.
    pub steps: u64,
    /// Start of the late window.
    pub window_from: f64,
    /// Per replica.
    pub per_replica: Vec<ReplicaShape>,
    /// `kappa^2` across replicas.
    pub kappa2: Estimate,
    /// `b / rg^2` across replicas.
    pub asphericity_rel: Estimate,
    /// Cubic descriptor across replicas.
    pub cubic: Estimate,
    /// Radius of gyration across replicas.
    pub rg: Estimate,
    /// Stabiliser distance across replicas [R].
    pub stabiliser_distance: Estimate,
    /// Kinetic temperature across replicas.
    pub kt: Estimate,
}

/// The analysis.
pub fn analyse(case: &DropletCase, recs: &[DropletRecorder]) -> DropletSummary {
    let window_from = 0.5 * case.duration;
    let per_replica: Vec<ReplicaShape> = recs
        .iter()
        .map(|r| {
            let late: Vec<_> = r.shapes.iter().filter(|s| s.t >= window_from).collect();
            let m = |f: &dyn Fn(&super::record::Shape) -> f64| {
                late.iter().map(|s| f(s)).sum::<f64>() / late.len().max(1) as f64
            };
            ReplicaShape {
                replica: r.replica,
                seed: r.seed,
                kappa2_initial: r.shapes.first().map_or(f64::NAN, |s| s.kappa2),
                kappa2: m(&|s| s.kappa2),
                asphericity_rel: m(&|s| s.asphericity / (s.rg * s.rg)),
                cubic: m(&|s| s.cubic),
                rg: m(&|s| s.rg),
                stabiliser_distance: m(&|s| s.stabiliser_distance),
                kt: m(&|s| s.kt),
            }
        })
        .collect();
    let across =
        |f: &dyn Fn(&ReplicaShape) -> f64| estimate(&per_replica.iter().map(f).collect::<Vec<_>>());
    DropletSummary {
        name: case.name.clone(),
        beads: case.beads(),
        box_edge: case.box_edge,
        radius: case.radius,
        charge: case.charge,
        replicas: recs.len(),
        duration: case.duration,
        steps: case.steps(),
        window_from,
        kappa2: across(&|r| r.kappa2),
        asphericity_rel: across(&|r| r.asphericity_rel),
        cubic: across(&|r| r.cubic),
        rg: across(&|r| r.rg),
        stabiliser_distance: across(&|r| r.stabiliser_distance),
        kt: across(&|r| r.kt),
        per_replica,
    }
}

/// `asphericity.csv`: per sample time, the mean and standard error across replicas of
/// `kappa2`, `b / rg^2` and the cubic descriptor, and the mean `rg`.
pub fn asphericity_csv(recs: &[DropletRecorder]) -> String {
    let mut s = String::from(
        "t,kappa2_mean,kappa2_sem,asphericity_rel_mean,asphericity_rel_sem,cubic_mean,cubic_sem,\
         rg_mean_rc,replicas\n",
    );
    let n = recs.iter().map(|r| r.shapes.len()).min().unwrap_or(0);
    for i in 0..n {
        let col = |f: &dyn Fn(&super::record::Shape) -> f64| {
            estimate(&recs.iter().map(|r| f(&r.shapes[i])).collect::<Vec<_>>())
        };
        let k = col(&|x| x.kappa2);
        let b = col(&|x| x.asphericity / (x.rg * x.rg));
        let c = col(&|x| x.cubic);
        let rg = col(&|x| x.rg);
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{}",
            recs[0].shapes[i].t,
            k.mean,
            k.sem,
            b.mean,
            b.sem,
            c.mean,
            c.sem,
            rg.mean,
            recs.len()
        );
    }
    s
}

fn pm(e: &Estimate) -> String {
    if e.sem.is_finite() {
        format!("{:.4} +- {:.4}", e.mean, e.sem)
    } else {
        format!("{:.4}", e.mean)
    }
}

/// The summary in words.
pub fn summary_text(s: &DropletSummary) -> String {
    let mut t = String::new();
    let _ = writeln!(
        t,
        "droplet `{}`: {} beads in a periodic box of edge {:.2} r_c, droplet radius {:.2} r_c, \
         stabiliser charge {}",
        s.name, s.beads, s.box_edge, s.radius, s.charge
    );
    let _ = writeln!(
        t,
        "{} replica(s) of t = {} ({} steps); shape over t >= {} (mean +- standard error across \
         replicas):",
        s.replicas, s.duration, s.steps, s.window_from
    );
    let _ = writeln!(t, "  kappa^2 (relative shape anisotropy) {}", pm(&s.kappa2));
    let _ = writeln!(
        t,
        "  asphericity b / rg^2                {}",
        pm(&s.asphericity_rel)
    );
    let _ = writeln!(t, "  cubic descriptor                    {}", pm(&s.cubic));
    let _ = writeln!(t, "  radius of gyration [r_c]            {}", pm(&s.rg));
    let _ = writeln!(
        t,
        "  stabiliser distance [R]             {}",
        pm(&s.stabiliser_distance)
    );
    let _ = writeln!(t, "  kinetic temperature [k_B T]         {}", pm(&s.kt));
    t
}
