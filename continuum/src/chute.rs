//! Steady segregation along a chute: `c(x, y)` with mixed inflow at `x = 0`.
//!
//! With the Peclet number along the flow large (the source, eq. 4.3, neglects the
//! streamwise diffusion and segregation fluxes), the steady equation
//! `v_x(y) dc/dx = -dF/dy` is parabolic in `x`: it is marched downstream from the inflow with
//! the 1D machinery (`x` plays the role of time, each cell carrying the capacity `v_x`).
//! The streamwise flux of small particles `int v_x c dy` is conserved exactly.
//!
//! [`critical_length`] finds the length at which a segregation measure reaches a given
//! fraction of its developed (far-downstream) value: `L_crit` from the model itself, to be
//! compared with eq. 4.9 ([`crate::theory::ChuteTheory::critical_length_from_velocity`]).

use crate::measure::SegregationMeasure;
use crate::model::{Model, ModelError};
use crate::solve::{
    Integrator, Problem, SolveError, SolverOptions, Stepper, bin_averages, cells_from_bins,
    discretise, steady_from,
};

/// A chute: the cross-section profiles and the inflow.
#[derive(Debug, Clone, PartialEq)]
pub struct ChuteProblem {
    /// Mixture, flow profile across the layer (`y`), inflow bin averages (`c_initial`) and `k_D`.
    pub section: Problem,
    /// Streamwise velocity `v_x` at the bin centres (m/s, > 0), interpolated linearly to the
    /// cells and held constant beyond the outermost centres.
    pub velocity: Vec<f64>,
}

impl ChuteProblem {
    /// Mean streamwise velocity `U_avg` (m/s): the mean of the velocity column.
    pub fn u_avg(&self) -> f64 {
        self.velocity.iter().sum::<f64>() / self.velocity.len().max(1) as f64
    }
}

/// `c(x, y)` along the chute.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ChuteSolution {
    /// Streamwise positions (m).
    pub x: Vec<f64>,
    /// Bin centres across the layer (m).
    pub y: Vec<f64>,
    /// `c[x index][bin]`: bin averages.
    pub c: Vec<Vec<f64>>,
    /// The segregation measure at each `x`.
    pub measure: Vec<f64>,
    /// The developed (far-downstream) bin averages.
    pub developed: Vec<f64>,
    /// The measure of the developed profile.
    pub developed_measure: Vec<f64>,
    /// Accepted marching steps.
    pub steps: usize,
}

/// `L_crit` from the model.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct CriticalLength {
    /// Length at which the measure first reaches `fraction` of its developed value (m).
    pub length: f64,
    /// The measure's developed value.
    pub developed: f64,
    /// The fraction asked for.
    pub fraction: f64,
    /// The measure used.
    pub measure: SegregationMeasure,
}

struct Marcher {
    ig: Integrator,
    k: usize,
}

fn prepare(
    model: &Model,
    params: &[f64],
    chute: &ChuteProblem,
    opts: &SolverOptions,
) -> Result<(crate::flux::Discretisation, Vec<f64>), SolveError> {
    let flow = &chute.section.flow;
    if chute.velocity.len() != flow.nbins() {
        return Err(ModelError::LengthMismatch {
            field: "velocity".into(),
            expected: flow.nbins(),
            got: chute.velocity.len(),
        }
        .into());
    }
    for (j, &v) in chute.velocity.iter().enumerate() {
        if !(v.is_finite() && v > 0.0) {
            return Err(SolveError::InvalidInput {
                field: format!("velocity[{j}]"),
                value: v,
                allowed: "finite and > 0 (m/s)".into(),
            });
        }
    }
    let mut disc = discretise(model, params, &chute.section, opts)?;
    let h = disc.h;
    let inv_cap = (0..disc.n)
        .map(|i| {
            let y = (i as f64 + 0.5) * h;
            1.0 / crate::model::interp_clamped(&flow.y, &chute.velocity, y)
        })
        .collect();
    disc.inv_cap = Some(inv_cap);
    let c0 = cells_from_bins(&chute.section.c_initial, opts.cells_per_bin);
    Ok((disc, c0))
}

fn marcher(
    disc: crate::flux::Discretisation,
    c0: Vec<f64>,
    opts: &SolverOptions,
) -> Result<Marcher, SolveError> {
    let st = Stepper::new(disc, opts);
    Ok(Marcher {
        ig: Integrator::new(st, c0, opts)?,
        k: opts.cells_per_bin,
    })
}

fn plain(opts: &SolverOptions) -> SolverOptions {
    // The chute marcher works on one grid (no Richardson combination of two marches).
    SolverOptions {
        extrapolate: false,
        ..opts.clone()
    }
}

/// Marches the chute to the positions `x` (ascending, >= 0) and computes the developed state.
pub fn solve_chute(
    model: &Model,
    params: &[f64],
    chute: &ChuteProblem,
    x: &[f64],
    measure: SegregationMeasure,
    opts: &SolverOptions,
) -> Result<ChuteSolution, SolveError> {
    let opts = plain(opts);
    let (disc, c0) = prepare(model, params, chute, &opts)?;
    let developed = steady_from(
        disc.clone(),
        c0.clone(),
        chute.section.flow.height,
        opts.cells_per_bin,
        &opts,
    )?
    .c_bins;
    let mut m = marcher(disc, c0, &opts)?;
    let mut c = Vec::with_capacity(x.len());
    let mut prev = 0.0;
    for (k, &xk) in x.iter().enumerate() {
        if !(xk.is_finite() && xk >= prev) {
            return Err(SolveError::InvalidInput {
                field: format!("x[{k}]"),
                value: xk,
                allowed: format!("finite, >= 0 and >= the previous position ({prev} m)"),
            });
        }
        prev = xk;
        m.ig.advance_to(xk)?;
        c.push(bin_averages(&m.ig.c, m.k));
    }
    let dm = measure.of(&developed);
    Ok(ChuteSolution {
        x: x.to_vec(),
        y: chute.section.flow.y.clone(),
        measure: c.iter().map(|b| measure.of(b)).collect(),
        c,
        developed,
        developed_measure: vec![dm],
        steps: m.ig.steps,
    })
}

/// The chute length at which `measure` first reaches `fraction` (in `(0, 1)`) of its developed
/// value, located to a relative precision of about `1e-6` (bracketing by doubling, then
/// nested sub-marches from the bracket's start and a final linear interpolation).
pub fn critical_length(
    model: &Model,
    params: &[f64],
    chute: &ChuteProblem,
    measure: SegregationMeasure,
    fraction: f64,
    opts: &SolverOptions,
) -> Result<CriticalLength, SolveError> {
    if !(fraction > 0.0 && fraction < 1.0) {
        return Err(SolveError::InvalidInput {
            field: "fraction".into(),
            value: fraction,
            allowed: "(0, 1)".into(),
        });
    }
    let opts = plain(opts);
    let (disc, c0) = prepare(model, params, chute, &opts)?;
    let developed = steady_from(
        disc.clone(),
        c0.clone(),
        chute.section.flow.height,
        opts.cells_per_bin,
        &opts,
    )?;
    let m_dev = measure.of(&developed.c_bins);
    let target = fraction * m_dev;
    let k = opts.cells_per_bin;
    let value = |c: &[f64]| measure.of(&bin_averages(c, k));
    if value(&c0) >= target {
        return Ok(CriticalLength {
            length: 0.0,
            developed: m_dev,
            fraction,
            measure,
        });
    }
    // Length scale: the mean velocity times the time to drift across the layer.
    let w = (disc.w0 * disc.beta.abs()).max(disc.d0 / chute.section.flow.height);
    let mut x_hi = chute.u_avg() * chute.section.flow.height / w * 1e-2;
    let mut m = marcher(disc.clone(), c0, &opts)?;
    let (mut x_lo, mut c_lo) = (0.0, m.ig.c.clone());
    loop {
        m.ig.advance_to(x_hi)?;
        if value(&m.ig.c) >= target {
            break;
        }
        x_lo = x_hi;
        c_lo.clone_from(&m.ig.c);
        x_hi *= 2.0;
        if x_hi > 1e12 {
            return Err(SolveError::TooManySteps {
                max_steps: opts.max_steps,
                t: x_hi,
            });
        }
    }
    // Nested refinement: march from the bracket start through 32 sub-positions.
    let mut v_lo = value(&c_lo);
    let mut v_hi = value(&m.ig.c);
    for _level in 0..4 {
        let mut sub = marcher(disc.clone(), c_lo.clone(), &opts)?;
        sub.ig.t = x_lo;
        let dx = (x_hi - x_lo) / 32.0;
        let mut found = false;
        for i in 1..=32 {
            let xi = if i == 32 { x_hi } else { x_lo + i as f64 * dx };
            sub.ig.advance_to(xi)?;
            let v = value(&sub.ig.c);
            if v >= target {
                x_hi = xi;
                v_hi = v;
                found = true;
                break;
            }
            x_lo = xi;
            v_lo = v;
            c_lo.clone_from(&sub.ig.c);
        }
        if !found {
            break;
        }
    }
    let s = if v_hi > v_lo {
        (target - v_lo) / (v_hi - v_lo)
    } else {
        1.0
    };
    Ok(CriticalLength {
        length: x_lo + s.clamp(0.0, 1.0) * (x_hi - x_lo),
        developed: m_dev,
        fraction,
        measure,
    })
}
