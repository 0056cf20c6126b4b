//! `segflow bench dem`: DEM throughput on the peer benchmark chute.
//!
//! The same periodic chute as the LIGGGHTS deck `bench_chute.in`: the embedded steady state
//! `data.t6s` tiled 2 x 2 (17,496 spheres, 648 of them the frozen base), `hertz_restitution`
//! e = 0.5, mu = 0.5, E = 5 MPa, nu = 0.3, dt = 1.3e-5 s, skin 1 mm, flat walls at z = 0 and
//! z = 0.2 m. Untimed warm-up (default 2,000 steps, rebuilds the contact history), then the
//! timed steps (default 20,000); reported as particle-steps per second (frozen base counted,
//! as in LIGGGHTS' figure), on 1 thread and on all threads. `--tile 16` is a 1.1 million
//! sphere chute. `--system demo` steps the small system of `segflow demo` instead (the
//! embedded demo case after its placement and settling, 1,622 spheres with wall spheres as
//! base, no observers), so the per-particle rate of a small system is one command. The memory
//! the engine holds ([`dem::MemoryUse`], by part and per sphere) and the peak resident set of
//! the process are reported beside the speed.

use crate::cli::UsageError;
use crate::cli::output::{print_json, table};
use anyhow::Context;
use clap::{Args, ValueEnum};
use dem::setup::chute::{ChuteSetup, chute_builder, chute_data};
use serde::Serialize;
use std::time::Instant;

/// Arguments of `segflow bench dem`.
#[derive(Debug, Args)]
pub struct DemBenchArgs {
    /// Timed steps (the peer benchmark uses 20000; use e.g. 1000 for a quick run).
    #[arg(long, default_value_t = 20_000)]
    pub steps: u64,
    /// Untimed warm-up steps before the timed ones.
    #[arg(long, default_value_t = 2_000)]
    pub warmup: u64,
    /// Tiling of the 20 d x 10 d chute cell along x and y (2 = the 17,496-sphere benchmark).
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u64).range(1..=16))]
    pub tile: u64,
    /// Which system to step: the peer benchmark chute (tiled by --tile) or the small chute of
    /// `segflow demo` (its start state after placement and settling; --tile must stay 2).
    #[arg(long, value_enum, default_value_t = BenchSystem::Chute)]
    pub system: BenchSystem,
    /// Verlet skin [m] instead of the system's own (the benchmark chute: 1 mm, as the peer
    /// deck; the demo: half the smallest radius, 0.5 mm).
    #[arg(long)]
    pub skin: Option<f64>,
    /// Least work (pairs plus free spheres) per thread of a step instead of the engine's
    /// default parallel grain (smaller: small systems use more threads).
    #[arg(long)]
    pub grain: Option<usize>,
    /// Weight of a pair in contact in the split into thread ranges instead of the engine's
    /// default (0: pairs plus particles only).
    #[arg(long)]
    pub contact_weight: Option<f64>,
    /// Thread counts to run (the global `--threads 1,2`; default: 1 and all cores).
    #[arg(skip)]
    pub threads: Vec<usize>,
    /// One JSON document on stdout instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// The system `segflow bench dem` steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BenchSystem {
    /// The peer benchmark chute (`bench_chute.in`), tiled by `--tile`.
    Chute,
    /// The demo case's periodic chute after placement and settling (1,622 spheres).
    Demo,
}

/// The demo case's system at the start of its flow (placement and settling done).
fn demo_system() -> anyhow::Result<dem::System> {
    let case = crate::chute::parse_case(
        crate::chute::DEMO_TOML,
        std::path::Path::new("<embedded demo.toml>"),
    )?;
    let (sys, _) =
        crate::chute::build::build_chute(&case, |_| {}).context("building the demo chute")?;
    Ok(sys)
}

/// One timed run.
#[derive(Debug, Serialize)]
pub struct DemBenchRun {
    /// The system stepped (`chute` or `demo`).
    pub system: String,
    /// rayon threads.
    pub threads: usize,
    /// Threads the steps actually ran on (fewer than `threads` for a small system: the
    /// engine's parallel grain).
    pub step_threads: usize,
    /// Spheres (free and frozen base).
    pub particles: usize,
    /// Timed steps.
    pub steps: u64,
    /// Wall time of the timed steps [s].
    pub seconds: f64,
    /// particles x steps / seconds.
    pub particle_steps_per_s: f64,
    /// Neighbour-list builds during the timed steps.
    pub neighbour_builds: u64,
    /// Centre-of-mass streamwise velocity of the flowing spheres at the end [m/s].
    pub vx_cm: f64,
    /// CPU time (user + system) of the process during the timed steps [s] (Linux; NaN
    /// elsewhere).
    pub cpu_seconds: f64,
    /// `cpu_seconds / (threads x seconds)`: below ~0.95 the run did not get its cores (a
    /// busy machine), and the figure underestimates the engine.
    pub cpu_efficiency: f64,
    /// FNV-1a digest (hex) of the bits of every sphere's position, velocity and angular
    /// velocity at the end, in stable-id order: equal digests mean bitwise equal final
    /// states, so a change to the engine that must not change results can be checked with
    /// it, and runs on different thread counts must print the same digest.
    pub state_digest: String,
    /// Heap bytes the engine holds at the end, by part.
    pub memory: dem::MemoryUse,
    /// `memory.total() / particles` [bytes].
    pub bytes_per_sphere: f64,
    /// Peak resident set of the process so far (VmHWM of /proc/self/status; includes the
    /// program, the embedded and tiled start state and the allocator's overhead) [bytes];
    /// `None` where the system does not tell.
    pub peak_rss_bytes: Option<u64>,
    /// Wall time per stage of the timed steps (list build and, per team thread, the step
    /// loop's passes and barrier waits) [s].
    pub stages: dem::StageTimes,
}

/// Peak resident set size of this process [bytes] (Linux `VmHWM`).
fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// FNV-1a (64 bit) over the bits of the final state in stable-id order.
fn state_digest(sys: &dem::System) -> String {
    let s = sys.snapshot();
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |x: f64| {
        for b in x.to_bits().to_le_bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    };
    eat(s.time);
    for k in 0..s.id.len() {
        for v in [&s.position[k], &s.velocity[k], &s.angular_velocity[k]] {
            v.iter().for_each(|&c| eat(c));
        }
    }
    format!("{h:016x}")
}

/// User + system CPU time of this process [s], from /proc/self/stat (USER_HZ = 100).
fn process_cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return f64::NAN;
    };
    // fields after the parenthesised command name; utime and stime are fields 14 and 15
    let Some(rest) = stat.rsplit_once(')').map(|(_, r)| r) else {
        return f64::NAN;
    };
    let f: Vec<&str> = rest.split_whitespace().collect();
    match (
        f.get(11).and_then(|v| v.parse::<f64>().ok()),
        f.get(12).and_then(|v| v.parse::<f64>().ok()),
    ) {
        (Some(u), Some(s)) => (u + s) / 100.0,
        _ => f64::NAN,
    }
}

/// Runs `segflow bench dem`.
pub fn run(args: DemBenchArgs) -> anyhow::Result<()> {
    if args.steps == 0 {
        return Err(UsageError("--steps must be >= 1".into()).into());
    }
    let all = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut threads = args.threads.clone();
    if threads.is_empty() {
        threads.push(1);
        if all > 1 {
            threads.push(all);
        }
    }
    if threads.contains(&0) {
        return Err(UsageError("--threads must be >= 1".into()).into());
    }
    if args.system == BenchSystem::Demo && args.tile != 2 {
        return Err(UsageError("--tile applies to --system chute only".into()).into());
    }
    let data = chute_data(args.tile as usize, args.tile as usize)
        .context("reading the embedded chute state")?;
    let mut runs = Vec::new();
    for &t in &threads {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()
            .context("building the thread pool")?;
        let r = pool.install(|| -> anyhow::Result<DemBenchRun> {
            let mut sys = match args.system {
                BenchSystem::Chute => chute_builder(&data, &ChuteSetup::default())?
                    .build()
                    .context("building the chute")?,
                BenchSystem::Demo => demo_system()?,
            };
            if let Some(skin) = args.skin {
                sys.set_skin(skin).context("--skin")?;
            }
            if let Some(w) = args.contact_weight {
                sys.set_contact_weight(w);
            }
            if let Some(grain) = args.grain {
                sys.set_parallel_grain(grain);
            }
            sys.run(args.warmup, &mut []).context("warm-up")?;
            sys.reset_stage_times();
            let b0 = sys.neighbour_builds();
            let c0 = process_cpu_seconds();
            let t0 = Instant::now();
            sys.run(args.steps, &mut []).context("timed run")?;
            let seconds = t0.elapsed().as_secs_f64();
            let cpu_seconds = process_cpu_seconds() - c0;
            let p = sys.particles();
            let (mut mv, mut m) = (0.0, 0.0);
            for k in 0..p.len() {
                if !p.is_wall(k) {
                    mv += p.mass[k] * p.velocity[k].x;
                    m += p.mass[k];
                }
            }
            let memory = sys.memory();
            Ok(DemBenchRun {
                system: format!("{:?}", args.system).to_lowercase(),
                threads: t,
                step_threads: sys.step_threads(),
                particles: p.len(),
                steps: args.steps,
                seconds,
                particle_steps_per_s: p.len() as f64 * args.steps as f64 / seconds,
                neighbour_builds: sys.neighbour_builds() - b0,
                vx_cm: mv / m,
                cpu_seconds,
                cpu_efficiency: cpu_seconds / (t as f64 * seconds),
                state_digest: state_digest(&sys),
                memory,
                bytes_per_sphere: memory.per_particle(p.len()),
                peak_rss_bytes: peak_rss_bytes(),
                stages: sys.stage_times().clone(),
            })
        })?;
        runs.push(r);
    }
    if args.json {
        print_json(&runs)?;
    } else {
        let mut rows = vec![vec![
            "threads".to_string(),
            "particles".into(),
            "steps".into(),
            "seconds".into(),
            "particle-steps/s".into(),
            "per thread".into(),
            "list builds".into(),
            "vx_cm (m/s)".into(),
            "cpu efficiency".into(),
            "state digest".into(),
            "engine bytes/sphere".into(),
            "peak RSS (MiB)".into(),
        ]];
        for r in &runs {
            rows.push(vec![
                r.threads.to_string(),
                r.particles.to_string(),
                r.steps.to_string(),
                format!("{:.2}", r.seconds),
                format!("{:.3e}", r.particle_steps_per_s),
                format!("{:.3e}", r.particle_steps_per_s / r.threads as f64),
                r.neighbour_builds.to_string(),
                format!("{:.4}", r.vx_cm),
                format!("{:.2}", r.cpu_efficiency),
                r.state_digest.clone(),
                format!("{:.0}", r.bytes_per_sphere),
                r.peak_rss_bytes
                    .map_or("-".to_string(), |b| format!("{:.0}", b as f64 / 1048576.0)),
            ]);
        }
        print!("{}", table(&rows));
        print!("{}", stage_table(&runs));
    }
    Ok(())
}

/// Reads one list-build stage of [`dem::StageTimes`].
type BuildStage = fn(&dem::StageTimes) -> f64;
/// Reads one step stage of a team thread's [`dem::ThreadTimes`].
type StepStage = fn(&dem::ThreadTimes) -> f64;

/// Seconds per stage of each run (the list build on the calling thread, then each team
/// thread's passes and barrier waits), with the share of the run's wall time.
fn stage_table(runs: &[DemBenchRun]) -> String {
    let mut head = vec!["stage".to_string()];
    for r in runs {
        head.push(format!("{} thr: s", r.threads));
        head.push("%".into());
    }
    let build: [(&str, BuildStage); 6] = [
        ("wrap + reorder", |s| s.wrap_reorder),
        ("grid fill", |s| s.grid_fill),
        ("find pairs", |s| s.find_pairs),
        ("build list", |s| s.build_list),
        ("partition", |s| s.partition),
        ("team start/join", |s| s.team_start_join),
    ];
    let step: [(&str, StepStage); 8] = [
        ("drift", |t| t.drift),
        ("wait after drift", |t| t.wait_drift),
        ("pass A", |t| t.pass_a),
        ("wait after A", |t| t.wait_a),
        ("pass B", |t| t.pass_b),
        ("wait after B", |t| t.wait_b),
        ("pass B, thread CPU", |t| t.pass_b_cpu),
        ("step loop, thread CPU", |t| t.loop_cpu),
    ];
    let cell =
        |v: f64, r: &DemBenchRun| vec![format!("{v:.3}"), format!("{:.1}", 100.0 * v / r.seconds)];
    let mut rows = vec![head];
    for (name, f) in build {
        let mut row = vec![name.to_string()];
        runs.iter().for_each(|r| row.extend(cell(f(&r.stages), r)));
        rows.push(row);
    }
    let nt = runs
        .iter()
        .map(|r| r.stages.threads.len())
        .max()
        .unwrap_or(0);
    for t in 0..nt {
        for (name, f) in step {
            let mut row = vec![format!("thread {t}: {name}")];
            for r in runs {
                match r.stages.threads.get(t) {
                    Some(tt) => row.extend(cell(f(tt), r)),
                    None => row.extend(["-".to_string(), "-".to_string()]),
                }
            }
            rows.push(row);
        }
    }
    table(&rows)
}
