//! The DPD system: set-up ([`DpdBuilder`]), state and step loop ([`DpdSystem`]).

use super::DpdError;
use super::cells::{CellList, min_image};
use super::coulomb::{self, Coulomb};
use super::forces::{Thermostat, pair_force};
use super::integrate::{self, GRAIN};
use super::random::pair_zeta;
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// The cut-off radius, the DPD unit of length.
pub const RC: f64 = 1.0;

/// Run-time check that the kinetic temperature stays at its target.
///
/// The mean kinetic temperature over consecutive windows of `window` steps is compared with
/// the target `k_B T`; the first `skip` windows (equilibration from the initial state) are not
/// checked. A relative deviation above `tolerance` stops the run with
/// [`DpdError::TemperatureDrift`]: with a time step too large for `a_ij` and `sigma` the
/// integrator heats the fluid (Groot and Warren 1997, Fig. 2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TemperatureGuard {
    /// Allowed relative deviation of the window mean from the target.
    pub tolerance: f64,
    /// Steps per window.
    pub window: u64,
    /// Windows skipped at the start.
    pub skip: u64,
}

impl Default for TemperatureGuard {
    fn default() -> Self {
        Self {
            tolerance: 0.05,
            window: 500,
            skip: 1,
        }
    }
}

/// Builder of a [`DpdSystem`].
#[derive(Debug, Clone)]
pub struct DpdBuilder {
    lengths: Vector3<f64>,
    type_names: Vec<String>,
    repulsion: Vec<Vec<Option<f64>>>,
    kt: f64,
    sigma: f64,
    dt: f64,
    lambda: f64,
    seed: u64,
    pos: Vec<Vector3<f64>>,
    ty: Vec<usize>,
    charge: Vec<f64>,
    vel: Option<Vec<Vector3<f64>>>,
    coulomb: Option<Coulomb>,
    max_density: f64,
    guard: Option<TemperatureGuard>,
}

impl DpdBuilder {
    /// A fully periodic box `[0, L_x) x [0, L_y) x [0, L_z)` (lengths in `r_c`), with the
    /// Groot-Warren defaults `k_B T = 1`, `sigma = 3`, `dt = 0.04`, `lambda = 0.65`.
    pub fn new(lengths: [f64; 3]) -> Self {
        Self {
            lengths: Vector3::from(lengths),
            type_names: Vec::new(),
            repulsion: Vec::new(),
            kt: 1.0,
            sigma: 3.0,
            dt: 0.04,
            lambda: 0.65,
            seed: 0,
            pos: Vec::new(),
            ty: Vec::new(),
            charge: Vec::new(),
            vel: None,
            coulomb: None,
            max_density: 30.0,
            guard: Some(TemperatureGuard::default()),
        }
    }

    /// Declares a bead type; returns its index.
    pub fn bead_type(&mut self, name: &str) -> usize {
        self.type_names.push(name.to_string());
        let n = self.type_names.len();
        for row in &mut self.repulsion {
            row.resize(n, None);
        }
        self.repulsion.push(vec![None; n]);
        n - 1
    }

    /// Sets the repulsion `a_ij = a_ji` between types `t1` and `t2`. Every pair of declared
    /// types needs one.
    pub fn repulsion(&mut self, t1: usize, t2: usize, a: f64) -> &mut Self {
        let n = self.type_names.len();
        assert!(t1 < n && t2 < n, "bead type out of range");
        self.repulsion[t1][t2] = Some(a);
        self.repulsion[t2][t1] = Some(a);
        self
    }

    /// Target temperature `k_B T` (> 0).
    pub fn temperature(&mut self, kt: f64) -> &mut Self {
        self.kt = kt;
        self
    }

    /// Noise amplitude `sigma` (>= 0); the friction follows as `gamma = sigma^2/(2 k_B T)`.
    pub fn sigma(&mut self, sigma: f64) -> &mut Self {
        self.sigma = sigma;
        self
    }

    /// Time step (in DPD time units).
    pub fn time_step(&mut self, dt: f64) -> &mut Self {
        self.dt = dt;
        self
    }

    /// Velocity-prediction factor `lambda` of the Groot-Warren integrator, in `[0, 1]`.
    pub fn lambda(&mut self, lambda: f64) -> &mut Self {
        self.lambda = lambda;
        self
    }

    /// Seed of the random force stream and of the initial state.
    pub fn seed(&mut self, seed: u64) -> &mut Self {
        self.seed = seed;
        self
    }

    /// Screened Coulomb force between charged beads.
    pub fn coulomb(&mut self, c: Coulomb) -> &mut Self {
        self.coulomb = Some(c);
        self
    }

    /// Largest bead density (per unit volume) the cell list accepts, globally at set-up and in
    /// any cell during the run (default 30, ten times the usual DPD density).
    pub fn max_density(&mut self, d: f64) -> &mut Self {
        self.max_density = d;
        self
    }

    /// The temperature guard (`None` switches it off).
    pub fn temperature_guard(&mut self, g: Option<TemperatureGuard>) -> &mut Self {
        self.guard = g;
        self
    }

    /// Adds an uncharged bead; returns its index.
    pub fn add_bead(&mut self, pos: [f64; 3], ty: usize) -> usize {
        self.add_charged_bead(pos, ty, 0.0)
    }

    /// Adds a bead of charge `q`; returns its index.
    pub fn add_charged_bead(&mut self, pos: [f64; 3], ty: usize, q: f64) -> usize {
        self.pos.push(Vector3::from(pos));
        self.ty.push(ty);
        self.charge.push(q);
        self.pos.len() - 1
    }

    /// Adds `n` beads of type `ty` at uniformly random positions, drawn from the seed set so
    /// far and the number of beads already added (set the seed first).
    pub fn fill_random(&mut self, n: usize, ty: usize) -> &mut Self {
        let mut rng =
            ChaCha8Rng::seed_from_u64(self.seed ^ 0x05ee_d0fb_e4d5 ^ self.pos.len() as u64);
        for _ in 0..n {
            let p = [
                rng.random::<f64>() * self.lengths[0],
                rng.random::<f64>() * self.lengths[1],
                rng.random::<f64>() * self.lengths[2],
            ];
            self.add_bead(p, ty);
        }
        self
    }

    /// Initial velocities (one per bead); without them the beads start from a Maxwell
    /// distribution at `k_B T` with zero total momentum.
    pub fn velocities(&mut self, v: Vec<[f64; 3]>) -> &mut Self {
        self.vel = Some(v.into_iter().map(Vector3::from).collect());
        self
    }

    /// Checks the set-up and computes the initial forces.
    pub fn build(&self) -> Result<DpdSystem, DpdError> {
        let l = self.lengths;
        for k in 0..3 {
            if !(l[k].is_finite() && l[k] >= 2.0 * RC) {
                return Err(DpdError::invalid(
                    format!("box length[{k}]"),
                    l[k],
                    ">= 2 r_c = 2 (a pair must not see two images)",
                ));
            }
        }
        let pos_ok = |v: f64| v.is_finite();
        if !(self.kt.is_finite() && self.kt > 0.0) {
            return Err(DpdError::invalid("kT", self.kt, "finite, > 0"));
        }
        if !(self.sigma.is_finite() && self.sigma >= 0.0) {
            return Err(DpdError::invalid("sigma", self.sigma, "finite, >= 0"));
        }
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(DpdError::invalid("time_step", self.dt, "finite, > 0"));
        }
        if !(0.0..=1.0).contains(&self.lambda) {
            return Err(DpdError::invalid("lambda", self.lambda, "in [0, 1]"));
        }
        let nt = self.type_names.len();
        if nt == 0 {
            return Err(DpdError::invalid("bead types", 0, "at least one bead type"));
        }
        let mut a = vec![0.0; nt * nt];
        let mut a_max: f64 = 0.0;
        for t1 in 0..nt {
            for t2 in 0..nt {
                let v = self.repulsion[t1][t2].ok_or_else(|| {
                    DpdError::invalid(
                        format!(
                            "repulsion a[{}][{}]",
                            self.type_names[t1], self.type_names[t2]
                        ),
                        "unset",
                        "a finite value for every pair of bead types",
                    )
                })?;
                if !v.is_finite() {
                    return Err(DpdError::invalid(
                        format!(
                            "repulsion a[{}][{}]",
                            self.type_names[t1], self.type_names[t2]
                        ),
                        v,
                        "finite",
                    ));
                }
                a[t1 * nt + t2] = v;
                a_max = a_max.max(v.abs());
            }
        }
        // Time step: the stability of a lone pair (reduced mass 1/2) under the conservative
        // spring a (omega = sqrt(2 a)) and under the friction (relative velocity relaxes at the
        // rate 2 gamma). Velocity Verlet is stable for omega dt < 2 and explicit friction for
        // 2 gamma dt < 2; we refuse half of each, well before instability, where Groot and
        // Warren already see the temperature off by tens of per cent. Milder excess is caught
        // at run time by the temperature guard.
        let gamma = self.sigma * self.sigma / (2.0 * self.kt);
        let dt_c = 1.0 / (2.0 * a_max).sqrt();
        if self.dt > dt_c {
            return Err(DpdError::TimeStepTooLarge {
                dt: self.dt,
                limit: dt_c,
                a_max,
                sigma: self.sigma,
                reason: "conservative pair frequency sqrt(2 a_max) dt > 1",
            });
        }
        let dt_d = 0.5 / gamma;
        if self.dt > dt_d {
            return Err(DpdError::TimeStepTooLarge {
                dt: self.dt,
                limit: dt_d,
                a_max,
                sigma: self.sigma,
                reason: "friction gamma dt = sigma^2 dt/(2 kT) > 1/2",
            });
        }
        let n = self.pos.len();
        if n < 2 {
            return Err(DpdError::invalid("beads", n, "at least 2"));
        }
        let volume = l[0] * l[1] * l[2];
        let density = n as f64 / volume;
        if !(self.max_density.is_finite() && self.max_density > 0.0) {
            return Err(DpdError::invalid(
                "max_density",
                self.max_density,
                "finite, > 0",
            ));
        }
        if density > self.max_density {
            return Err(DpdError::invalid(
                "bead density",
                format!("{density} ({n} beads in volume {volume})"),
                &format!(
                    "<= max_density = {} (DPD fluids have 3 to 5 beads per r_c^3; the cell list \
                     would hold ~{:.0} beads per cell)",
                    self.max_density, density
                ),
            ));
        }
        for (i, (p, &t)) in self.pos.iter().zip(&self.ty).enumerate() {
            if !(pos_ok(p.x) && pos_ok(p.y) && pos_ok(p.z)) {
                return Err(DpdError::invalid(
                    format!("bead[{i}].position"),
                    p,
                    "finite",
                ));
            }
            if t >= nt {
                return Err(DpdError::invalid(
                    format!("bead[{i}].type"),
                    t,
                    &format!("< {nt} (declared bead types)"),
                ));
            }
        }
        let charged: Vec<usize> = (0..n).filter(|&i| self.charge[i] != 0.0).collect();
        for &i in &charged {
            if !self.charge[i].is_finite() {
                return Err(DpdError::invalid(
                    format!("bead[{i}].charge"),
                    self.charge[i],
                    "finite",
                ));
            }
        }
        let coulomb = match (&self.coulomb, charged.is_empty()) {
            (Some(c), _) => Some((*c, c.validate(&l)?)),
            (None, false) => {
                return Err(DpdError::invalid(
                    "coulomb",
                    format!("none ({} charged beads)", charged.len()),
                    "a screened Coulomb interaction (prefactor, Debye length, cut-off) when beads \
                     carry charges",
                ));
            }
            (None, true) => None,
        };
        if let Some(g) = &self.guard
            && !(g.tolerance.is_finite() && g.tolerance > 0.0 && g.window > 0)
        {
            return Err(DpdError::invalid(
                "temperature_guard",
                format!("tolerance {}, window {}", g.tolerance, g.window),
                "tolerance finite > 0, window >= 1 step",
            ));
        }
        let pos: Vec<Vector3<f64>> = self.pos.iter().map(|p| integrate::wrap(*p, &l)).collect();
        let vel = match &self.vel {
            Some(v) => {
                if v.len() != n {
                    return Err(DpdError::invalid(
                        "velocities",
                        format!("{} entries", v.len()),
                        &format!("one per bead ({n})"),
                    ));
                }
                v.clone()
            }
            None => maxwell(n, self.kt, self.seed),
        };
        let mut sys = DpdSystem {
            lengths: l,
            nt,
            a,
            thermostat: Thermostat::new(self.sigma, self.kt, self.dt),
            kt: self.kt,
            dt: self.dt,
            lambda: self.lambda,
            seed: self.seed,
            ty: self.ty.clone(),
            charge: self.charge.clone(),
            charged,
            coulomb,
            vel_pred: vel.clone(),
            vel,
            force: vec![Vector3::zeros(); n],
            pos,
            cells: CellList::new(&l, RC, self.max_density),
            step: 0,
            virial: 0.0,
            energy: 0.0,
            guard: self.guard,
            guard_sum: 0.0,
            guard_count: 0,
            guard_windows: 0,
            max_density: self.max_density,
        };
        sys.compute_forces()?;
        Ok(sys)
    }
}

/// Maxwell velocities at `kt` (unit mass), zero total momentum, kinetic temperature exactly
/// `kt` over `3 (n - 1)` degrees of freedom.
fn maxwell(n: usize, kt: f64, seed: u64) -> Vec<Vector3<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x000e_10c1_71e5);
    let mut gauss = || {
        // Box-Muller
        let u1: f64 = 1.0 - rng.random::<f64>();
        let u2: f64 = rng.random::<f64>();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    };
    let mut v: Vec<Vector3<f64>> = (0..n)
        .map(|_| Vector3::new(gauss(), gauss(), gauss()))
        .collect();
    let mean = v.iter().sum::<Vector3<f64>>() / n as f64;
    v.iter_mut().for_each(|x| *x -= mean);
    let t = v.iter().map(|x| x.norm_squared()).sum::<f64>() / (3.0 * (n as f64 - 1.0));
    let s = (kt / t).sqrt();
    v.iter_mut().for_each(|x| *x *= s);
    v
}

/// A DPD system in a fully periodic box.
#[derive(Debug, Clone)]
pub struct DpdSystem {
    pub(super) lengths: Vector3<f64>,
    pub(super) nt: usize,
    pub(super) a: Vec<f64>,
    pub(super) thermostat: Thermostat,
    pub(super) kt: f64,
    pub(super) dt: f64,
    pub(super) lambda: f64,
    pub(super) seed: u64,
    pub(super) ty: Vec<usize>,
    pub(super) charge: Vec<f64>,
    pub(super) charged: Vec<usize>,
    pub(super) coulomb: Option<(Coulomb, f64)>,
    pub(super) pos: Vec<Vector3<f64>>,
    pub(super) vel: Vec<Vector3<f64>>,
    pub(super) vel_pred: Vec<Vector3<f64>>,
    pub(super) force: Vec<Vector3<f64>>,
    pub(super) cells: CellList,
    pub(super) step: u64,
    pub(super) virial: f64,
    pub(super) energy: f64,
    pub(super) guard: Option<TemperatureGuard>,
    pub(super) guard_sum: f64,
    pub(super) guard_count: u64,
    pub(super) guard_windows: u64,
    pub(super) max_density: f64,
}

impl DpdSystem {
    /// Forces at the current positions with the predicted velocities, random numbers of the
    /// current step. Each bead sums over its neighbours in ascending cell, then ascending bead
    /// order; the per-bead results are gathered in bead order.
    fn compute_forces(&mut self) -> Result<(), DpdError> {
        self.cells.rebuild(&self.pos, self.step)?;
        let (pos, vel, ty, a, nt) = (&self.pos, &self.vel_pred, &self.ty, &self.a, self.nt);
        let (cells, l, th, seed, step) = (
            &self.cells,
            &self.lengths,
            &self.thermostat,
            self.seed,
            self.step,
        );
        let per_bead: Vec<(Vector3<f64>, f64, f64)> = (0..pos.len())
            .into_par_iter()
            .with_min_len(GRAIN / 4)
            .map(|i| {
                let (xi, vi, ti) = (pos[i], vel[i], ty[i]);
                let mut f = Vector3::zeros();
                let (mut w, mut u) = (0.0, 0.0);
                for &c in &cells.stencil[cells.cell_of[i]] {
                    for &j in cells.cell(c) {
                        if j == i {
                            continue;
                        }
                        let d = min_image(xi - pos[j], l);
                        let r2 = d.norm_squared();
                        if r2 >= RC * RC || r2 == 0.0 {
                            continue;
                        }
                        let r = r2.sqrt();
                        let zeta = pair_zeta(seed, i as u64, j as u64, step);
                        let p = pair_force(d, r, vi - vel[j], a[ti * nt + ty[j]], zeta, th);
                        f += p.force;
                        w += p.virial;
                        u += p.energy;
                    }
                }
                (f, w, u)
            })
            .collect();
        let (mut w, mut u) = (0.0, 0.0);
        for (k, (f, wi, ui)) in per_bead.into_iter().enumerate() {
            self.force[k] = f;
            // each pair is met from both beads
            w += 0.5 * wi;
            u += 0.5 * ui;
        }
        if let Some((c, ld)) = &self.coulomb {
            let (wq, uq) = coulomb::add_forces(
                c,
                *ld,
                &self.charged,
                &self.charge,
                &self.pos,
                &self.lengths,
                &mut self.force,
            );
            w += wq;
            u += uq;
        }
        self.virial = w;
        self.energy = u;
        Ok(())
    }

    /// Advances one step (Groot-Warren modified velocity Verlet).
    pub fn step(&mut self) -> Result<(), DpdError> {
        integrate::drift_and_predict(
            &mut self.pos,
            &mut self.vel,
            &mut self.vel_pred,
            &self.force,
            self.dt,
            self.lambda,
            &self.lengths,
        );
        self.step += 1;
        self.compute_forces()?;
        integrate::kick(&mut self.vel, &self.force, self.dt);
        self.check()
    }

    /// Advances `n` steps.
    pub fn run(&mut self, n: u64) -> Result<(), DpdError> {
        for _ in 0..n {
            self.step()?;
        }
        Ok(())
    }

    fn check(&mut self) -> Result<(), DpdError> {
        if let Some(i) = self
            .vel
            .iter()
            .position(|v| !(v.x.is_finite() && v.y.is_finite() && v.z.is_finite()))
        {
            return Err(DpdError::NonFinite {
                bead: i,
                quantity: "velocity",
                step: self.step,
            });
        }
        if let Some(g) = self.guard {
            self.guard_sum += self.kinetic_temperature();
            self.guard_count += 1;
            if self.guard_count == g.window {
                let mean = self.guard_sum / g.window as f64;
                let (from, to) = (self.step + 1 - g.window, self.step + 1);
                self.guard_sum = 0.0;
                self.guard_count = 0;
                self.guard_windows += 1;
                let dev = (mean / self.kt - 1.0).abs();
                if self.guard_windows > g.skip && dev > g.tolerance {
                    return Err(DpdError::TemperatureDrift {
                        measured: mean,
                        target: self.kt,
                        deviation: 100.0 * dev,
                        tolerance_percent: 100.0 * g.tolerance,
                        from,
                        to,
                        dt: self.dt,
                    });
                }
            }
        }
        Ok(())
    }

    /// Number of beads.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// Whether the system has no beads (never, once built).
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Steps done.
    pub fn steps(&self) -> u64 {
        self.step
    }

    /// Simulated time `steps x dt` (DPD time units).
    pub fn time(&self) -> f64 {
        self.step as f64 * self.dt
    }

    /// Time step.
    pub fn time_step(&self) -> f64 {
        self.dt
    }

    /// Box edge lengths.
    pub fn lengths(&self) -> Vector3<f64> {
        self.lengths
    }

    /// Bead positions, wrapped into the box.
    pub fn positions(&self) -> &[Vector3<f64>] {
        &self.pos
    }

    /// Bead velocities.
    pub fn velocities(&self) -> &[Vector3<f64>] {
        &self.vel
    }

    /// Bead forces (of the last step).
    pub fn forces(&self) -> &[Vector3<f64>] {
        &self.force
    }

    /// Bead types.
    pub fn types(&self) -> &[usize] {
        &self.ty
    }

    /// Total momentum (unit masses).
    pub fn momentum(&self) -> Vector3<f64> {
        self.vel.iter().sum()
    }

    /// Kinetic temperature `sum v^2 / (3 (N - 1))` (the total momentum is conserved, so three
    /// degrees of freedom are not thermal).
    pub fn kinetic_temperature(&self) -> f64 {
        self.vel.iter().map(|v| v.norm_squared()).sum::<f64>() / (3.0 * (self.len() as f64 - 1.0))
    }

    /// Virial pressure `p = (sum v^2 + sum_pairs r_ij . F^C_ij) / (3 V)`, with the conservative
    /// (and Coulomb) pair forces of the last step.
    pub fn pressure(&self) -> f64 {
        let l = self.lengths;
        let kin: f64 = self.vel.iter().map(|v| v.norm_squared()).sum();
        (kin + self.virial) / (3.0 * l[0] * l[1] * l[2])
    }

    /// Conservative (and Coulomb) potential energy of the last step.
    pub fn potential_energy(&self) -> f64 {
        self.energy
    }
}
