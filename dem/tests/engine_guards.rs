//! Guards: too large a time step, excessive overlap, leaving a non-periodic box, NaN; the
//! error names particle, step and time, and the last checkpoint stays intact.

use dem::{
    CheckpointWriter, ContactLaw, DemError, Material, SimBox, Sphere, System, SystemBuilder,
};

fn two_spheres(v: f64, limit: f64) -> SystemBuilder {
    let mut b = SystemBuilder::new(SimBox::new([-0.01; 3], [0.01; 3], [false; 3]));
    let m = b.material(Material::new(5e6, 0.3, 2500.0)).unwrap();
    b.contact_law(ContactLaw::hertz_restitution())
        .overlap_limit(limit)
        .time_step(1e-6);
    b.add_sphere(Sphere::new([-0.0011, 0.0, 0.0], 1e-3, m).with_velocity([v, 0.0, 0.0]));
    b.add_sphere(Sphere::new([0.0011, 0.0, 0.0], 1e-3, m).with_velocity([-v, 0.0, 0.0]));
    b
}

#[test]
fn time_step_above_rayleigh_limit_is_refused_unless_forced() {
    let mut b = two_spheres(0.0, 0.5);
    b.time_step(1e-3);
    let e = b.clone().build().unwrap_err();
    assert!(matches!(e, DemError::TimeStepTooLarge { .. }), "{e}");
    assert!(e.to_string().contains("force_time_step"));
    b.force_time_step(true);
    assert!(b.build().is_ok());
    // the default is 1/4 of the Rayleigh time
    let sys = SystemBuilder::new(SimBox::new([-0.01; 3], [0.01; 3], [false; 3]));
    let mut sys = sys;
    let m = sys.material(Material::new(5e6, 0.3, 2500.0)).unwrap();
    sys.add_sphere(Sphere::new([0.0; 3], 1e-3, m));
    let s = sys.build().unwrap();
    let t_r = dem::integrate::rayleigh_time(&Material::new(5e6, 0.3, 2500.0), 1e-3);
    assert!((s.dt() - 0.25 * t_r).abs() < 1e-18);
    assert!((t_r - 1.224e-4).abs() < 1e-6, "Rayleigh time {t_r}");
}

#[test]
fn excessive_overlap_names_particles_step_and_time_and_keeps_checkpoint() {
    let mut sys = two_spheres(3.0, 0.05).build().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("g.ckpt");
    let mut w = CheckpointWriter {
        interval: 10,
        path: path.clone(),
    };
    let e = sys.run(10_000, &mut [&mut w]).unwrap_err();
    match &e {
        DemError::ExcessiveOverlap {
            id_a,
            id_b,
            ratio,
            limit,
            step,
            time,
        } => {
            assert_eq!((*id_a, *id_b), (0, 1));
            assert!(*ratio > *limit && *limit == 0.05);
            assert!(*step > 0 && *time > 0.0);
        }
        other => panic!("unexpected {other}"),
    }
    let msg = e.to_string();
    assert!(
        msg.contains("particles 0 and 1") && msg.contains("step"),
        "{msg}"
    );
    let back = System::read_checkpoint(&path).unwrap();
    assert!(back.step_count() < sys.step_count());
}

#[test]
fn leaving_a_non_periodic_box_is_an_error() {
    let mut b = SystemBuilder::new(SimBox::new([0.0; 3], [0.01; 3], [true, true, false]));
    let m = b.material(Material::new(5e6, 0.3, 2500.0)).unwrap();
    b.time_step(1e-6);
    b.add_sphere(Sphere::new([0.005, 0.005, 0.009], 1e-3, m).with_velocity([0.3, 0.0, 1.0]));
    let mut sys = b.build().unwrap();
    let e = sys.run(100_000, &mut []).unwrap_err();
    match e {
        DemError::LeftBox {
            id,
            axis,
            coordinate,
            hi,
            ..
        } => {
            assert_eq!((id, axis), (0, 2));
            assert!(coordinate > hi);
        }
        other => panic!("unexpected {other}"),
    }
}

#[test]
fn non_finite_state_is_an_error() {
    let mut sys = two_spheres(0.1, 0.5).build().unwrap();
    sys.set_velocity(1, [f64::NAN, 0.0, 0.0], [0.0; 3]);
    let e = sys.step().unwrap_err();
    assert!(matches!(e, DemError::NonFinite { id: 1, .. }), "{e}");
}

#[test]
fn bad_set_up_values_are_named() {
    let mut b = SystemBuilder::new(SimBox::new([0.0; 3], [0.01; 3], [false; 3]));
    let e = b.material(Material::new(5e6, 0.7, 2500.0)).unwrap_err();
    assert!(e.to_string().contains("material[0].poisson_ratio"), "{e}");
    let m = b.material(Material::new(5e6, 0.3, 2500.0)).unwrap();
    b.add_sphere(Sphere::new([0.02, 0.005, 0.005], 1e-3, m));
    let e = b.build().unwrap_err();
    assert!(e.to_string().contains("particle[0].position[0]"), "{e}");
    let mut b = SystemBuilder::new(SimBox::new([0.0; 3], [0.004; 3], [true; 3]));
    let m = b.material(Material::new(5e6, 0.3, 2500.0)).unwrap();
    b.add_sphere(Sphere::new([0.002; 3], 1e-3, m));
    assert!(matches!(b.build(), Err(DemError::BoxTooSmall { .. })));
    let mut b = SystemBuilder::new(SimBox::new([0.0; 3], [0.01; 3], [false; 3]));
    let m = b.material(Material::new(5e6, 0.3, 2500.0)).unwrap();
    let mut law = ContactLaw::elastic();
    law.tangential_damping = true;
    b.contact_law(law)
        .add_sphere(Sphere::new([0.005; 3], 1e-3, m));
    assert!(matches!(b.build(), Err(DemError::IncompatibleModel(_))));
}
