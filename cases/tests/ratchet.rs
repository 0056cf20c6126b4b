//! The vibrated ratchet (section 5.2 of the source) on a reduced device: a flat base gives
//! no net drift within its error, a sawtooth base at the source's `h/d = 0.78` (the minimum
//! of its Fig. 68) drives both species in the negative direction (towards the steep sides)
//! beyond three errors, as the source reports; bad input is refused naming the field.
//!
//! The reduction (docs/validation.md, "Vibrating ratchet"): the embedded case (the source's
//! device) with 4 teeth instead of 20 (L = 12 d), W = 3 d instead of 5 d, H = 40 d,
//! N_h = 4 layers instead of 10 (432 spheres), 3 s instead of 200 s with the first second
//! left out of the fit. Teeth, Gamma, f, A, a, the mixture and the particles are the source's.

use cases::framework::{self, Mode, RunOptions, System};
use cases::systems::ratchet::{RATCHET_TOML, Ratchet, RatchetSummary};
use std::path::Path;

fn reduced(name: &str, h: f64) -> String {
    let mut t = RATCHET_TOML.to_string();
    for (from, to) in [
        ("name = \"ratchet\"", format!("name = \"{name}\"")),
        ("tooth_height = 0.78", format!("tooth_height = {h:?}")),
        ("teeth = 20", "teeth = 4".into()),
        ("width = 5.0", "width = 3.0".into()),
        ("height = 100.0", "height = 40.0".into()),
        ("layers = 10.0", "layers = 4.0".into()),
        ("duration = 200.0", "duration = 3.0".into()),
        ("transient = 5.0", "transient = 1.0".into()),
        ("blocks = 10", "blocks = 4".into()),
        ("vtk_interval = 10.0", "vtk_interval = 1.0".into()),
        (
            "distribution_interval = 1.0",
            "distribution_interval = 0.5".into(),
        ),
        ("bins = 60", "bins = 8".into()),
    ] {
        assert!(t.contains(from), "the embedded case has no `{from}`");
        t = t.replace(from, &to);
    }
    t
}

fn run(dir: &Path, name: &str, h: f64) -> RatchetSummary {
    let text = reduced(name, h);
    let case = Ratchet::parse(&text, Path::new("reduced.toml")).unwrap();
    assert_eq!(case.particle_count(), 432);
    let out = dir.join(name);
    let opts = RunOptions {
        out: out.clone(),
        mode: Mode::Fresh,
        progress: false,
        stop_after: None,
    };
    let o = framework::run::<Ratchet>(&case, &text, &opts).unwrap();
    // the files: units in the header, every sphere in some bin at every distribution
    let disp = std::fs::read_to_string(out.join("displacement.csv")).unwrap();
    assert!(disp.starts_with("t_s,large_dx_m,large_dx_over_L,large_z_m,small_dx_m"));
    assert_eq!(
        disp.lines().count(),
        1 + 1 + 36,
        "a sample per period and t = 0"
    );
    let dist = std::fs::read_to_string(out.join("distribution.csv")).unwrap();
    let mut at: std::collections::BTreeMap<String, u64> = Default::default();
    for l in dist.lines().skip(1) {
        let f: Vec<&str> = l.split(',').collect();
        *at.entry(f[0].to_string()).or_default() +=
            f[4].parse::<u64>().unwrap() + f[5].parse::<u64>().unwrap();
    }
    assert_eq!(at.len(), 7, "t = 0, 0.5, ..., 3 s");
    assert!(at.values().all(|&n| n == 432), "{at:?}");
    assert!(out.join("vtk/particles.pvd").exists() && out.join("drift.csv").exists());
    o.summary.unwrap()
}

#[test]
fn flat_base_gives_no_drift_and_the_sawtooth_drives_both_species_negative() {
    let tmp = tempfile::tempdir().unwrap();
    let (flat, saw) = std::thread::scope(|s| {
        let f = s.spawn(|| run(tmp.path(), "flat", 0.0));
        let w = s.spawn(|| run(tmp.path(), "saw", 0.78));
        (f.join().unwrap(), w.join().unwrap())
    });
    for sp in &flat.species {
        let d = &sp.drift;
        assert!(
            d.velocity.abs() <= 3.0 * d.velocity_err,
            "flat base, {}: drift {:.3e} +- {:.3e} m/s",
            sp.name,
            d.velocity,
            d.velocity_err
        );
    }
    for sp in &saw.species {
        let d = &sp.drift;
        assert!(
            d.velocity + 3.0 * d.velocity_err < 0.0,
            "sawtooth h/d = 0.78, {}: drift {:.3e} +- {:.3e} m/s, the source's is negative",
            sp.name,
            d.velocity,
            d.velocity_err
        );
    }
    assert_eq!(saw.difference.label, "small - big");
    assert!(saw.difference.extent_of_separation.is_finite());
}

#[test]
fn bad_input_is_refused_naming_the_field() {
    let p = Path::new("reduced.toml");
    let base = reduced("bad", 0.78);
    let e = Ratchet::parse(
        &base.replace("tooth_height = 0.78", "tooth_height = 45.0"),
        p,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("reduced.toml:") && e.contains("`base.tooth_height` = 45"),
        "{e}"
    );
    let e = Ratchet::parse(&base.replace("asymmetry = 0.9", "asymmetry = 1.5"), p)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`base.asymmetry` = 1.5") && e.contains("(0, 1)"),
        "{e}"
    );
    let c = Ratchet::parse(&base.replace("gamma = 2.61", "gamma = 0.9"), p).unwrap();
    assert!(
        c.warnings.len() == 1 && c.warnings[0].contains("no drift is expected"),
        "{:?}",
        c.warnings
    );
}
