//! The direct measurements of the coarse-graining (`w_s` and `D_msd`, `cases::dataset::direct`)
//! on synthetic particle series whose segregation velocity and diffusivity are known, and on
//! the LIGGGHTS dump sample (too few snapshots per window for `D_msd`: the column is absent
//! with a note, and an error only when asked for).

use cases::dataset::direct::{Displacement, msd_profile};
use cases::dataset::{DatasetOptions, dataset_from_snapshots};
use dem::fields::Snapshot;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;
use std::process::Command;

const A_SINK: f64 = 1.0e-3; // small spheres' mean normal velocity is -A_SINK [m/s]
const D_TRUE: f64 = 1.0e-5; // diffusivity of the random walk [m^2/s]
const DRIFT: f64 = -2.0e-3; // common normal drift of every particle's position [m/s]
const DT: f64 = 0.05; // snapshot interval [s]

fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    // Box-Muller.
    let u1: f64 = rng.random::<f64>().max(1e-300);
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// A series of `n` snapshots `DT` apart of 3000 small (r = 0.5 mm) and 400 large (r = 1 mm)
/// spheres in a 20 x 20 mm periodic cell, centres spread over z in [0, 32] mm. Positions:
/// every particle's z takes a random walk of diffusivity `D_TRUE` plus the common drift
/// `DRIFT`. Velocities (independent of the positions, as a dump's may be): vz = -A_SINK for
/// the small spheres, 0 for the large ones, plus Gaussian noise of 5 mm/s; vx = 0.1 z / 20 mm
/// (a shear rate of 5 1/s). So the segregation velocity of the small spheres relative to the
/// (volume-weighted) mixture is `w_s = A_SINK (1 - c)` in every bin, and `D_msd = D_TRUE`.
fn series(n: usize, seed: u64) -> Vec<Snapshot> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (ns, nl) = (3000, 400);
    let mut z: Vec<f64> = (0..ns + nl).map(|_| rng.random::<f64>() * 0.032).collect();
    let xy: Vec<[f64; 2]> = (0..ns + nl)
        .map(|_| [rng.random::<f64>() * 0.02, rng.random::<f64>() * 0.02])
        .collect();
    let step = (2.0 * D_TRUE * DT).sqrt();
    let mut out = Vec::with_capacity(n);
    for f in 0..n {
        let mut s = Snapshot {
            time: f as f64 * DT,
            box_lo: [0.0, 0.0, -0.01],
            box_hi: [0.02, 0.02, 0.05],
            periodic: [true, true, false],
            ..Default::default()
        };
        for i in 0..ns + nl {
            // Every other frame lists the particles in reverse: they are matched by id, not
            // by their place in the file.
            let id = if f % 2 == 0 { i } else { ns + nl - 1 - i };
            s.id.push(id as u64 + 1);
            s.position.push([xy[id][0], xy[id][1], z[id]]);
            s.radius.push(if id < ns { 0.5e-3 } else { 1e-3 });
            s.species.push(if id < ns { 0 } else { 1 });
            s.is_wall.push(false);
            let vz = if id < ns { -A_SINK } else { 0.0 } + 5e-3 * gauss(&mut rng);
            s.velocity.push([0.1 * z[id] / 0.02, 0.0, vz]);
            s.angular_velocity.push([0.0; 3]);
        }
        out.push(s);
        for zi in z.iter_mut() {
            *zi += DRIFT * DT + step * gauss(&mut rng);
        }
    }
    out
}

fn options(window: f64) -> DatasetOptions {
    DatasetOptions {
        bins: 5,
        window: Some(window),
        base: Some(0.005),
        height: Some(0.02),
        ..Default::default()
    }
}

#[test]
fn w_s_and_d_msd_of_a_known_drift_and_random_walk_agree_within_their_errors() {
    let snaps = series(40, 11);
    let conv = dataset_from_snapshots(&snaps, &options(0.49)).unwrap();
    let d = &conv.direct;
    assert!(d.notes.is_empty(), "{:?}", d.notes);
    let (ws, we) = (d.w_s.as_ref().unwrap(), d.w_s_err.as_ref().unwrap());
    let msd = d.msd.as_ref().unwrap();
    assert_eq!((ws.len(), msd.len()), (4, 4));
    // The default lag is a window's span: 10 snapshots per window, 9 intervals.
    assert_eq!(d.lag_snapshots, Some(9));
    assert!((msd[0].lag - 0.45).abs() < 1e-12);
    let (mut z2_w, mut z2_d, mut n) = (0.0, 0.0, 0);
    for (r, row) in conv.dataset.rows.iter().enumerate() {
        let (w, b) = (r / 5, r % 5);
        // The dataset columns are the window values.
        assert_eq!(row.get("w_s"), Some(ws[w][b]));
        assert_eq!(row.get("D_msd"), Some(msd[w].d[b]));
        // and so are their errors
        assert_eq!(row.get("w_s_err"), Some(we[w][b]));
        assert_eq!(row.get("D_msd_err"), Some(msd[w].err[b]));
        let want = A_SINK * (1.0 - row.c);
        let zw = (ws[w][b] - want) / we[w][b];
        let zd = (msd[w].d[b] - D_TRUE) / msd[w].err[b];
        assert!(zw.abs() < 4.0, "w_s {} vs {want} +- {}", ws[w][b], we[w][b]);
        assert!(
            zd.abs() < 4.0,
            "D_msd {} vs {D_TRUE} +- {}",
            msd[w].d[b],
            msd[w].err[b]
        );
        // The errors resolve the signal: w_s to better than 30 %, D to better than 15 %.
        assert!(we[w][b] < 0.3 * want && msd[w].err[b] < 0.15 * D_TRUE);
        z2_w += zw * zw;
        z2_d += zd * zd;
        n += 1;
    }
    // The stated errors are the scatter (20 values each): mean z^2 near 1.
    let (z2_w, z2_d) = (z2_w / n as f64, z2_d / n as f64);
    assert!((0.25..2.5).contains(&z2_w), "mean z^2 of w_s {z2_w}");
    assert!((0.25..2.5).contains(&z2_d), "mean z^2 of D_msd {z2_d}");
}

#[test]
fn d_msd_of_a_random_walk_does_not_depend_on_the_lag_and_removes_the_drift() {
    let snaps = series(40, 12);
    let mut o = options(0.49);
    let mut d = Vec::new();
    for lag in [0.1, 0.3] {
        o.msd_lag = Some(lag);
        let conv = dataset_from_snapshots(&snaps, &o).unwrap();
        assert_eq!(conv.direct.lag_snapshots, Some((lag / DT).round() as usize));
        d.push(conv.direct.msd.unwrap());
    }
    assert!(d.iter().all(|per_lag| per_lag.len() == 4));
    for m in d.iter().flatten() {
        for b in 0..5 {
            let z = (m.d[b] - D_TRUE) / m.err[b];
            assert!(z.abs() < 4.0, "lag {}: {} +- {}", m.lag, m.d[b], m.err[b]);
        }
    }
    // Without the drift removal the common drift would add (DRIFT tau)^2 / (2 tau) = 3e-7
    // at tau = 0.3 s: check the estimator directly on displacements with a large drift.
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let tau = 0.3;
    // Start heights spread well beyond the bins [0, 0.03): binning by the mean height is
    // unbiased where the particle density is uniform over a displacement (it is not within
    // a displacement of the base or the surface: the boundary-layer bins).
    let moves: Vec<Displacement> = (0..40_000u64)
        .map(|i| {
            let y0 = -0.03 + rng.random::<f64>() * 0.09;
            let dz = 0.01 + (2.0 * D_TRUE * tau).sqrt() * gauss(&mut rng);
            Displacement::new(i, y0, y0 + dz)
        })
        .collect();
    let m = msd_profile(&moves, 0.03, 3, tau);
    for b in 0..3 {
        let z = (m.d[b] - D_TRUE) / m.err[b];
        assert!(z.abs() < 4.0, "{} +- {}", m.d[b], m.err[b]);
    }
}

#[test]
fn displacements_are_binned_by_their_mean_height_and_clustered_by_particle() {
    // Two displacements: from 0.5 to 1.5 (mean 1.0: bin 1 of [0, 2) in bins of 1) and from
    // 1.5 to 0.7 (mean 1.1: bin 1). Bin 0 is empty: NaN.
    let m = msd_profile(
        &[
            Displacement::new(1, 0.5, 1.5),
            Displacement::new(2, 1.5, 0.7),
        ],
        2.0,
        2,
        0.5,
    );
    assert!(m.d[0].is_nan() && m.err[0].is_nan());
    assert_eq!((m.samples[1], m.particles[1]), (2, 2));
    // dz = 1.0 and -0.8: mean 0.1, deviations 0.9 and -0.9: D = 0.81 / (2 * 0.5).
    assert!((m.d[1] - 0.81).abs() < 1e-12);
    // One particle seen twice counts once in the error: fewer than 2 particles: NaN.
    let m = msd_profile(
        &[
            Displacement::new(7, 0.2, 0.3),
            Displacement::new(7, 0.3, 0.1),
        ],
        1.0,
        1,
        0.5,
    );
    assert_eq!((m.samples[0], m.particles[0]), (2, 1));
    assert!(m.d[0].is_nan());
}

#[test]
fn the_dump_sample_gets_w_s_and_says_why_d_msd_is_absent() {
    let sample = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/liggghts_dump");
    let dir = tempfile::tempdir().unwrap();
    let run = |extra: &[&str], out: &Path| {
        Command::new(env!("CARGO_BIN_EXE_segflow"))
            .arg("coarse-grain")
            .arg(sample.join("flow_*.dump"))
            .args(["--bins", "10", "--small-type", "1", "--wall-types", "3"])
            .args(["--timestep-size", "1.3e-5", "--json", "--out"])
            .arg(out)
            .args(extra)
            .output()
            .unwrap()
    };
    // Three single-snapshot windows: w_s per snapshot (no error), no lag for D_msd.
    let out = dir.path().join("one");
    let o = run(&[], &out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rep: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(rep["direct"]["w_s"], true);
    assert_eq!(rep["direct"]["D_msd"], false);
    let notes = rep["direct"]["notes"].to_string();
    assert!(
        notes.contains("D_msd") && notes.contains("--msd-lag"),
        "{notes}"
    );
    let ds = fitting::data::Dataset::load(&out).unwrap();
    assert!(
        ds.rows
            .iter()
            .all(|r| r.get("w_s").is_some() && r.get("D_msd").is_none())
    );
    // Segregated at t = 10 s and near steady: where the bins hold small spheres (c > 0.2;
    // the top bins hold a few, and their w_s is noise) the small spheres' net normal
    // velocity relative to the mixture is small against the flow (|w_s| < 5 mm/s).
    let held: Vec<f64> = ds
        .rows
        .iter()
        .filter(|r| r.c > 0.2)
        .map(|r| r.get("w_s").unwrap())
        .collect();
    assert!(
        held.len() >= 15 && held.iter().all(|w| w.abs() < 5e-3),
        "{held:?}"
    );
    let csv = std::fs::read_to_string(out.join("direct.csv")).unwrap();
    assert!(csv.starts_with("t,y,w_s,w_s_err\n"));
    assert_eq!(csv.lines().count(), 1 + ds.rows.len());
    // A lag of one snapshot interval: D_msd from the two pairs of consecutive dumps.
    let out = dir.path().join("lag");
    let o = run(&["--msd-lag", "0.025", "--direct"], &out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let ds = fitting::data::Dataset::load(&out).unwrap();
    assert!(
        ds.rows
            .iter()
            .all(|r| r.get("D_msd").is_some_and(|d| d > 0.0))
    );
    // Asked for and impossible: an error that says why.
    let o = run(&["--direct"], &dir.path().join("asked"));
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("direct measurements") && e.contains("--msd-lag"),
        "{e}"
    );
    assert!(!dir.path().join("asked").join("dataset.toml").exists());
    let o = run(&["--msd-lag", "-1"], &dir.path().join("bad"));
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--msd-lag -1 is out of range"));
}

#[test]
fn a_bin_without_small_spheres_leaves_w_s_out_of_the_profiles_but_not_out_of_direct_csv() {
    // The small spheres above 20 mm are lifted out of the binned range [5, 25) mm: the top
    // bin [21, 25) mm holds large spheres only.
    let mut snaps = series(20, 13);
    for s in &mut snaps {
        for i in 0..s.len() {
            if s.species[i] == 0 && s.position[i][2] > 0.02 {
                s.position[i][2] += 0.02;
            }
        }
    }
    let mut o = options(0.49);
    let conv = dataset_from_snapshots(&snaps, &o).unwrap();
    let d = &conv.direct;
    assert!(!d.w_s_complete() && d.msd_complete());
    let ws = d.w_s.as_ref().unwrap();
    assert!(
        ws.iter()
            .all(|w| w[4].is_nan() && w[..4].iter().all(|x| x.is_finite()))
    );
    assert!(
        d.notes.iter().any(|n| n.contains("w_s: 2 bin(s)")),
        "{:?}",
        d.notes
    );
    assert!(
        conv.dataset
            .rows
            .iter()
            .all(|r| r.get("w_s").is_none() && r.get("D_msd").is_some())
    );
    let csv = cases::dataset::direct::direct_csv(&conv).unwrap();
    let top: Vec<&str> = csv.lines().nth(5).unwrap().split(',').collect();
    assert_eq!((top[2], top[3]), ("", ""), "{csv}");
    // Asked for: an error that names the bin.
    o.require_direct = true;
    let e = dataset_from_snapshots(&snaps, &o).unwrap_err().to_string();
    assert!(
        e.contains("no small sphere") && e.contains("y = 0.018"),
        "{e}"
    );
}
