//! Reproduction of the noise-free model values of the reference datasets
//! (`tests/data/shared-*/truth_profiles.csv`, bin averages of a 400-cell reference solution
//! with the parameters of `truth.toml`).

use continuum::{FlowProfile, FluxScheme, Mixture, Model, Problem, SolverOptions, solve_bins};
use std::path::PathBuf;

struct Reference {
    model: Model,
    params: Vec<f64>,
    problem: Problem,
    times: Vec<f64>,
    /// truth[time][bin]
    truth: Vec<Vec<f64>>,
}

fn data_dir(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../tests/data")
        .join(name)
}

/// Rows of a small CSV with a header: (header, rows of f64).
fn read_csv(path: &PathBuf) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split(',').map(|v| v.trim().parse().unwrap()).collect())
        .collect();
    (header, rows)
}

fn load(name: &str) -> Reference {
    let dir = data_dir(name);
    let truth: toml::Table = std::fs::read_to_string(dir.join("truth.toml"))
        .unwrap()
        .parse()
        .unwrap();
    let ds: toml::Table = std::fs::read_to_string(dir.join("dataset.toml"))
        .unwrap()
        .parse()
        .unwrap();
    let effects: Vec<String> = truth["effects"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap().to_string())
        .collect();
    let names: Vec<&str> = effects.iter().map(String::as_str).collect();
    let model = Model::from_names(&names).unwrap();
    let params = model
        .param_specs()
        .iter()
        .map(|s| truth[&s.name].as_float().unwrap())
        .collect();
    let mix = ds["mixture"].as_table().unwrap();
    let mixture = Mixture {
        d_small: mix["d_small"].as_float().unwrap(),
        d_large: mix["d_large"].as_float().unwrap(),
    };
    let height = ds["flow"].as_table().unwrap()["height"].as_float().unwrap();
    let (hdr, rows) = read_csv(&dir.join("profiles.csv"));
    assert_eq!(&hdr[..5], ["t", "y", "c", "c_err", "gamma_dot"]);
    let first: Vec<&Vec<f64>> = rows.iter().filter(|r| r[0] == 0.0).collect();
    let flow = FlowProfile {
        height,
        y: first.iter().map(|r| r[1]).collect(),
        gamma_dot: first.iter().map(|r| r[4]).collect(),
        temperature: None,
        diffusivity: None,
        pressure: None,
    };
    let c_initial = first.iter().map(|r| r[2]).collect();
    let (_, trows) = read_csv(&dir.join("truth_profiles.csv"));
    let mut times: Vec<f64> = Vec::new();
    let mut truth_c: Vec<Vec<f64>> = Vec::new();
    for r in &trows {
        if times.last() != Some(&r[0]) {
            times.push(r[0]);
            truth_c.push(Vec::new());
        }
        truth_c.last_mut().unwrap().push(r[2]);
    }
    Reference {
        model,
        params,
        problem: Problem::new(mixture, flow, c_initial),
        times,
        truth: truth_c,
    }
}

fn max_dev(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| x.iter().zip(y).map(|(p, q)| (p - q).abs()))
        .fold(0.0, f64::max)
}

/// The reference's own discretisation: 400 cells (20 per bin), central fluxes, tight time
/// tolerance.
fn as_reference() -> SolverOptions {
    SolverOptions {
        cells_per_bin: 20,
        rtol: 1e-9,
        atol: 1e-11,
        scheme: FluxScheme::Central,
        extrapolate: false,
        ..SolverOptions::default()
    }
}

fn check(name: &str, tol: f64) {
    let r = load(name);
    let sol = solve_bins(&r.model, &r.params, &r.problem, &r.times, &as_reference()).unwrap();
    let dev = max_dev(&sol.c, &r.truth);
    println!("{name}: as reference (central, 20 cells/bin) max |dc| = {dev:.2e}");
    assert!(dev <= tol, "{name}: {dev:e}");
}

#[test]
fn control_reproduces_truth() {
    check("shared-control", 1e-6);
}

#[test]
fn asymmetric_reproduces_truth() {
    check("shared-asymmetric", 1e-6);
}

#[test]
fn saturation_reproduces_truth() {
    check("shared-saturation", 1e-6);
}

/// The reference used the continuous shear-rate profile; the model interpolates the measured
/// column linearly, which differs by up to about 2e-3 near the free surface.
#[test]
fn local_shear_diffusion_reproduces_truth() {
    check("shared-local-shear-diffusion", 2.5e-3);
}

/// The grid-convergence study of docs/validation.md: on the default options, doubling the
/// cells changes no bin average of any reference dataset by 1e-4 or more, and tightening the
/// time tolerance 1e4-fold changes none by 1e-4 or more.
#[test]
fn default_options_are_converged_on_every_dataset() {
    for name in [
        "shared-control",
        "shared-asymmetric",
        "shared-saturation",
        "shared-local-shear-diffusion",
    ] {
        let r = load(name);
        let d = SolverOptions::default();
        let solve = |o: &SolverOptions| {
            solve_bins(&r.model, &r.params, &r.problem, &r.times, o)
                .unwrap()
                .c
        };
        let base = solve(&d);
        let doubled = solve(&SolverOptions {
            cells_per_bin: 2 * d.cells_per_bin,
            ..d.clone()
        });
        let tight = solve(&SolverOptions {
            rtol: d.rtol * 1e-4,
            atol: d.atol * 1e-4,
            ..d.clone()
        });
        let plain = solve(&SolverOptions {
            extrapolate: false,
            ..d.clone()
        });
        let plain2 = solve(&SolverOptions {
            extrapolate: false,
            cells_per_bin: 2 * d.cells_per_bin,
            ..d.clone()
        });
        let (dx, dt, dp) = (
            max_dev(&base, &doubled),
            max_dev(&base, &tight),
            max_dev(&plain, &plain2),
        );
        println!(
            "{name}: doubling cells {dx:.2e} (without extrapolation {dp:.2e}); time tolerance /1e4 {dt:.2e}; vs truth {:.2e}",
            max_dev(&base, &r.truth)
        );
        assert!(dx < 1e-4, "{name}: {dx:e}");
        assert!(dt < 1e-4, "{name}: {dt:e}");
    }
}
