//! The reduced rotating drum (docs/validation.md, "Rotating drum"): a 5 cm drum, 6.5 mm
//! deep (two to three particle layers), end plates turning with the drum (the default),
//! particles of 2 and 3 mm of
//! a material a thirtieth as stiff as the source's "soft" one (E = 1 MPa), turning at
//! 25 RPM (Froude number 0.017, rolling regime) for 3 revolutions from a mixed start; a
//! vorticity table of 6 phases from one revolution, cut-off 3 1/s (the table of one
//! revolution of 600 particles is noisier than the source's: with 0.3 1/s, 84 % of the
//! particles were "in the layer").
//! Checks: the bidisperse bed segregates (IS rises), the unbaffled drum's layer-pass
//! distribution peaks near 0.5 rotations per pass (Fig. 17), and bad input is refused with
//! the field named.

use cases::framework::{self, Mode, RunOptions};
use cases::systems::drum::{DRUM_TOML, Drum, case};
use std::path::Path;

fn reduced() -> String {
    DRUM_TOML
        .replace("diameter = 0.138 ", "diameter = 0.05 ")
        .replace("depth = 0.015 ", "depth = 0.0065 ")
        .replace("rpm = 6.0", "rpm = 25.0")
        .replace("youngs_modulus = 3.0e7", "youngs_modulus = 1.0e6")
        .replace("yield_stress = 3.0e5", "yield_stress = 1.0e4")
        .replace("revolutions = 10.0", "revolutions = 3.0")
        .replace("settle_revolutions = 1.0", "settle_revolutions = 0.5")
        .replace("table_revolutions = 2.0", "table_revolutions = 1.0")
        .replace("state = \"segregated\"", "state = \"mixed\"")
        .replace("name = \"drum\"", "name = \"reduced\"")
        .replace("phases = 12 ", "phases = 6 ")
        .replace("cutoff = 0.3 ", "cutoff = 3.0 ")
}

#[test]
fn reduced_drum_segregates_and_passes_the_layer_twice_a_revolution() {
    let text = reduced();
    let c = case::parse(&text, Path::new("reduced.toml")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let opts = RunOptions {
        out: dir.path().join("out"),
        mode: Mode::Fresh,
        progress: false,
        stop_after: None,
    };
    let o = framework::run::<Drum>(&c, &text, &opts).unwrap();
    let s = o.summary.expect("the run completes");
    let r = &s.replicas[0];
    // Segregation from the mixed start: IS of the last half well above the initial IS.
    assert!(
        r.is_asymptotic > r.is_initial + 0.05,
        "IS did not rise: {} -> {} (asymptotic {})",
        r.is_initial,
        r.is_final,
        r.is_asymptotic
    );
    // Fig. 17: the unbaffled drum's layer passes peak near 0.5 rotations per pass: the
    // interval between two entries of a particle, and the mean over all particles.
    let p = r.passes.expect("layer passes counted");
    assert!(
        (p.interval_peak_position - 0.5).abs() <= 0.15,
        "entry intervals peak at {} rotations ({p:?})",
        p.interval_peak_position
    );
    assert!(
        (1.0 / p.mean_passes_per_rotation - 0.5).abs() <= 0.15,
        "{} passes per rotation ({p:?})",
        p.mean_passes_per_rotation
    );
    assert!(p.no_pass_fraction < 0.2, "{p:?}");
    // The files of the run.
    for f in [
        "mixing.csv",
        "layer_passes.csv",
        "layer_pass_distribution.csv",
        "velocity_phase_000.csv",
        "layer_pass_intervals.csv",
        "summary.json",
    ] {
        assert!(o.dir.join(f).is_file(), "{f} missing");
    }
}

#[test]
fn bad_drum_input_is_refused_with_the_field() {
    let p = Path::new("reduced.toml");
    let e = case::parse(&reduced().replace("fill = 0.5", "fill = 0.0"), p)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("reduced.toml:") && e.contains("drum.fill"),
        "{e}"
    );
    let e = case::parse(&reduced().replace("rpm = 25.0", "rpm = 400.0"), p)
        .unwrap_err()
        .to_string();
    assert!(e.contains("drum.rpm") && e.contains("centrifuges"), "{e}");
    let text = reduced()
        .replace("shape = \"none\"", "shape = \"S\"")
        .replace("length = 0.5", "length = 1.0");
    let e = case::parse(&text, p).unwrap_err().to_string();
    assert!(
        e.contains("baffle.length") && e.contains("drum wall"),
        "{e}"
    ); // end plates: the two choices, and none in a periodic drum
    let plates = |v: &str| {
        reduced().replace(
            "axial = \"walled\"",
            &format!("axial = \"walled\"\nend_plates = \"{v}\""),
        )
    };
    assert_eq!(
        case::parse(&plates("frictionless"), p).unwrap().end_plates,
        case::EndPlates::Frictionless
    );
    assert_eq!(
        case::parse(&reduced(), p).unwrap().end_plates,
        case::EndPlates::Turning
    );
    let e = case::parse(&plates("glued"), p).unwrap_err().to_string();
    assert!(
        e.contains("drum.end_plates") && e.contains("\"turning\""),
        "{e}"
    );
    let text = plates("turning").replace("axial = \"walled\"", "axial = \"periodic\"");
    let e = case::parse(&text, p).unwrap_err().to_string();
    assert!(
        e.contains("drum.end_plates") && e.contains("periodic"),
        "{e}"
    );
}
