//! Helpers shared by the engine validation tests.
#![allow(dead_code)]

use dem::{ContactLaw, Material, SimBox, Sphere, SystemBuilder};

/// Outcome of a two-sphere head-on collision.
#[derive(Debug, Clone, Copy)]
pub struct Collision {
    /// -(v_rel after)/(v_rel before).
    pub restitution: f64,
    /// Time with centre distance < R1 + R2 (crossings interpolated linearly) [s].
    pub contact_time: f64,
    /// Largest overlap seen at the steps [m].
    pub max_overlap: f64,
    /// Largest contact force magnitude seen at the steps [N].
    pub max_force: f64,
}

/// Two identical spheres of radius `r` approach along x with relative speed `v_rel` (each at
/// `v_rel/2`), starting `gap` apart, as in the LIGGGHTS deck `collision.in`.
pub fn collide(law: ContactLaw, mat: Material, r: f64, v_rel: f64, dt: f64, gap: f64) -> Collision {
    let l = 100.0 * r;
    let mut b = SystemBuilder::new(SimBox::new([-l; 3], [l; 3], [false; 3]));
    let m = b.material(mat).unwrap();
    b.contact_law(law).time_step(dt).force_time_step(true);
    let x0 = 0.5 * (2.0 * r + gap);
    b.add_sphere(Sphere::new([-x0, 0.0, 0.0], r, m).with_velocity([0.5 * v_rel, 0.0, 0.0]));
    b.add_sphere(Sphere::new([x0, 0.0, 0.0], r, m).with_velocity([-0.5 * v_rel, 0.0, 0.0]));
    let mut sys = b.build().unwrap();
    let d = 2.0 * r;
    let dist = |s: &dem::System| {
        let p = s.particles();
        let (a, b) = (s.index_of(0), s.index_of(1));
        p.position[b].x - p.position[a].x
    };
    let vrel = |s: &dem::System| {
        let p = s.particles();
        p.velocity[s.index_of(1)].x - p.velocity[s.index_of(0)].x
    };
    sys.step().unwrap();
    let v0 = vrel(&sys);
    let (mut t_in, mut t_out) = (None, None);
    let mut prev = (sys.time(), dist(&sys));
    let mut max_overlap: f64 = 0.0;
    let mut max_force: f64 = 0.0;
    let t_guess = gap / v_rel + 20.0 * 3.0 * (d / v_rel.max(1e-9)).min(1.0);
    let max_steps = (t_guess / dt) as u64 + 10_000_000;
    for _ in 0..max_steps {
        sys.step().unwrap();
        let now = (sys.time(), dist(&sys));
        max_overlap = max_overlap.max(d - now.1);
        max_force = max_force.max(sys.particles().force[sys.index_of(0)].norm());
        if t_in.is_none() && prev.1 >= d && now.1 < d {
            let s = (prev.1 - d) / (prev.1 - now.1);
            t_in = Some(prev.0 + s * (now.0 - prev.0));
        } else if t_in.is_some() && prev.1 < d && now.1 >= d {
            let s = (d - prev.1) / (now.1 - prev.1);
            t_out = Some(prev.0 + s * (now.0 - prev.0));
            // a few more steps to be sure the spheres have separated
            for _ in 0..3 {
                sys.step().unwrap();
            }
            break;
        }
        prev = now;
    }
    let (t_in, t_out) = (
        t_in.expect("contact started"),
        t_out.expect("contact ended"),
    );
    Collision {
        restitution: -vrel(&sys) / v0,
        contact_time: t_out - t_in,
        max_overlap,
        max_force,
    }
}

/// Reads a `impact_speed_m_s,e_measured,contact_time_s` CSV from tests/data.
pub fn read_restitution_csv(name: &str) -> Vec<(f64, f64, f64)> {
    let path = format!("{}/tests/data/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    text.lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.trim().parse().unwrap()).collect();
            (v[0], v[1], v[2])
        })
        .collect()
}
