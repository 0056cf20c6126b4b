//! Coefficient of restitution against impact speed for each normal model, and the
//! comparison with LIGGGHTS (two 2 mm spheres, E = 5 MPa, nu = 0.3, rho = 2500 kg/m^3).

mod engine_common;
use engine_common::{collide, read_restitution_csv};

use dem::material::PairMaterial;
use dem::{ContactLaw, Material};

const R: f64 = 1e-3;

fn peer_material() -> Material {
    Material::new(5e6, 0.3, 2500.0)
        .with_restitution(0.5)
        .with_friction(0.5)
}

/// LIGGGHTS set-up: gap 10 um + 3 steps of approach.
fn liggghts_gap(v: f64, dt: f64) -> f64 {
    1e-5 + 3.0 * v * dt
}

#[test]
fn hertz_restitution_gives_target_and_matches_liggghts() {
    let peers = read_restitution_csv("liggghts_restitution_dt1e-7.csv");
    assert_eq!(peers.len(), 4);
    for (v, e_lig, tc_lig) in peers {
        let dt = 1e-7;
        let c = collide(
            ContactLaw::hertz_restitution(),
            peer_material(),
            R,
            v,
            dt,
            liggghts_gap(v, dt),
        );
        eprintln!(
            "v = {v}: e = {:.5} (LIGGGHTS {e_lig}), t_c = {:.4e} (LIGGGHTS {tc_lig:.4e})",
            c.restitution, c.contact_time
        );
        assert!(
            (c.restitution - 0.5).abs() / 0.5 < 0.005,
            "e = {} at {v} m/s",
            c.restitution
        );
        // same law and integrator: agreement with the peer to its 5 printed digits
        assert!(
            (c.restitution - e_lig).abs() < 2e-5,
            "e = {} vs LIGGGHTS {e_lig}",
            c.restitution
        );
        assert!(
            (c.contact_time - tc_lig).abs() / tc_lig < 2e-4,
            "t_c = {} vs {tc_lig}",
            c.contact_time
        );
    }
}

#[test]
fn hertz_restitution_at_chute_time_step_matches_liggghts() {
    // At dt = 1.3e-5 s the integration error shows (e = 0.488-0.497 in LIGGGHTS); the same
    // velocity-Verlet discretisation must reproduce it.
    for (v, e_lig, tc_lig) in read_restitution_csv("liggghts_restitution_dt1.3e-5.csv") {
        let dt = 1.3e-5;
        let c = collide(
            ContactLaw::hertz_restitution(),
            peer_material(),
            R,
            v,
            dt,
            liggghts_gap(v, dt),
        );
        eprintln!(
            "dt 1.3e-5, v = {v}: e = {:.5} (LIGGGHTS {e_lig}), t_c = {:.4e} ({tc_lig:.4e})",
            c.restitution, c.contact_time
        );
        assert!(
            (c.restitution - e_lig).abs() < 2e-4,
            "e = {} vs LIGGGHTS {e_lig} at {v} m/s",
            c.restitution
        );
        assert!(
            (c.contact_time - tc_lig).abs() / tc_lig < 1e-3,
            "t_c = {} vs {tc_lig}",
            c.contact_time
        );
    }
}

#[test]
fn hertz_restitution_other_targets() {
    for &e in &[0.1, 0.3, 0.7, 0.9, 0.99] {
        for &v in &[0.01, 1.0, 5.0] {
            let c = collide(
                ContactLaw::hertz_restitution(),
                peer_material().with_restitution(e),
                R,
                v,
                1e-7,
                1e-6,
            );
            assert!(
                (c.restitution - e).abs() / e < 0.005,
                "target {e}, v {v}: e = {}",
                c.restitution
            );
        }
    }
}

#[test]
fn elastic_restitution_falls_with_speed_as_v_to_three_fifths() {
    // seed damping gamma_n = 0.0015 s E/(1-nu^2); for weak dissipation 1 - e ~ v^{3/5}
    // (damping force gamma alpha v over Hertz force k alpha^{3/2}, alpha ~ v^{4/5}).
    let mat = peer_material();
    let speeds: [f64; 7] = [1e-7, 1e-6, 1e-4, 0.01, 0.1, 1.0, 5.0];
    let e: Vec<f64> = speeds
        .iter()
        .map(|&v| {
            let dt = 2e-7 * (1.0f64 / v).powf(0.2).min(20.0);
            collide(ContactLaw::elastic(), mat, R, v, dt, 3.0 * v * dt).restitution
        })
        .collect();
    eprintln!("elastic: e(v) = {e:?} at v = {speeds:?}");
    for w in e.windows(2) {
        assert!(w[1] < w[0], "e must fall with speed: {e:?}");
    }
    assert!(e.iter().all(|&x| x > 0.0 && x < 1.0));
    let ratio = (1.0 - e[1]) / (1.0 - e[0]);
    let expected = 10f64.powf(0.6);
    assert!(
        (ratio - expected).abs() / expected < 0.05,
        "(1-e) ratio per decade {ratio}, expected {expected}"
    );
}

/// Exact restitution of the elasto-plastic model from energy: loading stores
/// `1/2 m* v^2 = 2/5 k_n alpha_y^{5/2} + F_y (a - alpha_y) + 1/2 k_y (a - alpha_y)^2` at
/// `a = alpha_max`; unloading returns `2/5 k_p (alpha_max - alpha_p)^{5/2} = 2/5 F_max (alpha_max - alpha_p)`.
fn plastic_restitution_energy(pm: &PairMaterial, r_eff: f64, m_eff: f64, v: f64) -> f64 {
    let kn = 4.0 / 3.0 * pm.e_star * r_eff.sqrt();
    let fy = pm.yield_force(r_eff);
    let ay = (fy / kn).powf(2.0 / 3.0);
    let ky = 1.5 * fy / ay;
    let ekin = 0.5 * m_eff * v * v;
    let e_y = 0.4 * kn * ay.powf(2.5);
    assert!(ekin > e_y);
    // solve 1/2 ky x^2 + fy x = ekin - e_y
    let c = ekin - e_y;
    let x = (-fy + (fy * fy + 2.0 * ky * c).sqrt()) / ky;
    let fmax = fy + ky * x;
    let rbar = fy / fmax * ((2.0 * fmax + fy) / (3.0 * fy)).powf(1.5);
    let kp = 4.0 / 3.0 * pm.e_star * (r_eff * rbar).sqrt();
    let du = (fmax / kp).powf(2.0 / 3.0);
    let e_back = 0.4 * fmax * du;
    (e_back / ekin).sqrt()
}

/// Thornton (1997), eq. for the restitution of his elasto-plastic model (identical to the
/// seed's eqs. 2.12-2.14 with F_y of [`PairMaterial::yield_force`]).
fn thornton_1997(vy_over_v: f64) -> f64 {
    let x = vy_over_v;
    (6.0 * 3f64.sqrt() / 5.0).sqrt()
        * (1.0 - x * x / 6.0).sqrt()
        * (x / (x + 2.0 * (1.2 - 0.2 * x * x).sqrt())).powf(0.25)
}

#[test]
fn plastic_restitution_is_one_below_yield_and_follows_thornton_above() {
    let sigma_y = 2e4; // Pa
    let mat = peer_material().with_yield_stress(sigma_y);
    let pm = PairMaterial::mix(&mat, &mat);
    let r_eff = 0.5 * R;
    let m = 2500.0 * 4.0 / 3.0 * std::f64::consts::PI * R.powi(3);
    let m_eff = 0.5 * m;
    let kn = 4.0 / 3.0 * pm.e_star * r_eff.sqrt();
    let ay = (pm.yield_force(r_eff) / kn).powf(2.0 / 3.0);
    let v_y = (0.8 * kn * ay.powf(2.5) / m_eff).sqrt();
    eprintln!("yield velocity {v_y:.4e} m/s");
    for &f in &[0.2, 0.9] {
        let c = collide(ContactLaw::plastic(), mat, R, f * v_y, 2e-7, 1e-7);
        assert!(
            (c.restitution - 1.0).abs() < 1e-5,
            "below yield ({f} v_y): e = {}",
            c.restitution
        );
    }
    let mut last = 1.0;
    for &f in &[2.0, 5.0, 20.0, 100.0] {
        let v = f * v_y;
        let c = collide(ContactLaw::plastic(), mat, R, v, 1e-7, 1e-7);
        let exact = plastic_restitution_energy(&pm, r_eff, m_eff, v);
        let th = thornton_1997(1.0 / f);
        eprintln!(
            "plastic v = {f} v_y: e = {:.5}, energy solution {exact:.5}, Thornton 1997 {th:.5}",
            c.restitution
        );
        assert!(c.restitution < last, "e must fall above yield");
        assert!(
            (c.restitution - exact).abs() / exact < 0.003,
            "e {} vs {exact}",
            c.restitution
        );
        assert!(
            (c.restitution - th).abs() / th < 0.01,
            "e {} vs Thornton {th}",
            c.restitution
        );
        last = c.restitution;
    }
}

#[test]
fn linear_spring_dashpot_gives_exact_restitution() {
    for &e in &[0.3, 0.5, 0.9] {
        for &v in &[0.01, 1.0] {
            let c = collide(
                ContactLaw::linear(1e3),
                peer_material().with_restitution(e),
                R,
                v,
                1e-7,
                1e-6,
            );
            assert!(
                (c.restitution - e).abs() / e < 0.002,
                "linear e target {e}, v {v}: {}",
                c.restitution
            );
        }
    }
}

/// The soft-particle scaling of the finite chute (docs/models.md, "Finite chute: soft
/// particles"): with the stiffness scaled by `s`, the yield stress scaled by `s^(4/5)` keeps
/// the yield velocity `v_y ~ sigma_y^(5/2) / (E*^2 rho^(1/2))`, so the restitution of the
/// elasto-plastic model at a given impact speed does not change. The source's polystyrene
/// (E = 2.9 GPa, sigma_y = 45 MPa) against the case's E / 100 with sigma_y / 100^(4/5).
#[test]
fn plastic_restitution_is_kept_by_the_soft_scaling_of_the_yield_stress() {
    let r = 3.5e-3; // a 7 mm polystyrene sphere
    let stiff = Material::new(2.9e9, 0.33, 1050.0)
        .with_friction(0.3)
        .with_yield_stress(45e6);
    let s = 0.01_f64;
    let soft = Material::new(2.9e9 * s, 0.33, 1050.0)
        .with_friction(0.3)
        .with_yield_stress(45e6 * s.powf(0.8));
    // time steps: 1/200 of each one's Hertz contact time at 1 m/s
    for &v in &[1.0, 2.0, 5.0] {
        let es = collide(ContactLaw::plastic(), stiff, r, v, 2e-8, 1e-7).restitution;
        let ef = collide(ContactLaw::plastic(), soft, r, v, 2e-7, 1e-6).restitution;
        eprintln!("v = {v} m/s: e stiff {es:.5}, soft {ef:.5}");
        assert!(es < 0.97, "the impact must yield (e = {es})");
        assert!(
            (es - ef).abs() < 2e-3,
            "v = {v}: e {es} (E) vs {ef} (E / 100)"
        );
        // without scaling the yield stress the soft spheres would stay (nearly) elastic
        let unscaled = soft.with_yield_stress(45e6);
        let eu = collide(ContactLaw::plastic(), unscaled, r, v, 2e-7, 1e-6).restitution;
        assert!(eu > es + 0.05, "v = {v}: unscaled e {eu} vs {es}");
    }
}
