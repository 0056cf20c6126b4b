//! The finite chute end to end on a reduced case (a few hundred spheres, a 0.2 m chute, soft
//! spheres): every charged sphere ends in a bin, off the tray, or is reported as left; the
//! large spheres land further out than the small ones; bad geometry is refused naming the
//! field.

use cases::framework::{self, Mode, RunOptions};
use cases::systems::finite_chute::{FiniteChute, parse_case};
use std::path::Path;

const REDUCED: &str = r#"
version = 1
system = "finite_chute"
name = "reduced"
seed = 7

[materials.ps]
youngs_modulus = 2.9e7
poisson_ratio = 0.33
density = 1050.0
friction = 0.3
restitution = 0.5

[contact]
model = "hertz_restitution"

[[mixture.species]]
name = "d6"
diameter = 0.006
count = 240
material = "ps"

[[mixture.species]]
name = "d14"
diameter = 0.014
count = 16
material = "ps"

[hopper]
width = 0.07
height = 0.16
bottom = 0.05
offset = 0.0
packing = 0.3

[gate]
height = 0.05
open_time = 0.1

[chute]
length = 0.25
angle = 45.0
wall_diameter = 0.004
width = 0.036
material = "ps"

[tray]
level = 0.4
width = 0.5
bins = 10
bin_height = 0.03
start = 0.0

[run]
time_limit = 2.0
settle_speed = 0.1

[output]
sample_interval = 0.005
"#;

fn set(text: &str, key: &str, value: &str) -> String {
    text.lines()
        .map(|l| {
            if l.split('=').next().map(str::trim) == Some(key) {
                format!("{key} = {value}")
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn reduced_case_conserves_mass_and_sorts_by_size() {
    // (b) of the length sweep: a periodic-chute fit (Table 7's beta and alpha) for the 2D solver
    let dir = tempfile::tempdir().unwrap();
    let fit = dir.path().join("fit.json");
    std::fs::write(
        &fit,
        r#"{"effects": ["asymmetric"], "k_D": 0.04,
            "params": {"beta": {"value": 2.0}, "alpha": {"value": 2.1}}}"#,
    )
    .unwrap();
    let text = format!(
        "{REDUCED}\n[compare]\nmodel = {:?}\n",
        fit.display().to_string()
    );
    let case = parse_case(&text, Path::new("reduced.toml")).unwrap();
    let opts = RunOptions {
        out: dir.path().join("out"),
        mode: Mode::Fresh,
        progress: false,
        stop_after: None,
    };
    let o = framework::run::<FiniteChute>(&case, &text, &opts).unwrap();
    let s = o.summary.expect("the run finishes");
    assert!(
        s.mass_balance_ok,
        "{}",
        cases::systems::finite_chute::analyse::summary_text(&s)
    );
    for sp in &s.species {
        assert_eq!(
            sp.in_bins + sp.off_tray + sp.left.iter().sum::<u64>(),
            sp.charged
        );
        // the flow emptied hopper and chute before the time limit
        assert_eq!(sp.left, [0, 0, 0], "{}: left {:?}", sp.name, sp.left);
        assert!(sp.in_bins > 0);
        let total: f64 = sp.fraction.iter().sum();
        assert!((total - 100.0).abs() < 1e-9, "{total}");
    }
    // the source's signature of segregation on the chute (Fig. 39): the large spheres'
    // distribution is narrower, its peak higher, than the small ones'
    let (small, large) = (&s.species[0], &s.species[1]);
    assert!(
        large.peak_height > small.peak_height,
        "peak heights: small {} %, large {} %",
        small.peak_height,
        large.peak_height
    );
    // eq. 4.10: both widths measured, R between 0 and 1 per replica and in the mean
    for sp in &s.species {
        assert!(
            sp.fwhm > 0.0 && sp.fwhms.iter().all(|w| *w > 0.0),
            "{}",
            sp.name
        );
    }
    let r = s.mixing_r.expect("both species deposited");
    assert!(r > 0.0 && r < 1.0 && s.mixing_rs.len() == s.replicas, "{r}");
    let p = s
        .profile
        .as_ref()
        .expect("a layer crossed the mid-chute slice");
    assert!(p.u_avg > 0.0 && p.layer_height > 0.0);
    let l2d = s
        .l_crit_2d
        .unwrap_or_else(|| panic!("2D solver: {:?}", s.l_crit_2d_note));
    assert!(l2d.is_finite() && l2d > 0.0, "{l2d}");
    assert_eq!(s.l_crit_2d_note.as_deref(), Some("asymmetric"));
    assert!(o.dir.join("profile.csv").exists() && o.dir.join("xc.csv").exists());
    // Fig. 39's rescaled view: offset 0 is the large species' peak bin
    let rescaled = std::fs::read_to_string(o.dir.join("mass_fractions_rescaled.csv")).unwrap();
    let zero = rescaled
        .lines()
        .find(|l| l.starts_with("0,"))
        .expect("an offset-0 row");
    let large_at_zero: f64 = zero.split(',').nth(2).unwrap().parse().unwrap();
    assert!((large_at_zero - large.fraction[large.peak_bin - 1]).abs() < 1e-5);
    assert!(!s.ks.is_empty());
}

#[test]
fn bad_geometry_is_refused_naming_the_field() {
    let p = Path::new("reduced.toml");
    let e = parse_case(&set(REDUCED, "level", "0.1"), p)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`tray.level`") && e.contains("below the chute exit"),
        "{e}"
    );
    let e = parse_case(&set(REDUCED, "length", "0.05"), p)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`chute.length`") && e.contains("hopper mouth"),
        "{e}"
    );
    let e = parse_case(&set(REDUCED, "count", "100000"), p)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`hopper.height`") && e.contains("room for the charge"),
        "{e}"
    );
    let gate_low = REDUCED.replace("[gate]\nheight = 0.05", "[gate]\nheight = 0.01");
    let e = parse_case(&gate_low, p).unwrap_err().to_string();
    assert!(
        e.contains("`gate.height`") && e.contains("inside the hopper"),
        "{e}"
    );
    assert!(
        e.contains("reduced.toml:"),
        "the error names file and line: {e}"
    );
    let no_fit = format!("{REDUCED}\n[compare]\nmodel = \"no_such_fit.json\"\n");
    let e = parse_case(&no_fit, p).unwrap_err().to_string();
    assert!(
        e.contains("`compare.model`")
            && e.contains("no_such_fit.json")
            && e.contains("reduced.toml:"),
        "{e}"
    );
}

#[test]
fn a_tray_measured_from_the_exit_is_the_same_tray() {
    // the test's tray at 0.4 m below the hinge, start 0, written from the 0.25 m chute's exit
    let p = Path::new("reduced.toml");
    let hinge = parse_case(REDUCED, p).unwrap();
    let (x_exit, z_exit) = hinge.exit();
    let from_exit = REDUCED
        .replace(
            "[tray]\nlevel = 0.4",
            &format!("[tray]\nrelative_to = \"exit\"\nlevel = {}", 0.4 + z_exit),
        )
        .replace("start = 0.0", &format!("start = {}", -x_exit));
    let exit = parse_case(&from_exit, p).unwrap();
    assert!((exit.tray_level - hinge.tray_level).abs() < 1e-12);
    assert!((exit.tray_start - hinge.tray_start).abs() < 1e-12);
    // a longer chute keeps the fall below its own exit
    let long = parse_case(&set(&from_exit, "length", "2.0"), p).unwrap();
    let (_, z_long) = long.exit();
    assert!((long.tray_level + z_long - (0.4 + z_exit)).abs() < 1e-12);
    // the hinge tray cannot take the 2 m chute: its rim would be above the exit
    let e = parse_case(&set(REDUCED, "length", "2.0"), p)
        .unwrap_err()
        .to_string();
    assert!(e.contains("`tray.level`") && e.contains("hinge"), "{e}");
    // too shallow below the exit, and an unknown anchor, are named
    let e = parse_case(&set(&from_exit, "level", "0.01"), p)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`tray.level`") && e.contains("below the exit"),
        "{e}"
    );
    let e = parse_case(&from_exit.replace("\"exit\"", "\"floor\""), p)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`tray.relative_to`") && e.contains("\"hinge\"") && e.contains("reduced.toml:"),
        "{e}"
    );
}
