//! The DPD system of one replica: a cubic periodic box at the case's density, the droplet
//! beads uniformly at random in a sphere of radius `R = (3 N_d / (4 pi rho))^(1/3)` about the
//! box centre, the solvent beads uniformly at random outside it, the eight stabilisers at the
//! corners `c +- h R` of a cube about the centre (Fig. 75 of the source), charged and with the
//! screened Coulomb force when the case gives a charge. Replica `k` uses the seed `seed + k`
//! for the placement, the initial velocities and the random forces.

use super::case::{DropletCase, STABILISERS};
use dem::dpd::{Coulomb, DpdBuilder, DpdError, DpdSystem, TemperatureGuard};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Bead type of the droplet.
pub const DROPLET: usize = 0;
/// Bead type of the solvent.
pub const SOLVENT: usize = 1;
/// Bead type of the stabilisers.
pub const STABILISER: usize = 2;

/// The seed of replica `k`.
pub fn replica_seed(case: &DropletCase, k: usize) -> u64 {
    case.seed.wrapping_add(k as u64)
}

/// Builds the DPD system of replica `k`. Beads are ordered droplet, solvent, stabilisers.
pub fn build(case: &DropletCase, k: usize) -> Result<DpdSystem, DpdError> {
    let l = case.box_edge;
    let seed = replica_seed(case, k);
    let mut b = DpdBuilder::new([l, l, l]);
    let names = ["droplet", "solvent", "stabiliser"];
    for n in names {
        b.bead_type(n);
    }
    for (i, row) in case.repulsion.iter().enumerate() {
        for (j, &a) in row.iter().enumerate().skip(i) {
            b.repulsion(i, j, a);
        }
    }
    b.temperature(case.kt)
        .sigma(case.sigma)
        .lambda(case.lambda)
        .time_step(case.dt)
        .seed(seed)
        .max_density((3.0 * case.density).max(30.0))
        .temperature_guard(Some(TemperatureGuard {
            tolerance: case.temperature_tolerance,
            window: case.temperature_window,
            skip: 1,
        }));
    if case.charged() {
        let ld = case
            .debye_length
            .expect("a charged case has a Debye length (checked by the parser)");
        b.coulomb(Coulomb::screened(case.prefactor, ld, case.cutoff));
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xd0b1_e7a5_e7f1_a11d);
    let c = 0.5 * l;
    let r2 = case.radius * case.radius;
    let mut placed = 0;
    while placed < case.droplet {
        let p = [
            c + case.radius * (2.0 * rng.random::<f64>() - 1.0),
            c + case.radius * (2.0 * rng.random::<f64>() - 1.0),
            c + case.radius * (2.0 * rng.random::<f64>() - 1.0),
        ];
        if (0..3).map(|k| (p[k] - c).powi(2)).sum::<f64>() < r2 {
            b.add_bead(p, DROPLET);
            placed += 1;
        }
    }
    placed = 0;
    while placed < case.solvent {
        let p = [
            l * rng.random::<f64>(),
            l * rng.random::<f64>(),
            l * rng.random::<f64>(),
        ];
        if (0..3).map(|k| (p[k] - c).powi(2)).sum::<f64>() >= r2 {
            b.add_bead(p, SOLVENT);
            placed += 1;
        }
    }
    let corners = case.stabiliser_positions();
    debug_assert_eq!(corners.len(), STABILISERS);
    for p in corners {
        b.add_charged_bead(p, STABILISER, case.charge);
    }
    b.build()
}
