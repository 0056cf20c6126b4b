//! The project's one SVG writer and its pictures: models against data at each time, the
//! residual map, the error history, and line plots of time series ([`LinePlot`], used by the
//! systems' run folders).
//!
//! A small SVG writer of our own rather than a plotting crate (plotters' SVG back end would
//! also do without system fonts, but its legends draw one style for every series and its
//! text is placed from font metrics it guesses): our pictures need little (lines, dots, bars,
//! cells, text) and SVG text is drawn by the viewer. The files are plain SVG 1.1, written
//! atomically. Conventions every picture keeps: data are dots with one-sigma bars drawn over
//! them (with end caps, so a bar smaller than the dot still shows), models are lines (the
//! start or source's model dashed, the final model solid), one legend entry per series whose
//! symbol is the series' own, and numbers in captions with three significant digits
//! ([`fmt_sig`]).

mod line;
mod svg;

pub use line::{LinePlot, Series};
use svg::*;
pub use svg::{Legend, Svg, fmt_sig, fmt_tick, palette, text_width, ticks};

use crate::data::{DataError, Profiles};
use crate::diagnose::{AutoDiagnosis, Diagnosis, Step};
use crate::fit::Fit;
use crate::residuals::ResidualAnalysis;
use std::path::{Path, PathBuf};

/// A model drawn against the data in [`profiles_svg`].
#[derive(Debug, Clone)]
pub struct ModelCurve<'a> {
    /// Legend text: which model (`source's model `linear + asymmetric``).
    pub label: String,
    /// Its fit (model values on its compared bins at the fitted times).
    pub fit: &'a Fit,
    /// Dashed (the start or source's model) or solid (the final model).
    pub dashed: bool,
    /// Line colour.
    pub colour: String,
}

/// At most this many panels in [`profiles_svg`] (times picked evenly, the last included).
pub const MAX_PANELS: usize = 8;

/// The fitted-time indices (into `fit.model`, i.e. `profiles.times[i + 1]`) of the panels
/// of [`profiles_svg`] for `n` fitted times.
pub fn panel_times(n: usize) -> Vec<usize> {
    if n <= MAX_PANELS {
        (0..n).collect()
    } else {
        (0..MAX_PANELS)
            .map(|k| k * (n - 1) / (MAX_PANELS - 1))
            .collect()
    }
}

/// Models (lines) against the data (dots with one-sigma bars) at the fitted times: one panel
/// per time (at most [`MAX_PANELS`]), `c` across, height up. `profiles` is the dataset's full
/// gridded view; bins no model compared are drawn as open circles.
pub fn profiles_svg(
    profiles: &Profiles,
    curves: &[ModelCurve<'_>],
    height: f64,
    title: &str,
) -> String {
    let nt = curves
        .iter()
        .map(|m| m.fit.model.len())
        .min()
        .unwrap_or(0)
        .min(profiles.times.len().saturating_sub(1));
    let picks = panel_times(nt);
    let cols = picks.len().clamp(1, 4);
    let rows = picks.len().div_ceil(cols).max(1);
    let (pw, ph) = (230.0, 210.0);
    let (ml, mt) = (50.0, 40.0);
    let width = ml + cols as f64 * pw + 10.0;
    let nb = profiles.n_bins();
    let compared: Vec<bool> = (0..nb)
        .map(|k| curves.iter().any(|m| m.fit.observed_bins.contains(&k)))
        .collect();
    let mut legend = vec![Legend {
        label: "data (1 sigma bars)".into(),
        colour: DATA_COLOUR.into(),
        symbol: Symbol::DotWithBar,
    }];
    if compared.iter().any(|c| !c) {
        legend.push(Legend {
            label: "data not compared (boundary layer)".into(),
            colour: DATA_COLOUR.into(),
            symbol: Symbol::Ring,
        });
    }
    for m in curves {
        legend.push(Legend {
            label: m.label.clone(),
            colour: m.colour.clone(),
            symbol: if m.dashed {
                Symbol::Dashed
            } else {
                Symbol::Line
            },
        });
    }
    // Lay the legend out once to know its height.
    let mut probe = Svg::new(width, 100.0);
    let legend_bottom = probe.legend_rows(10.0, 44.0, width - 20.0, &legend);
    let top = legend_bottom + 4.0 - mt;
    let mut svg = Svg::new(width, mt + top + rows as f64 * ph + 10.0);
    svg.text(10.0, 22.0, 15.0, "start", title);
    svg.legend_rows(10.0, 44.0, width - 20.0, &legend);
    // Model value of curve `m` at fitted time `i`, bin `k`.
    let value = |m: &ModelCurve<'_>, i: usize, k: usize| {
        m.fit
            .observed_bins
            .iter()
            .position(|&b| b == k)
            .map(|j| m.fit.model[i][j])
    };
    // A common c range over the data and the models.
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for &i in &picks {
        for k in 0..nb {
            let (c, e) = (profiles.c[i + 1][k], profiles.c_err[i + 1][k]);
            lo = lo.min(c - e);
            hi = hi.max(c + e);
            for m in curves {
                if let Some(v) = value(m, i, k).filter(|v| v.is_finite()) {
                    lo = lo.min(v);
                    hi = hi.max(v);
                }
            }
        }
    }
    lo = lo.min(0.0);
    hi = hi.max(1.0);
    for (p, &i) in picks.iter().enumerate() {
        let (r, c) = (p / cols, p % cols);
        let x0 = ml + c as f64 * pw;
        let y0 = mt + top + r as f64 * ph;
        let (w, h) = (pw - 40.0, ph - 45.0);
        let px = |v: f64| x0 + (v - lo) / (hi - lo) * w;
        let py = |y: f64| y0 + h - y / height * h;
        svg.rect(x0, y0, w, h, "#fafafa", Some("#888888"));
        for t in ticks(lo, hi, 4) {
            svg.line(px(t), y0 + h, px(t), y0 + h + 4.0, "#444444", 1.0);
            svg.text(px(t), y0 + h + 15.0, 10.0, "middle", &fmt_tick(t));
        }
        if c == 0 {
            for t in ticks(0.0, height, 4) {
                svg.line(x0 - 4.0, py(t), x0, py(t), "#444444", 1.0);
                svg.text(x0 - 6.0, py(t) + 3.0, 10.0, "end", &fmt_tick(t));
            }
            svg.vtext(x0 - 38.0, y0 + h / 2.0, 11.0, "y [m]");
        }
        svg.text(
            x0 + w / 2.0,
            y0 + h + 29.0,
            11.0,
            "middle",
            &format!("c at t = {} s", fmt_sig(profiles.times[i + 1], 3)),
        );
        if lo < 1.0 && hi > 1.0 {
            svg.line(px(1.0), y0, px(1.0), y0 + h, "#cccccc", 1.0);
        }
        for m in curves {
            let pts: Vec<(f64, f64)> = (0..nb)
                .filter_map(|k| value(m, i, k).map(|v| (px(v), py(profiles.y[k]))))
                .collect();
            svg.styled_polyline(&pts, &m.colour, 1.6, m.dashed);
        }
        // Markers first, then the bars over them: a bar shorter than a dot still shows.
        for k in 0..nb {
            let (cv, y) = (profiles.c[i + 1][k], py(profiles.y[k]));
            if compared[k] {
                svg.circle(px(cv), y, 2.4, DATA_COLOUR);
            } else {
                svg.ring(px(cv), y, 2.4, DATA_COLOUR);
            }
        }
        for k in 0..nb {
            let (cv, e) = (profiles.c[i + 1][k], profiles.c_err[i + 1][k]);
            svg.hbar(px(cv - e), px(cv + e), py(profiles.y[k]), BAR_COLOUR);
        }
    }
    svg.finish()
}

/// Diverging colour for `s` in `[-1, 1]` (blue, white, red; saturating outside).
fn diverging(s: f64) -> String {
    let s = if s.is_finite() {
        s.clamp(-1.0, 1.0)
    } else {
        0.0
    };
    let (rr, gg, bb) = if s >= 0.0 {
        (255.0, 255.0 * (1.0 - s), 255.0 * (1.0 - s))
    } else {
        (255.0 * (1.0 + s), 255.0 * (1.0 + s), 255.0)
    };
    format!("#{:02x}{:02x}{:02x}", rr as u8, gg as u8, bb as u8)
}

/// The half-range of the residual map's colour scale: the largest `|residual|` (1 when all
/// are zero), so the scale covers every cell.
pub fn residual_scale(a: &ResidualAnalysis) -> f64 {
    let m = a
        .map
        .iter()
        .flatten()
        .filter(|r| r.is_finite())
        .fold(0.0f64, |m, r| m.max(r.abs()));
    if m > 0.0 { m } else { 1.0 }
}

/// The residual map over `(t, y)` in units of `c_err` (red: data above the model, blue:
/// below) on a symmetric colour scale `+-max |residual|` with a labelled colour bar, the
/// systematic regions outlined.
pub fn residual_map_svg(a: &ResidualAnalysis, height: f64, title: &str) -> String {
    let nt = a.times.len();
    let nb = a.y.len();
    let (ml, mt, w, h) = (60.0, 40.0, 560.0, 360.0);
    let mut svg = Svg::new(ml + w + 130.0, mt + h + 60.0);
    svg.text(10.0, 22.0, 15.0, "start", title);
    let scale = residual_scale(a);
    let cw = w / nt.max(1) as f64;
    let ch = h / nb.max(1) as f64;
    for i in 0..nt {
        for k in 0..nb {
            let x = ml + i as f64 * cw;
            let y = mt + h - (k + 1) as f64 * ch;
            svg.rect(
                x,
                y,
                cw + 0.3,
                ch + 0.3,
                &diverging(a.map[i][k] / scale),
                None,
            );
        }
    }
    svg.rect(ml, mt, w, h, "none", Some("#444444"));
    for r in &a.regions {
        let i0 = a.times.iter().position(|&t| t == r.t_lo).unwrap_or(0);
        let i1 = a.times.iter().position(|&t| t == r.t_hi).unwrap_or(nt - 1);
        let x = ml + i0 as f64 * cw;
        let y = mt + h - r.y_hi / height * h;
        svg.rect(
            x,
            y,
            (i1 + 1 - i0) as f64 * cw,
            (r.y_hi - r.y_lo) / height * h,
            "none",
            Some("#000000"),
        );
    }
    let step = nt.div_ceil(8).max(1);
    for i in (0..nt).step_by(step) {
        let x = ml + (i as f64 + 0.5) * cw;
        svg.text(x, mt + h + 15.0, 10.0, "middle", &fmt_sig(a.times[i], 3));
    }
    svg.text(ml + w / 2.0, mt + h + 32.0, 11.0, "middle", "t [s]");
    for t in ticks(0.0, height, 5) {
        let y = mt + h - t / height * h;
        svg.line(ml - 4.0, y, ml, y, "#444444", 1.0);
        svg.text(ml - 6.0, y + 3.0, 10.0, "end", &fmt_tick(t));
    }
    svg.vtext(ml - 45.0, mt + h / 2.0, 11.0, "y [m]");
    // Colour bar from +scale (top) to -scale (bottom).
    let bx = ml + w + 30.0;
    for j in 0..80 {
        let s = 1.0 - 2.0 * (j as f64 + 0.5) / 80.0;
        svg.rect(
            bx,
            mt + j as f64 * h / 80.0,
            16.0,
            h / 80.0 + 0.3,
            &diverging(s),
            None,
        );
    }
    svg.rect(bx, mt, 16.0, h, "none", Some("#444444"));
    for f in [1.0, 0.5, 0.0, -0.5, -1.0] {
        let y = mt + (1.0 - f) / 2.0 * h;
        let v = f * scale;
        let label = if f == 0.0 {
            "0".to_string()
        } else {
            format!("{}{}", if v > 0.0 { "+" } else { "" }, fmt_sig(v, 3))
        };
        svg.line(bx + 16.0, y, bx + 20.0, y, "#444444", 1.0);
        svg.text(bx + 22.0, y + 3.0, 10.0, "start", &label);
    }
    svg.vtext(bx + 75.0, mt + h / 2.0, 11.0, "(data - model) / c_err");
    svg.text(
        ml,
        mt + h + 50.0,
        10.0,
        "start",
        &format!(
            "symmetric colour scale: +-{} c_err (the largest |residual|)",
            fmt_sig(scale, 3)
        ),
    );
    svg.finish()
}

/// The error history of the `--auto` loop: `chi^2_red` (log scale, left axis) and RMSE (right
/// axis) at each step; the steps are numbered on the axis and named in a list below the
/// plot, one line each, so long model names never overprint.
pub fn history_svg(steps: &[Step], title: &str) -> String {
    let n = steps.len().max(1);
    let (ml, mt, w, h) = (70.0, 62.0, 520.0, 300.0);
    let list_top = mt + h + 44.0;
    let mut svg = Svg::new(ml + w + 80.0, list_top + 16.0 * n as f64 + 10.0);
    svg.text(10.0, 22.0, 15.0, "start", title);
    svg.legend_rows(
        ml,
        44.0,
        w,
        &[
            Legend {
                label: "chi2_red (left, log scale)".into(),
                colour: FINAL_COLOUR.into(),
                symbol: Symbol::LineDot,
            },
            Legend {
                label: "RMSE of c (right)".into(),
                colour: DATA_COLOUR.into(),
                symbol: Symbol::LineDot,
            },
            Legend {
                label: "chi2_red = 1".into(),
                colour: "#2ca02c".into(),
                symbol: Symbol::Line,
            },
        ],
    );
    svg.rect(ml, mt, w, h, "#fafafa", Some("#888888"));
    let lx = |i: usize| ml + (i as f64 + 0.5) * w / n as f64;
    let chi: Vec<f64> = steps.iter().map(|s| s.chi2_red.max(1e-3).log10()).collect();
    let (clo, chi_hi) = chi.iter().fold((0.0f64, f64::NEG_INFINITY), |(a, b), &v| {
        (a.min(v), b.max(v))
    });
    let chi_hi = chi_hi.max(clo + 1.0);
    let py = |v: f64| mt + h - (v - clo) / (chi_hi - clo) * h;
    for d in (clo.floor() as i64)..=(chi_hi.ceil() as i64) {
        let v = d as f64;
        if v < clo || v > chi_hi {
            continue;
        }
        svg.line(ml - 4.0, py(v), ml + w, py(v), "#dddddd", 1.0);
        svg.text(
            ml - 6.0,
            py(v) + 3.0,
            10.0,
            "end",
            &fmt_sig(10f64.powf(v), 3),
        );
    }
    // chi2_red = 1 reference.
    if (clo..=chi_hi).contains(&0.0) {
        svg.line(ml, py(0.0), ml + w, py(0.0), "#2ca02c", 1.0);
    }
    let pts: Vec<(f64, f64)> = chi
        .iter()
        .enumerate()
        .map(|(i, &v)| (lx(i), py(v)))
        .collect();
    svg.polyline(&pts, FINAL_COLOUR, 2.0);
    for &(x, y) in &pts {
        svg.circle(x, y, 3.5, FINAL_COLOUR);
    }
    let rmax = steps.iter().map(|s| s.rmse).fold(0.0, f64::max).max(1e-12);
    let pr = |v: f64| mt + h - v / rmax * h;
    let pts: Vec<(f64, f64)> = steps
        .iter()
        .enumerate()
        .map(|(i, s)| (lx(i), pr(s.rmse)))
        .collect();
    svg.polyline(&pts, DATA_COLOUR, 2.0);
    for &(x, y) in &pts {
        svg.circle(x, y, 3.5, DATA_COLOUR);
    }
    for t in ticks(0.0, rmax, 4) {
        svg.line(ml + w, pr(t), ml + w + 4.0, pr(t), "#444444", 1.0);
        svg.text(ml + w + 6.0, pr(t) + 3.0, 10.0, "start", &fmt_tick(t));
    }
    svg.vtext(ml - 50.0, mt + h / 2.0, 11.0, "chi2_red (log scale)");
    svg.vtext(ml + w + 62.0, mt + h / 2.0, 11.0, "RMSE of c");
    for i in 0..steps.len() {
        svg.text(lx(i), mt + h + 16.0, 10.0, "middle", &i.to_string());
    }
    svg.text(ml + w / 2.0, mt + h + 32.0, 11.0, "middle", "step");
    for (i, s) in steps.iter().enumerate() {
        let what = match &s.added {
            Some(a) => format!("+ {a}: `{}`", s.effects.join(" + ")),
            None => format!("`{}`", s.effects.join(" + ")),
        };
        svg.text(
            ml,
            list_top + 16.0 * i as f64,
            10.0,
            "start",
            &format!(
                "step {i}: {what}, chi2_red = {}, RMSE = {}",
                fmt_sig(s.chi2_red, 3),
                fmt_sig(s.rmse, 3)
            ),
        );
    }
    svg.finish()
}

/// The pictures of a diagnosis written by [`write_plots`] and [`write_plots_named`].
fn diagnosis_pictures(
    profiles: &Profiles,
    height: f64,
    first: &Diagnosis,
    last: &Diagnosis,
    steps: Option<&[Step]>,
    start_name: &str,
) -> Vec<(String, String)> {
    let effects = |f: &Fit| f.effects.join(" + ");
    let same = std::ptr::eq(first, last);
    let mut curves = Vec::new();
    if same {
        curves.push(ModelCurve {
            label: format!("model `{}`", effects(&first.base)),
            fit: &first.base,
            dashed: false,
            colour: FINAL_COLOUR.into(),
        });
    } else {
        curves.push(ModelCurve {
            label: format!("{start_name} `{}`", effects(&first.base)),
            fit: &first.base,
            dashed: true,
            colour: START_COLOUR.into(),
        });
        curves.push(ModelCurve {
            label: format!("final model `{}`", effects(&last.base)),
            fit: &last.base,
            dashed: false,
            colour: FINAL_COLOUR.into(),
        });
    }
    let title = if same {
        format!(
            "model against data, chi2_red = {}",
            fmt_sig(first.base.chi2_red, 3)
        )
    } else {
        format!(
            "models against data: chi2_red {} ({start_name}) -> {} (final model)",
            fmt_sig(first.base.chi2_red, 3),
            fmt_sig(last.base.chi2_red, 3)
        )
    };
    let mut files = vec![(
        "profiles.svg".to_string(),
        profiles_svg(profiles, &curves, height, &title),
    )];
    let final_word = if same { "model" } else { "final model" };
    files.push((
        "residuals.svg".to_string(),
        residual_map_svg(
            &last.residuals,
            height,
            &format!(
                "residuals of the {final_word} `{}`, systematic regions outlined",
                effects(&last.base)
            ),
        ),
    ));
    if !same {
        files.push((
            "residuals_start.svg".to_string(),
            residual_map_svg(
                &first.residuals,
                height,
                &format!(
                    "residuals of the {start_name} `{}`, systematic regions outlined",
                    effects(&first.base)
                ),
            ),
        ));
    }
    if let Some(steps) = steps {
        files.push((
            "history.svg".to_string(),
            history_svg(steps, "error history of the automatic diagnosis"),
        ));
    }
    files
}

fn write_all(dir: &Path, files: Vec<(String, String)>) -> Result<Vec<PathBuf>, DataError> {
    std::fs::create_dir_all(dir).map_err(|source| DataError::Write {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut out = Vec::new();
    for (name, text) in files {
        let p = dir.join(name);
        crate::data::write_atomic(&p, text.as_bytes())?;
        out.push(p);
    }
    Ok(out)
}

/// Writes `profiles.svg` (the model against the data; with `auto` the start model dashed and
/// the final model solid) and `residuals.svg` (of the final model) for a diagnosis, and with
/// `auto` also `residuals_start.svg` (of the start model, when the loop added something) and
/// `history.svg`, into `dir`; returns the paths written. `profiles` is the dataset's full
/// gridded view.
pub fn write_plots(
    dir: &Path,
    profiles: &Profiles,
    height: f64,
    diagnosis: &Diagnosis,
    auto: Option<&AutoDiagnosis>,
) -> Result<Vec<PathBuf>, DataError> {
    let files = match auto {
        Some(a) => diagnosis_pictures(
            profiles,
            height,
            &a.history[0],
            diagnosis,
            Some(&a.steps),
            "start model",
        ),
        None => diagnosis_pictures(profiles, height, diagnosis, diagnosis, None, "start model"),
    };
    write_all(dir, files)
}

/// [`write_plots`] of an automatic diagnosis whose first model has a name of its own
/// (`source's model` in the systems' runs).
pub fn write_plots_named(
    dir: &Path,
    profiles: &Profiles,
    height: f64,
    auto: &AutoDiagnosis,
    start_name: &str,
) -> Result<Vec<PathBuf>, DataError> {
    let files = diagnosis_pictures(
        profiles,
        height,
        &auto.history[0],
        auto.last(),
        Some(&auto.steps),
        start_name,
    );
    write_all(dir, files)
}

/// Writes `profiles.svg` (the model against the data) and `residuals.svg` (its residual map)
/// of one fit into `dir`; returns the paths written. `profiles` is the dataset's full gridded
/// view.
pub fn write_fit_plots(
    dir: &Path,
    profiles: &Profiles,
    height: f64,
    fit: &Fit,
) -> Result<Vec<PathBuf>, DataError> {
    let effects = fit.effects.join(" + ");
    let curve = ModelCurve {
        label: format!("model `{effects}`"),
        fit,
        dashed: false,
        colour: FINAL_COLOUR.into(),
    };
    let residuals = crate::residuals::analyse(
        &profiles.select_bins(&fit.observed_bins),
        &fit.model,
        height,
    );
    let files = vec![
        (
            "profiles.svg".to_string(),
            profiles_svg(
                profiles,
                &[curve],
                height,
                &format!(
                    "model against data, chi2_red = {}",
                    fmt_sig(fit.chi2_red, 3)
                ),
            ),
        ),
        (
            "residuals.svg".to_string(),
            residual_map_svg(
                &residuals,
                height,
                &format!("residuals of the model `{effects}`, systematic regions outlined"),
            ),
        ),
    ];
    write_all(dir, files)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_escaped_and_document_is_closed() {
        let mut s = Svg::new(10.0, 10.0);
        s.text(1.0, 1.0, 10.0, "start", "a < b & c");
        let d = s.finish();
        assert!(d.contains("a &lt; b &amp; c"));
        assert!(d.trim_end().ends_with("</svg>"));
        assert_eq!(d.matches("<svg").count(), 1);
    }

    #[test]
    fn ticks_are_round_and_inside() {
        assert_eq!(ticks(0.0, 1.0, 4), vec![0.0, 0.5, 1.0]);
        assert_eq!(
            ticks(0.0, 1.0, 8),
            vec![0.0, 0.2, 0.4, 0.6000000000000001, 0.8, 1.0]
        );
        // 0.03 / 0.01 is 2.9999999999999996 in floating point: the end tick is kept.
        assert_eq!(ticks(0.0, 0.03, 4).len(), 4);
    }

    #[test]
    fn diverging_colours_saturate_and_are_white_at_zero() {
        assert_eq!(diverging(0.0), "#ffffff");
        assert_eq!(diverging(1.0), "#ff0000");
        assert_eq!(diverging(-3.0), "#0000ff");
    }

    #[test]
    fn captions_have_three_significant_digits() {
        assert_eq!(fmt_sig(0.20976267355271302, 3), "0.21");
        assert_eq!(fmt_sig(12.345, 3), "12.3");
        assert_eq!(fmt_sig(-20.3456, 3), "-20.3");
        assert_eq!(fmt_sig(6.0, 3), "6");
        assert_eq!(fmt_sig(1234.6, 3), "1235");
        assert_eq!(fmt_sig(2.5e-5, 3), "2.50e-5");
        assert_eq!(fmt_sig(0.0, 3), "0");
    }

    #[test]
    fn line_plot_legend_symbols_match_the_series() {
        let p = LinePlot {
            title: "a < b".into(),
            x_label: "t".into(),
            y_label: "IS".into(),
            series: vec![
                Series {
                    label: "line".into(),
                    points: vec![(0.0, 0.0), (1.0, 1.0)],
                    colour: palette(0),
                    dashed: false,
                    markers: false,
                },
                Series {
                    label: "dots".into(),
                    points: vec![(0.0, 1.0), (1.0, f64::NAN)],
                    colour: palette(1),
                    dashed: false,
                    markers: true,
                },
            ],
            vlines: vec![(0.5, "t95".into())],
        };
        let s = p.svg();
        // One polyline for the line series (its legend symbol is a <line>), one dot for the
        // finite point of the marker series plus one in its legend entry.
        assert_eq!(s.matches("<polyline").count(), 1);
        assert_eq!(s.matches("<circle").count(), 2);
        let legend_dot = s.rfind("<circle").unwrap();
        assert!(s[legend_dot..].contains(">dots</text>"));
        assert!(s.contains("a &lt; b") && s.ends_with("</svg>\n"));
        assert_eq!(ticks(0.0, 1.0, 5).len(), 6);
    }
}
