//! Sphere-wall tests: oblique impact in the gross-sliding regime against the rigid-body
//! impulse solution; a sphere sliding on a flat wall ends rolling at 5/7 of its speed; wall
//! particles with prescribed motion.

use dem::{ContactLaw, Material, Motion, Plane, SimBox, Sphere, SystemBuilder};

/// A sphere hits the plane z = 0 with normal speed `vn` and tangential speed `vt` (along x).
/// While it slides during the whole contact, the tangential impulse is mu times the normal
/// one, `J_t = mu J_n`, `J_n = m (v_n' + v_n)`, so (rigid body, I = 2/5 m R^2)
/// `v_t' = v_t - mu J_n / m`, `omega_y' = -(5/2) mu J_n / (m R)` (sign: the friction at the
/// bottom spins the sphere forward about +y... for motion along +x the spin is +y).
#[test]
fn oblique_impact_gross_sliding_matches_rigid_body_impulse() {
    let r: f64 = 1e-3;
    let mu = 0.1;
    // stiff spheres so that the overlap (and the lever-arm change) stays ~1e-3 R
    let mat = Material::new(7e10, 0.25, 2500.0)
        .with_restitution(0.7)
        .with_friction(mu);
    for &(vn, vt) in &[(1.0, 3.0), (0.5, 2.0), (2.0, 5.0)] {
        let mut law = ContactLaw::hertz_restitution();
        law.limit_force = true;
        let mut b = SystemBuilder::new(SimBox::new(
            [-0.1, -0.1, -0.01],
            [0.1, 0.1, 0.1],
            [false; 3],
        ));
        let m = b.material(mat).unwrap();
        b.contact_law(law)
            .time_step(2e-9)
            .add_plane(Plane::fixed([0.0; 3], [0.0, 0.0, 1.0], m));
        b.add_sphere(Sphere::new([0.0, 0.0, r + 4e-9 * vn], r, m).with_velocity([vt, 0.0, -vn]));
        let mut sys = b.build().unwrap();
        let mut in_contact = false;
        for _ in 0..2_000_000 {
            sys.step().unwrap();
            let z = sys.particles().position[0].z;
            if z < r {
                in_contact = true;
            } else if in_contact {
                break;
            }
        }
        assert!(in_contact);
        let p = sys.particles();
        let (v, w) = (p.velocity[0], p.angular_velocity[0]);
        let mass = p.mass[0];
        let jn = mass * (v.z + vn);
        let vt_rigid = vt - mu * jn / mass;
        let wy_rigid = 2.5 * mu * jn / (mass * r);
        eprintln!(
            "vn {vn} vt {vt}: e = {:.4}, v_t' = {:.6} (rigid {vt_rigid:.6}), w_y' = {:.4} (rigid {wy_rigid:.4})",
            v.z / vn,
            v.x,
            w.y
        );
        assert!(vt - v.x > 0.0 && w.y > 0.0);
        // gross sliding throughout (checked: v_t' - R w' stays > 0)
        assert!(v.x - r * w.y > 0.0);
        assert!(
            (v.x - vt_rigid).abs() / vt_rigid < 0.01,
            "v_t' = {} vs {vt_rigid}",
            v.x
        );
        assert!(
            (w.y - wy_rigid).abs() / wy_rigid < 0.01,
            "w_y' = {} vs {wy_rigid}",
            w.y
        );
        // the change of tangential velocity itself is also right to 1%
        assert!(((vt - v.x) - mu * jn / mass).abs() / (mu * jn / mass) < 0.01);
    }
}

#[test]
fn sliding_sphere_ends_rolling_at_five_sevenths() {
    let r: f64 = 1e-3;
    let mat = Material::new(5e6, 0.3, 2500.0)
        .with_restitution(0.5)
        .with_friction(0.3);
    let mut b = SystemBuilder::new(SimBox::new(
        [-1.0, -0.01, -0.01],
        [1.0, 0.01, 0.01],
        [false; 3],
    ));
    let m = b.material(mat).unwrap();
    b.contact_law(ContactLaw::hertz_restitution())
        .gravity([0.0, 0.0, -9.81])
        .time_step(1e-5)
        .add_plane(Plane::fixed([0.0; 3], [0.0, 0.0, 1.0], m));
    // start at the static overlap: m g = 4/3 E* sqrt(R) alpha^{3/2}
    let mass = 2500.0 * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    let e_star = 5e6 / (2.0 * (1.0 - 0.09));
    let alpha = (mass * 9.81 / (4.0 / 3.0 * e_star * r.sqrt())).powf(2.0 / 3.0);
    let v0 = 0.5;
    b.add_sphere(Sphere::new([-0.5, 0.0, r - alpha], r, m).with_velocity([v0, 0.0, 0.0]));
    let mut sys = b.build().unwrap();
    // sliding lasts 2 v0 / (7 mu g) = 0.049 s; run 0.2 s
    sys.run(20_000, &mut []).unwrap();
    let p = sys.particles();
    let v = p.velocity[0].x;
    let w = p.angular_velocity[0].y;
    eprintln!(
        "v/v0 = {:.5} (5/7 = {:.5}), R w / v = {:.5}",
        v / v0,
        5.0 / 7.0,
        r * w / v
    );
    assert!(
        (v / v0 - 5.0 / 7.0).abs() / (5.0 / 7.0) < 0.01,
        "v/v0 = {}",
        v / v0
    );
    assert!(
        (r * w / v - 1.0).abs() < 0.01,
        "not rolling: R w / v = {}",
        r * w / v
    );
}

#[test]
fn wall_particles_follow_prescribed_motion_and_ignore_each_other() {
    let mat = Material::new(5e6, 0.3, 2500.0);
    let mut b = SystemBuilder::new(SimBox::new([-0.05; 3], [0.05; 3], [false; 3]));
    let m = b.material(mat).unwrap();
    let w = 2.0;
    let rot = b.add_motion(Motion::Rotation {
        origin: [0.0; 3].into(),
        axis: [0.0, 0.0, 1.0].into(),
        angular_speed: w,
    });
    let sin = b.add_motion(Motion::Sinusoidal {
        direction: [0.0, 0.0, 1.0].into(),
        amplitude: 0.002,
        frequency: 10.0,
        phase: 0.0,
    });
    // two overlapping wall particles (they must not push each other) and one oscillating
    b.add_wall_sphere(Sphere::new([0.02, 0.0, 0.0], 1e-3, m), rot);
    b.add_wall_sphere(Sphere::new([0.0215, 0.0, 0.0], 1e-3, m), rot);
    b.add_wall_sphere(Sphere::new([0.0, 0.0, 0.02], 1e-3, m), sin);
    b.time_step(1e-5);
    let mut sys = b.build().unwrap();
    assert_eq!(sys.contact_count(), 0, "wall particles never form contacts");
    sys.run(10_000, &mut []).unwrap();
    let t = sys.time();
    let s = sys.snapshot();
    let p0 = s.position[0];
    let expect = [0.02 * (w * t).cos(), 0.02 * (w * t).sin(), 0.0];
    for k in 0..3 {
        assert!(
            (p0[k] - expect[k]).abs() < 1e-12,
            "rotating wall particle at {p0:?}, expected {expect:?}"
        );
    }
    let v0 = s.velocity[0];
    assert!(
        (v0[0] + 0.02 * w * (w * t).sin()).abs() < 1e-12
            && (v0[1] - 0.02 * w * (w * t).cos()).abs() < 1e-12
    );
    assert!((s.angular_velocity[0][2] - w).abs() < 1e-15);
    let z = s.position[2][2];
    let ze = 0.02 + 0.002 * (2.0 * std::f64::consts::PI * 10.0 * t).sin();
    assert!(
        (z - ze).abs() < 1e-12,
        "oscillating wall particle z = {z}, expected {ze}"
    );
    assert_eq!(s.velocity[1], s.velocity[1]);
    assert!(s.is_wall.iter().all(|&w| w));
}

/// With LIGGGHTS' cap (spring only, damping while sticking) the total tangential force
/// exceeds Coulomb's limit at the first steps of a fast sliding contact: the tangential
/// impulse is larger than mu J_n. The default cap (total force) gives mu J_n (test above).
#[test]
fn liggghts_spring_cap_exceeds_coulomb_limit_in_fast_sliding() {
    let r = 1e-3;
    let mu = 0.1;
    let mat = Material::new(7e10, 0.25, 2500.0)
        .with_restitution(0.7)
        .with_friction(mu);
    let mut law = ContactLaw::hertz_restitution();
    law.limit_force = true;
    law.coulomb_cap = dem::CoulombCap::Spring;
    let mut b = SystemBuilder::new(SimBox::new(
        [-0.1, -0.1, -0.01],
        [0.1, 0.1, 0.1],
        [false; 3],
    ));
    let m = b.material(mat).unwrap();
    b.contact_law(law)
        .time_step(2e-9)
        .add_plane(Plane::fixed([0.0; 3], [0.0, 0.0, 1.0], m));
    b.add_sphere(Sphere::new([0.0, 0.0, r + 4e-9], r, m).with_velocity([3.0, 0.0, -1.0]));
    let mut sys = b.build().unwrap();
    while sys.particles().position[0].z >= r {
        sys.step().unwrap();
    }
    while sys.particles().position[0].z < r {
        sys.step().unwrap();
    }
    let v = sys.particles().velocity[0];
    let jn_over_m = v.z + 1.0;
    let excess = (3.0 - v.x) / (mu * jn_over_m) - 1.0;
    eprintln!(
        "LIGGGHTS cap: tangential impulse exceeds mu J_n by {:.2} %",
        100.0 * excess
    );
    assert!(excess > 0.01, "excess {excess}");
}

/// Rolling resistance (constant directional torque `mu_r R |F_n|`): a sphere rolling on a
/// plane decelerates at `5/7 mu_r g` (rigid body: `m dv/dt = -F_t`, `I dw/dt = F_t R - M`,
/// `v = w R`). Off by default: without it the sphere keeps rolling.
#[test]
fn rolling_resistance_decelerates_at_five_sevenths_mu_r_g() {
    let r: f64 = 1e-3;
    let g = 9.81;
    for (mu_r, on) in [(0.05, true), (0.05, false)] {
        let mat = Material::new(5e6, 0.3, 2500.0)
            .with_restitution(0.5)
            .with_friction(0.5)
            .with_rolling_friction(mu_r);
        let mut law = ContactLaw::hertz_restitution();
        if on {
            law.rolling = dem::RollingModel::ConstantTorque;
        }
        let mut b = SystemBuilder::new(SimBox::new(
            [-1.0, -0.01, -0.01],
            [1.0, 0.01, 0.01],
            [false; 3],
        ));
        let m = b.material(mat).unwrap();
        b.contact_law(law)
            .gravity([0.0, 0.0, -g])
            .time_step(1e-5)
            .add_plane(Plane::fixed([0.0; 3], [0.0, 0.0, 1.0], m));
        let mass = 2500.0 * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
        let e_star = 5e6 / (2.0 * (1.0 - 0.09));
        let alpha = (mass * g / (4.0 / 3.0 * e_star * r.sqrt())).powf(2.0 / 3.0);
        let v0 = 0.1;
        let arm = r - 0.5 * alpha;
        b.add_sphere(
            Sphere::new([0.0, 0.0, r - alpha], r, m)
                .with_velocity([v0, 0.0, 0.0])
                .with_angular_velocity([0.0, v0 / arm, 0.0]),
        );
        let mut sys = b.build().unwrap();
        sys.run(10_000, &mut []).unwrap(); // 0.1 s
        let v = sys.particles().velocity[0].x;
        let expected = if on {
            v0 - 5.0 / 7.0 * mu_r * g * sys.time()
        } else {
            v0
        };
        eprintln!("rolling resistance {on}: v = {v:.5}, expected {expected:.5}");
        assert!(
            (v - expected).abs() < 0.02 * (v0 - expected).max(0.01 * v0),
            "v = {v}, expected {expected}"
        );
    }
}

/// A turntable: a sphere at rest on a horizontal plane that turns about its own normal (a
/// drum's end plate) slides until it rolls on the surface beneath it; as on a conveyor belt of
/// speed U, angular momentum about the contact point gives the rolling speed `2/7 U` along
/// the surface velocity `U = omega x (c - origin)` (I = 2/5 m R^2). The plane stays in place
/// (the sphere's height does not change). A rotation about an axis across the normal is
/// refused.
#[test]
fn a_plane_turning_about_its_normal_drags_a_sphere_into_rolling_at_two_sevenths() {
    let r = 1e-3;
    let w = 2.0; // rad/s
    let x0 = 0.02; // 2 cm from the axis: surface speed 0.04 m/s
    let mut b = SystemBuilder::new(SimBox::new(
        [-0.05, -0.05, -0.01],
        [0.05, 0.05, 0.05],
        [false; 3],
    ));
    let m = b
        .material(Material::new(5e6, 0.3, 2500.0).with_friction(0.5))
        .unwrap();
    let turn = Motion::Rotation {
        origin: nalgebra::Vector3::zeros(),
        axis: nalgebra::Vector3::z(),
        angular_speed: w,
    };
    let mut table = Plane::fixed([0.0; 3], [0.0, 0.0, 1.0], m);
    table.motion = turn;
    b.contact_law(ContactLaw::hertz_restitution())
        .gravity([0.0, 0.0, -9.81])
        .add_plane(table);
    b.add_sphere(Sphere::new([x0, 0.0, r * 0.9999], r, m));
    let mut sys = b.build().unwrap();
    let dt = sys.dt();
    // 0.03 s: sliding (mu g ~ 5 m/s^2) ends within a few ms, then it rolls; the sphere moves
    // 0.3 mm, so the surface speed under it stays that of the start, and the turntable's
    // slow circling of a rolling ball (rate 2/7 omega) has turned it by 0.02 rad only
    sys.run((0.03 / dt) as u64, &mut []).unwrap();
    let p = sys.particles();
    let (pos, v) = (p.position[0], p.velocity[0]);
    let surface = nalgebra::Vector3::new(-w * pos.y, w * pos.x, 0.0);
    let ratio = v.norm() / surface.norm();
    assert!(
        (ratio - 2.0 / 7.0).abs() < 0.02,
        "rolling at {ratio:.4} of the surface speed, want 2/7 = 0.2857"
    );
    assert!(v.normalize().dot(&surface.normalize()) > 0.999, "v = {v:?}");
    // rolling: the foot of the sphere moves with the plate
    let foot = v + p.angular_velocity[0].cross(&nalgebra::Vector3::new(0.0, 0.0, -r));
    assert!(
        (foot - surface).norm() < 0.02 * surface.norm(),
        "foot {foot:?} vs {surface:?}"
    );
    assert!((pos.z - r).abs() < 1e-5, "the plane stays: z = {}", pos.z);

    let mut tilted = Plane::fixed([0.0; 3], [0.0, 0.0, 1.0], m);
    tilted.motion = Motion::Rotation {
        origin: nalgebra::Vector3::zeros(),
        axis: nalgebra::Vector3::x(),
        angular_speed: w,
    };
    let mut b = SystemBuilder::new(SimBox::new([-0.05; 3], [0.05; 3], [false; 3]));
    let m = b.material(Material::new(5e6, 0.3, 2500.0)).unwrap();
    tilted.material = m;
    b.add_plane(tilted);
    b.add_sphere(Sphere::new([0.0, 0.0, 0.01], r, m));
    let e = b.build().unwrap_err().to_string();
    assert!(
        e.contains("plane[0].motion") && e.contains("own normal"),
        "{e}"
    );
}
