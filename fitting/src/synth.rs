//! Synthetic datasets: the continuum model's bin averages plus seeded Gaussian noise.
//!
//! Used to test the diagnosis on data it was not tuned to (other parameters, hidden effects
//! in and out of the library) and by the custom-effect example. The truth is solved on a
//! finer grid than the fits use (`cells_per_bin = 10`, `rtol = 1e-7`), as a real measurement
//! knows nothing of the fitting grid. Noise: independent `N(0, noise_sigma^2)` on every row
//! after the initial profile, from a ChaCha8 stream seeded with `seed` (portable, so the same
//! seed gives the same dataset everywhere).

use crate::data::{Dataset, Row};
use crate::fit::FitError;
use continuum::{FlowProfile, Mixture, Model, Problem, SolverOptions};
use rand::{Rng, SeedableRng};

/// What to synthesise.
#[derive(Debug, Clone, PartialEq)]
pub struct SynthSpec {
    /// Dataset name.
    pub name: String,
    /// Small diameter (m).
    pub d_small: f64,
    /// Large diameter (m).
    pub d_large: f64,
    /// Mean small fraction of the well-mixed start.
    pub c_mean: f64,
    /// Layer depth (m).
    pub height: f64,
    /// Shear rate per bin [1/s] (its length sets the number of bins).
    pub gamma_dot: Vec<f64>,
    /// Granular temperature per bin [m^2/s^2], if the data should carry it.
    pub temperature: Option<Vec<f64>>,
    /// Output times after the start (s) (the start, t = 0, is added).
    pub times: Vec<f64>,
    /// Standard deviation of the noise (also written as `c_err`).
    pub noise_sigma: f64,
    /// Seed of the noise stream.
    pub seed: u64,
}

impl SynthSpec {
    /// The layout of the reference datasets: 2 and 4 mm spheres, c_mean = 0.5, a 30 mm layer in
    /// 20 bins at a uniform 20 1/s, profiles every 20 s up to 240 s, noise 0.015.
    pub fn reference_layout(name: &str, seed: u64) -> SynthSpec {
        SynthSpec {
            name: name.into(),
            d_small: 0.002,
            d_large: 0.004,
            c_mean: 0.5,
            height: 0.03,
            gamma_dot: vec![20.0; 20],
            temperature: None,
            times: (1..=12).map(|i| 20.0 * i as f64).collect(),
            noise_sigma: 0.015,
            seed,
        }
    }
}

/// One standard normal draw (Box-Muller).
fn normal(rng: &mut rand_chacha::ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random();
    let u2: f64 = rng.random();
    (-2.0 * (1.0 - u1).ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The model's noise-free bin averages `[time][bin]` at `0` and `spec.times`.
pub fn truth(model: &Model, params: &[f64], spec: &SynthSpec) -> Result<Vec<Vec<f64>>, FitError> {
    truth_with_diffusivity(model, params, spec, None)
}

/// [`truth`] with a measured diffusivity profile (m^2/s, one value per bin) in the flow the
/// model sees (for `measured_diffusion`).
pub fn truth_with_diffusivity(
    model: &Model,
    params: &[f64],
    spec: &SynthSpec,
    diffusivity: Option<&[f64]>,
) -> Result<Vec<Vec<f64>>, FitError> {
    truth_with_measured(model, params, spec, diffusivity, None)
}

/// [`truth`] with a measured diffusivity (m^2/s) and a measured pressure (Pa) profile, one
/// value per bin each, in the flow the model sees (for `measured_diffusion` and
/// `measured_pressure`).
pub fn truth_with_measured(
    model: &Model,
    params: &[f64],
    spec: &SynthSpec,
    diffusivity: Option<&[f64]>,
    pressure: Option<&[f64]>,
) -> Result<Vec<Vec<f64>>, FitError> {
    let nb = spec.gamma_dot.len();
    let dy = spec.height / nb as f64;
    for (what, v) in [("diffusivity", diffusivity), ("pressure", pressure)] {
        if let Some(d) = v
            && d.len() != nb
        {
            return Err(FitError::Model(format!(
                "synthesising {}: the {what} profile has {} values, the shear-rate profile {nb}",
                spec.name,
                d.len()
            )));
        }
    }
    let flow = FlowProfile {
        height: spec.height,
        y: (0..nb).map(|k| (k as f64 + 0.5) * dy).collect(),
        gamma_dot: spec.gamma_dot.clone(),
        temperature: spec.temperature.clone(),
        diffusivity: diffusivity.map(<[f64]>::to_vec),
        pressure: pressure.map(<[f64]>::to_vec),
    };
    let mixture = Mixture {
        d_small: spec.d_small,
        d_large: spec.d_large,
    };
    let problem = Problem::well_mixed(mixture, flow, spec.c_mean);
    let opts = SolverOptions {
        cells_per_bin: 10,
        rtol: 1e-7,
        atol: 1e-9,
        ..SolverOptions::default()
    };
    let mut times = vec![0.0];
    times.extend(&spec.times);
    continuum::solve_bins(model, params, &problem, &times, &opts)
        .map(|s| s.c)
        .map_err(|e| FitError::Model(format!("synthesising {}: {e}", spec.name)))
}

/// Noise correlated like coarse-grained particle data: in time an AR(1) process between
/// consecutive profiles (`rho_t`), in depth a moving average over neighbouring bins with
/// weights `[smooth_y, 1, smooth_y]` (renormalised at the ends, so every bin keeps its
/// variance); the marginal standard deviation of every value is `noise_sigma`, the stated
/// `c_err`. `rho_t = 0`, `smooth_y = 0` is independent noise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CorrelatedNoise {
    /// Correlation of the noise of one bin between consecutive profiles, in `[0, 1)`.
    pub rho_t: f64,
    /// Weight of each neighbouring bin in the moving average across depth, `>= 0`.
    pub smooth_y: f64,
}

/// [`synthesize`] with the noise of [`CorrelatedNoise`] instead of independent noise.
pub fn synthesize_correlated(
    model: &Model,
    params: &[f64],
    spec: &SynthSpec,
    noise: CorrelatedNoise,
) -> Result<Dataset, FitError> {
    if !(0.0..1.0).contains(&noise.rho_t) || noise.smooth_y.is_nan() || noise.smooth_y < 0.0 {
        return Err(FitError::Model(format!(
            "synthesising {}: rho_t = {} must lie in [0, 1) and smooth_y = {} be >= 0",
            spec.name, noise.rho_t, noise.smooth_y
        )));
    }
    let mut ds = synthesize(
        model,
        params,
        &SynthSpec {
            noise_sigma: 0.0,
            ..spec.clone()
        },
    )?;
    let nb = spec.gamma_dot.len();
    let nt = spec.times.len();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(spec.seed);
    let w = noise.smooth_y;
    let mut e = vec![0.0; nb];
    let a = (1.0 - noise.rho_t * noise.rho_t).sqrt();
    for i in 0..nt {
        let z: Vec<f64> = (0..nb).map(|_| normal(&mut rng)).collect();
        let u: Vec<f64> = (0..nb)
            .map(|k| {
                let (mut sum, mut norm) = (z[k], 1.0);
                if k > 0 {
                    sum += w * z[k - 1];
                    norm += w * w;
                }
                if k + 1 < nb {
                    sum += w * z[k + 1];
                    norm += w * w;
                }
                sum / norm.sqrt()
            })
            .collect();
        for k in 0..nb {
            e[k] = if i == 0 {
                u[k]
            } else {
                noise.rho_t * e[k] + a * u[k]
            };
            let row = &mut ds.rows[(i + 1) * nb + k];
            row.c += spec.noise_sigma * e[k];
            row.c_err = spec.noise_sigma;
        }
    }
    for row in &mut ds.rows[..nb] {
        row.c_err = spec.noise_sigma;
    }
    ds.description = format!(
        "synthetic: continuum model {:?} with noise {} correlated (rho_t {}, smooth_y {})",
        model.effect_names(),
        spec.noise_sigma,
        noise.rho_t,
        noise.smooth_y
    );
    Ok(ds)
}

/// A dataset of the model's profiles with noise (see the module documentation).
pub fn synthesize(model: &Model, params: &[f64], spec: &SynthSpec) -> Result<Dataset, FitError> {
    synthesize_with_diffusivity(model, params, spec, None)
}

/// [`synthesize`] with a measured diffusivity profile (m^2/s, one value per bin, the same at
/// every time): the model sees it, and the dataset carries it as the column `D_msd`.
pub fn synthesize_with_diffusivity(
    model: &Model,
    params: &[f64],
    spec: &SynthSpec,
    diffusivity: Option<&[f64]>,
) -> Result<Dataset, FitError> {
    synthesize_with_measured(model, params, spec, diffusivity, None)
}

/// [`synthesize`] with a measured diffusivity (m^2/s) and a measured pressure (Pa) profile,
/// one value per bin each and the same at every time: the model sees them, and the dataset
/// carries them as the columns `D_msd` and `p`.
pub fn synthesize_with_measured(
    model: &Model,
    params: &[f64],
    spec: &SynthSpec,
    diffusivity: Option<&[f64]>,
    pressure: Option<&[f64]>,
) -> Result<Dataset, FitError> {
    let c = truth_with_measured(model, params, spec, diffusivity, pressure)?;
    let nb = spec.gamma_dot.len();
    let dy = spec.height / nb as f64;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(spec.seed);
    let mut rows = Vec::new();
    let mut times = vec![0.0];
    times.extend(&spec.times);
    for (i, &t) in times.iter().enumerate() {
        for k in 0..nb {
            let noise = if i == 0 {
                0.0
            } else {
                spec.noise_sigma * normal(&mut rng)
            };
            rows.push(Row {
                t,
                y: (k as f64 + 0.5) * dy,
                c: c[i][k] + noise,
                c_err: spec.noise_sigma,
                gamma_dot: spec.gamma_dot[k],
                temperature: spec.temperature.as_ref().map(|v| v[k]),
                vx: None,
                phi: None,
                extra: diffusivity
                    .map(|d| ("D_msd".to_string(), d[k]))
                    .into_iter()
                    .chain(pressure.map(|p| ("p".to_string(), p[k])))
                    .collect(),
            });
        }
    }
    let mut prov = toml::Table::new();
    prov.insert("generator".into(), "fitting::synth".into());
    prov.insert(
        "effects".into(),
        toml::Value::Array(
            model
                .effect_names()
                .into_iter()
                .map(toml::Value::String)
                .collect(),
        ),
    );
    prov.insert(
        "params".into(),
        toml::Value::Array(params.iter().map(|&p| toml::Value::Float(p)).collect()),
    );
    prov.insert("seed".into(), toml::Value::Integer(spec.seed as i64));
    Ok(Dataset {
        name: spec.name.clone(),
        description: format!(
            "synthetic: continuum model {:?} with noise {}",
            model.effect_names(),
            spec.noise_sigma
        ),
        d_small: spec.d_small,
        d_large: spec.d_large,
        c_mean: spec.c_mean,
        height: spec.height,
        rows,
        provenance: Some(prov),
    })
}
