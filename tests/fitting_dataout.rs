//! Data out and pictures of a diagnosis: the model CSV (fitting::export) agrees with the fit
//! it was written from, the dataset's `[units]` table round-trips and is checked, and the SVG
//! pictures say which model is which, format their captions, scale the residual map to the
//! largest |residual| and list the history's steps on lines of their own.

use fitting::plot::{
    ModelCurve, fmt_sig, history_svg, profiles_svg, residual_map_svg, residual_scale,
};
use fitting::{Dataset, DiagnoseOptions, FitOptions, fit_model};
use std::path::Path;

fn dataset(name: &str) -> Dataset {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name);
    Dataset::load(&p).unwrap()
}

fn model(names: &[&str]) -> continuum::Model {
    continuum::Model::from_names(names).unwrap()
}

#[test]
fn model_csv_holds_data_model_and_residuals_of_the_fit() {
    let ds = dataset("shared-asymmetric");
    let profiles = ds.profiles().unwrap();
    let fit = fit_model(&ds, &model(&["asymmetric"]), &FitOptions::default()).unwrap();
    let text = fitting::export::model_csv(&profiles, &fit);
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "t_s,y_m,c,c_err,c_model,residual,residual_over_c_err,model"
    );
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    // One row per compared bin and fitted time.
    assert_eq!(rows.len(), fit.n_points);
    let mut chi2 = 0.0;
    for (n, r) in rows.iter().enumerate() {
        let v: Vec<f64> = r[..7].iter().map(|x| x.parse().unwrap()).collect();
        let (i, j) = (n / fit.observed_bins.len(), n % fit.observed_bins.len());
        let k = fit.observed_bins[j];
        assert_eq!(v[0], profiles.times[i + 1]);
        assert_eq!(v[1], profiles.y[k]);
        assert_eq!(v[2], profiles.c[i + 1][k]);
        assert_eq!(v[3], profiles.c_err[i + 1][k]);
        assert_eq!(v[4], fit.model[i][j]);
        assert_eq!(v[5], v[2] - v[4]);
        assert!((v[6] - v[5] / v[3]).abs() < 1e-12);
        assert_eq!(r[7], "asymmetric");
        chi2 += v[6] * v[6];
    }
    // The weighted residuals are those the fit minimised.
    assert!(
        (chi2 - fit.chi2).abs() < 1e-6 * fit.chi2,
        "{chi2} vs {}",
        fit.chi2
    );
}

#[test]
fn dataset_units_table_is_written_and_checked() {
    let ds = dataset("shared-control");
    let dir = tempfile::tempdir().unwrap();
    ds.write(dir.path()).unwrap();
    let toml = std::fs::read_to_string(dir.path().join("dataset.toml")).unwrap();
    assert!(toml.contains("[units]"), "{toml}");
    assert!(toml.contains("t = \"s\"") && toml.contains("gamma_dot = \"1/s\""));
    let back = Dataset::load(dir.path()).unwrap();
    assert_eq!(back.rows, ds.rows);
    // Another unit than the reader's is an error that names the key and the allowed unit.
    let bad = toml.replace("t = \"s\"", "t = \"ms\"");
    std::fs::write(dir.path().join("dataset.toml"), bad).unwrap();
    let err = Dataset::load(dir.path()).unwrap_err().to_string();
    assert!(
        err.contains("dataset.toml") && err.contains("`t` = \"ms\"") && err.contains("\"s\""),
        "{err}"
    );
    let unknown = toml.replace("t = \"s\"", "t = \"s\"\nspeed = \"m/s\"");
    std::fs::write(dir.path().join("dataset.toml"), unknown).unwrap();
    let err = Dataset::load(dir.path()).unwrap_err().to_string();
    assert!(
        err.contains("`speed`") && err.contains("not a column"),
        "{err}"
    );
}

/// The text of every `<text>` element of an SVG document.
fn texts(svg: &str) -> Vec<String> {
    svg.split("<text")
        .skip(1)
        .map(|s| {
            let a = s.find('>').unwrap() + 1;
            let b = s.find("</text>").unwrap();
            s[a..b].to_string()
        })
        .collect()
}

#[test]
fn pictures_name_each_model_format_captions_and_scale_the_residual_map() {
    let ds = dataset("shared-asymmetric");
    let profiles = ds.profiles().unwrap();
    let height = ds.height;
    let auto = fitting::diagnose_auto(&ds, &model(&[]), &DiagnoseOptions::default()).unwrap();
    assert!(auto.history.len() >= 2);
    let (first, last) = (&auto.history[0].base, auto.final_fit());
    let curves = [
        ModelCurve {
            label: "source's model `linear`".into(),
            fit: first,
            dashed: true,
            colour: "#ff7f0e".into(),
        },
        ModelCurve {
            label: "final model `asymmetric`".into(),
            fit: last,
            dashed: false,
            colour: "#d62728".into(),
        },
    ];
    let svg = profiles_svg(&profiles, &curves, height, "t");
    let t = texts(&svg);
    // One legend entry per series, each saying which model.
    for label in [
        "data (1 sigma bars)",
        "source's model `linear`",
        "final model `asymmetric`",
    ] {
        assert_eq!(t.iter().filter(|x| *x == label).count(), 1, "{label}");
    }
    // The legend symbol of a model is a line (dashed for the source's), of the data a dot.
    let legend = &svg[..svg.find("final model").unwrap()];
    assert!(legend.contains("stroke-dasharray") && legend.contains("<circle"));
    // Captions carry three significant digits.
    let captions: Vec<&String> = t.iter().filter(|x| x.starts_with("c at t = ")).collect();
    let picks = fitting::plot::panel_times(first.model.len());
    assert_eq!(captions.len(), picks.len());
    assert_eq!(*picks.last().unwrap(), first.model.len() - 1);
    for (x, &i) in captions.into_iter().zip(&picks) {
        let want = format!("c at t = {} s", fmt_sig(profiles.times[i + 1], 3));
        assert_eq!(*x, want);
        assert!(x.len() <= "c at t = 0.123 s".len() + 3, "{x}");
    }
    // Error bars are drawn after (over) the data dots of each panel.
    let last_dot = svg.rfind("<circle").unwrap();
    let last_bar = svg.rfind("stroke=\"#222222\"").unwrap();
    assert!(last_bar > last_dot);

    // The residual map of the start model: its colour bar ends at +-max |residual|.
    let r = &auto.history[0].residuals;
    let max = r.map.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(max > 4.0, "the start model misfits: {max}");
    assert_eq!(residual_scale(r), max);
    let svg = residual_map_svg(r, height, "r");
    let t = texts(&svg);
    let top = format!("+{}", fmt_sig(max, 3));
    let bottom = format!("-{}", fmt_sig(max, 3));
    assert!(t.contains(&top) && t.contains(&bottom), "{t:?}");
    assert!(t.iter().any(|x| x == "(data - model) / c_err"));
    // Some cell is fully saturated (the largest residual), none beyond.
    assert!(svg.contains("fill=\"#ff0000\"") || svg.contains("fill=\"#0000ff\""));

    // The history lists each step on its own line.
    let svg = history_svg(&auto.steps, "h");
    let lines: Vec<&str> = svg
        .lines()
        .filter(|l| l.contains(">step ") && l.contains("chi2_red = "))
        .collect();
    assert_eq!(lines.len(), auto.steps.len());
    let ys: Vec<String> = lines
        .iter()
        .map(|l| {
            l.split("y=\"")
                .nth(1)
                .unwrap()
                .split('"')
                .next()
                .unwrap()
                .into()
        })
        .collect();
    let mut uniq = ys.clone();
    uniq.dedup();
    assert_eq!(uniq.len(), ys.len(), "steps share a line: {ys:?}");
    assert!(lines[1].contains("+ asymmetric"), "{}", lines[1]);
}
