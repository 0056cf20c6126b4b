//! Hertz head-on impact without damping (Chung & Ooi 2011, test 1): contact time, maximum
//! overlap and maximum force within 1% of Hertz theory, restitution 1 to 1e-6.

mod engine_common;
use engine_common::collide;

use dem::{ContactLaw, Material};

/// Hertz theory for two identical spheres (radius r) at relative speed v:
/// `alpha_max = (15 m* v^2 / (16 E* sqrt(R*)))^{2/5}`, `F_max = 4/3 E* sqrt(R*) alpha_max^{3/2}`,
/// `t_c = 2.94328 alpha_max / v` (Johnson 1985, sec. 11.4; the constant is
/// `2 int_0^1 (1 - x^{5/2})^{-1/2} dx`).
fn hertz(e: f64, nu: f64, rho: f64, r: f64, v: f64) -> (f64, f64, f64) {
    let m = rho * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    let m_eff = 0.5 * m;
    let r_eff = 0.5 * r;
    let e_eff = e / (2.0 * (1.0 - nu * nu));
    let a = (15.0 * m_eff * v * v / (16.0 * e_eff * r_eff.sqrt())).powf(0.4);
    let f = 4.0 / 3.0 * e_eff * r_eff.sqrt() * a.powf(1.5);
    (2.943_28 * a / v, a, f)
}

fn check(e: f64, nu: f64, rho: f64) {
    let r = 0.01;
    let v_rel = 20.0; // each sphere at 10 m/s
    let (tc, a, f) = hertz(e, nu, rho, r, v_rel);
    let mat = Material::new(e, nu, rho)
        .with_damping(0.0)
        .with_friction(0.0);
    let dt = tc / 2000.0;
    let c = collide(ContactLaw::elastic(), mat, r, v_rel, dt, 1e-6);
    let rel = |x: f64, y: f64| (x - y).abs() / y;
    assert!(
        rel(c.contact_time, tc) < 0.01,
        "contact time {} vs Hertz {}",
        c.contact_time,
        tc
    );
    assert!(
        rel(c.max_overlap, a) < 0.01,
        "max overlap {} vs Hertz {}",
        c.max_overlap,
        a
    );
    assert!(
        rel(c.max_force, f) < 0.01,
        "max force {} vs Hertz {}",
        c.max_force,
        f
    );
    assert!(
        (c.restitution - 1.0).abs() < 1e-6,
        "restitution {}",
        c.restitution
    );
    // the discretisation error is far below the tolerance: report it
    eprintln!(
        "E = {e:e}: t_c {:.3e} (rel err {:.1e}), alpha_max {:.3e} ({:.1e}), F_max {:.3e} ({:.1e}), e - 1 = {:.1e}",
        c.contact_time,
        rel(c.contact_time, tc),
        c.max_overlap,
        rel(c.max_overlap, a),
        c.max_force,
        rel(c.max_force, f),
        c.restitution - 1.0
    );
}

#[test]
fn chung_ooi_test1_glass() {
    check(4.8e10, 0.20, 2800.0);
}

#[test]
fn chung_ooi_test1_limestone() {
    check(2.0e10, 0.25, 2500.0);
}
