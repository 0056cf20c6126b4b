//! Measurement artefacts as named candidates of the diagnosis, each on data generated with it
//! (the continuum solver plus seeded noise): a flow still spinning up (`spin_up`), offsets in
//! the bins flagged as boundary layers (`boundary_layer`), and layering at the large diameter
//! (`layering`). Without the artefact the same diagnosis finds nothing to add.

use continuum::{FlowHistory, FlowProfile, Mixture, Model, Problem, SolverOptions, solve_bins};
use fitting::{BoundaryUse, Dataset, DiagnoseOptions, FitOptions, FlowUse, Measurement, Row};
use rand::{Rng, SeedableRng};

const NB: usize = 12;
const D_S: f64 = 0.002;
const D_L: f64 = 0.004;
/// 12 bins of half a large diameter.
const H: f64 = 0.024;
const SIGMA: f64 = 0.01;

fn times() -> Vec<f64> {
    (0..=15).map(|i| 0.4 * i as f64).collect()
}

fn normal(rng: &mut rand_chacha::ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random();
    let u2: f64 = rng.random();
    (-2.0 * (1.0 - u1).ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// Shear rate of the steady flow: a uniform 20 1/s.
fn steady_shear() -> Vec<f64> {
    vec![20.0; NB]
}

/// `saturation + diffusion_scale` (beta = 3, k_D = 0.3: the layer segregates in about 3 s
/// at a Peclet number w H / D of about 40) solved with the given flow history (or the steady flow),
/// sampled at `times()`, with seeded noise; `gamma_dot` per time as the history gives it.
fn dataset(history: Option<&FlowHistory>, seed: u64) -> (Dataset, Vec<Vec<f64>>) {
    let dy = H / NB as f64;
    let flow = FlowProfile {
        height: H,
        y: (0..NB).map(|k| (k as f64 + 0.5) * dy).collect(),
        gamma_dot: steady_shear(),
        temperature: None,
        diffusivity: None,
        pressure: None,
    };
    let mut problem = Problem::well_mixed(
        Mixture {
            d_small: D_S,
            d_large: D_L,
        },
        flow.clone(),
        0.5,
    );
    problem.flow_history = history.cloned();
    let opts = SolverOptions {
        cells_per_bin: 10,
        rtol: 1e-7,
        atol: 1e-9,
        ..SolverOptions::default()
    };
    let t = times();
    let c = solve_bins(&seed_model(), &[3.0, 0.3], &problem, &t, &opts)
        .unwrap()
        .c;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut rows = Vec::new();
    for (i, &ti) in t.iter().enumerate() {
        let g = match history {
            Some(h) => h.at(&flow, ti).gamma_dot,
            None => flow.gamma_dot.clone(),
        };
        for k in 0..NB {
            let noise = if i == 0 {
                0.0
            } else {
                SIGMA * normal(&mut rng)
            };
            rows.push(Row {
                t: ti,
                y: (k as f64 + 0.5) * dy,
                c: c[i][k] + noise,
                c_err: SIGMA,
                gamma_dot: g[k],
                ..Row::default()
            });
        }
    }
    let ds = Dataset {
        name: "artefact".into(),
        description: String::new(),
        d_small: D_S,
        d_large: D_L,
        c_mean: 0.5,
        height: H,
        rows,
        provenance: None,
    };
    (ds, c)
}

fn ramp() -> FlowHistory {
    // The shear rate rises from a tenth to its steady value over the first 2 s.
    let g = steady_shear();
    FlowHistory {
        times: vec![0.0, 2.0],
        gamma_dot: vec![g.iter().map(|v| 0.1 * v).collect(), g],
        temperature: None,
        diffusivity: None,
        pressure: None,
        pieces: 4,
    }
}

fn seed_model() -> Model {
    Model::from_names(&["saturation", "diffusion_scale"]).unwrap()
}

#[test]
fn a_spin_up_is_named_and_the_measured_flow_fits() {
    let (ds, _) = dataset(Some(&ramp()), 5);
    let auto = fitting::diagnose_auto(&ds, &seed_model(), &DiagnoseOptions::default()).unwrap();
    let first = &auto.history[0];
    assert_eq!(
        first.suggested.as_deref(),
        Some("spin_up"),
        "{}",
        first.summary
    );
    let c = first
        .candidates
        .iter()
        .find(|c| c.effect == "spin_up")
        .unwrap();
    assert!(c.artefact && c.accepted && c.delta_aic <= -10.0);
    let last = auto.last();
    assert_eq!(last.base.measurement.flow, FlowUse::Measured);
    assert_eq!(last.verdict, fitting::Verdict::Adequate, "{}", last.summary);
    assert!(last.base.chi2_red < 1.5);
    // The fit's output says which flow it used.
    assert_eq!(last.base.to_json()["flow"], "measured");
    assert_eq!(first.base.to_json()["flow"], "mean");
}

#[test]
fn without_a_spin_up_no_artefact_is_accepted() {
    let (ds, _) = dataset(None, 6);
    let d = fitting::diagnose(&ds, &seed_model(), &DiagnoseOptions::default()).unwrap();
    assert_eq!(d.verdict, fitting::Verdict::Adequate, "{}", d.summary);
    assert!(d.candidates.iter().all(|c| !c.accepted));
    // A steady flow gives no spin-up candidate at all (nothing varies in time).
    assert!(d.candidates.iter().all(|c| c.effect != "spin_up"));
}

/// Offsets of `c` in the two flagged bins (0.06 at the base, -0.05 at the surface).
fn with_boundary_layers(mut ds: Dataset) -> Dataset {
    for r in &mut ds.rows {
        let k = (r.y / (H / NB as f64)).floor() as usize;
        let flagged = k == 0 || k == NB - 1;
        r.extra
            .insert("boundary".into(), if flagged { 1.0 } else { 0.0 });
        if r.t > 0.0 && k == 0 {
            r.c += 0.06;
        }
        if r.t > 0.0 && k == NB - 1 {
            r.c -= 0.05;
        }
    }
    ds
}

#[test]
fn boundary_layers_are_left_out_by_default_and_named_when_compared() {
    let (ds, _) = dataset(None, 7);
    let ds = with_boundary_layers(ds);
    // Default: the flagged bins are not compared, and the fit is within the noise.
    let d = fitting::diagnose(&ds, &seed_model(), &DiagnoseOptions::default()).unwrap();
    assert_eq!(d.base.observed_bins.len(), NB - 2);
    assert_eq!(d.verdict, fitting::Verdict::Adequate, "{}", d.summary);
    // Compared: the boundary-layer candidate explains the misfit.
    let opts = DiagnoseOptions {
        fit: FitOptions {
            measurement: Measurement {
                boundary: BoundaryUse::Include,
                ..Measurement::default()
            },
            ..FitOptions::default()
        },
        ..DiagnoseOptions::default()
    };
    let d = fitting::diagnose(&ds, &seed_model(), &opts).unwrap();
    assert_eq!(
        d.suggested.as_deref(),
        Some("boundary_layer"),
        "{}",
        d.summary
    );
    let c = d
        .candidates
        .iter()
        .find(|c| c.effect == "boundary_layer")
        .unwrap();
    assert_eq!(c.df, 2);
    let base = c.fit.param("c_base_offset").unwrap().value;
    let surf = c.fit.param("c_surface_offset").unwrap().value;
    assert!(
        (base - 0.06).abs() < 0.01 && (surf + 0.05).abs() < 0.01,
        "{base} {surf}"
    );
}

#[test]
fn layering_at_the_large_diameter_is_named() {
    let (mut ds, _) = dataset(None, 8);
    // Bin averages of 0.04 sin(2 pi y / d_l): +-0.04 (2 / pi) alternating over bins of d_l / 2.
    let w = H / NB as f64;
    for r in &mut ds.rows {
        if r.t > 0.0 {
            let a = (r.y / w).floor() * w;
            let k = std::f64::consts::TAU / D_L;
            r.c += 0.04 * ((k * a).cos() - (k * (a + w)).cos()) / (k * w);
        }
    }
    let d = fitting::diagnose(&ds, &seed_model(), &DiagnoseOptions::default()).unwrap();
    assert_eq!(d.suggested.as_deref(), Some("layering"), "{}", d.summary);
    let c = d
        .candidates
        .iter()
        .find(|c| c.effect == "layering")
        .unwrap();
    // Bins of d_l / 2 see only the sine (the cosine averages to zero in every bin).
    assert_eq!(c.df, 1);
    let a = c.fit.param("layer_sin").unwrap().value;
    assert!((a - 0.04).abs() < 0.006, "{a}");
}
