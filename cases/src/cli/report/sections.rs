//! The sections of the report page, each from the JSON the commands write (absent files
//! say so in their section).

use super::html::{base64, esc, interval, num, scalar, scalar_text};
use anyhow::Context;
use serde_json::Value;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

pub(super) fn section_summary(
    h: &mut String,
    txt: Option<&str>,
    summary: Option<&Value>,
    fit: Option<&Value>,
    diagnosis: Option<&Value>,
) {
    h.push_str("<section id=\"summary\">\n<h2>Summary</h2>\n");
    let mut any = false;
    if let Some(v) = diagnosis
        .and_then(|d| d.get("summary"))
        .and_then(Value::as_str)
    {
        let verdict = diagnosis
            .and_then(|d| d.get("verdict"))
            .and_then(Value::as_str)
            .unwrap_or("");
        let model = diagnosis
            .and_then(|d| d.get("final").or_else(|| d.get("base")))
            .map(effects)
            .unwrap_or_else(|| "?".into());
        let _ = writeln!(
            h,
            "<p class=\"verdict {}\"><b>verdict</b> of the diagnosis on model <code>{}</code>: {}</p>",
            esc(verdict),
            esc(&model),
            esc(v)
        );
        any = true;
    }
    if let Some(f) = fit {
        let _ = writeln!(
            h,
            "<p>fit.json: model <code>{}</code>, chi2_red = {}, RMSE = {} (in c), {} fitted values, {} parameters</p>",
            esc(&effects(f)),
            num(f.get("chi2_red")),
            num(f.get("rmse")),
            num(f.get("n_points")),
            num(f.get("n_params"))
        );
        any = true;
    }
    if let Some(t) = txt {
        let _ = writeln!(h, "<pre class=\"summary\">{}</pre>", esc(t));
        any = true;
    }
    if let Some(run) = summary
        .and_then(|s| s.get("run"))
        .and_then(Value::as_object)
    {
        h.push_str("<table class=\"facts\"><caption>run facts (summary.json)</caption>\n");
        for (k, v) in run {
            if !v.is_object() && !v.is_array() {
                let _ = writeln!(h, "<tr><th>{}</th><td>{}</td></tr>", esc(k), scalar(v));
            }
        }
        h.push_str("</table>\n");
        any = true;
    }
    if !any {
        h.push_str("<p class=\"absent\">no summary.txt, summary.json, fit.json or diagnosis.json in this folder</p>\n");
    }
    h.push_str("</section>\n");
}

fn effects(fit: &Value) -> String {
    match fit.get("effects").and_then(Value::as_array) {
        Some(a) => a
            .iter()
            .map(|e| e.as_str().unwrap_or("?").to_string())
            .collect::<Vec<_>>()
            .join(" + "),
        None => "?".into(),
    }
}

/// Parameter rows (name, value, std_err, ci95, note) of a `params` value: an object by name
/// (`{"beta": {"value": ..}}`) or an array of objects with `name`.
pub(super) fn param_rows(params: &Value) -> Vec<[String; 5]> {
    let one = |name: &str, p: &Value| -> [String; 5] {
        let note = match (p.get("at_bound"), p.get("undetermined")) {
            (Some(b), _) if !b.is_null() => format!("at its {} bound: no interval", scalar_text(b)),
            (_, Some(Value::Bool(true))) => "not determined by the data".into(),
            _ => String::new(),
        };
        [
            name.to_string(),
            num(p.get("value")),
            num(p.get("std_err")),
            interval(p.get("ci95")),
            note,
        ]
    };
    match params {
        Value::Object(m) => m.iter().map(|(k, p)| one(k, p)).collect(),
        Value::Array(a) => a
            .iter()
            .map(|p| one(p.get("name").and_then(Value::as_str).unwrap_or("?"), p))
            .collect(),
        _ => Vec::new(),
    }
}

fn fit_tables(h: &mut String, caption: &str, fit: &Value) {
    let _ = writeln!(
        h,
        "<table class=\"params\"><caption>{} <code>{}</code></caption>\n<tr><th>parameter</th><th>value</th><th>std_err</th><th>95% interval</th><th>note</th></tr>",
        esc(caption),
        esc(&effects(fit))
    );
    for r in param_rows(fit.get("params").unwrap_or(&Value::Null)) {
        let _ = writeln!(
            h,
            "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(&r[0]),
            r[1],
            r[2],
            r[3],
            esc(&r[4])
        );
    }
    h.push_str("</table>\n");
    let _ = writeln!(
        h,
        "<table class=\"gof\"><tr><th>chi2</th><th>chi2_red</th><th>p(chi2)</th><th>RMSE</th><th>AIC</th><th>BIC</th><th>n</th><th>k</th></tr>\n<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr></table>",
        num(fit.get("chi2")),
        num(fit.get("chi2_red")),
        num(fit.get("chi2_p_value")),
        num(fit.get("rmse")),
        num(fit.get("aic")),
        num(fit.get("bic")),
        num(fit.get("n_points")),
        num(fit.get("n_params"))
    );
    if let Some(pr) = fit.get("predictions").and_then(Value::as_object) {
        h.push_str("<table class=\"predictions\"><caption>closed-form predictions</caption>\n<tr><th>prediction</th><th>value</th><th>std_err</th><th>95% interval</th></tr>\n");
        for (key, label) in [
            ("t_S", "t_S [s]"),
            ("f_crit", "f_crit [1/s]"),
            ("L_crit", "L_crit [m]"),
        ] {
            if let Some(p) = pr.get(key) {
                let value = match p.get("value") {
                    Some(Value::Null) | None => "not determined by these data".to_string(),
                    v => num(v),
                };
                let _ = writeln!(
                    h,
                    "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                    esc(label),
                    value,
                    num(p.get("std_err")),
                    interval(p.get("ci95"))
                );
            }
        }
        h.push_str("</table>\n");
    }
}

pub(super) fn section_parameters(h: &mut String, fit: Option<&Value>, diagnosis: Option<&Value>) {
    h.push_str("<section id=\"parameters\">\n<h2>Parameters and intervals</h2>\n");
    let final_fit = diagnosis.and_then(|d| d.get("final"));
    match (fit, final_fit) {
        (None, None) => {
            if let Some(base) = diagnosis.and_then(|d| d.get("base")) {
                fit_tables(h, "diagnosed model", base);
            } else {
                h.push_str(
                    "<p class=\"absent\">no fit.json or diagnosis.json in this folder</p>\n",
                );
            }
        }
        (f, ff) => {
            if let Some(f) = f {
                fit_tables(h, "fitted model (fit.json)", f);
            }
            if let Some(ff) = ff {
                fit_tables(h, "final model of the diagnosis", ff);
            }
        }
    }
    h.push_str("</section>\n");
}

pub(super) fn section_failures(h: &mut String, diagnosis: Option<&Value>) {
    h.push_str("<section id=\"failures\">\n<h2>Where the model fails</h2>\n");
    let Some(d) = diagnosis else {
        h.push_str("<p class=\"absent\">no diagnosis.json in this folder</p>\n</section>\n");
        return;
    };
    // Each step of an automatic diagnosis (`history`), else the one diagnosis.
    let steps: Vec<&Value> = match d.get("history").and_then(Value::as_array) {
        Some(a) if !a.is_empty() => a.iter().collect(),
        _ => vec![d],
    };
    for s in steps {
        let model = s
            .get("effects")
            .map(|_| effects(s))
            .or_else(|| s.get("base").map(effects))
            .unwrap_or_else(|| "?".into());
        let _ = writeln!(h, "<h3>model <code>{}</code></h3>", esc(&model));
        let regions = s.get("regions").and_then(Value::as_array);
        match regions {
            Some(r) if !r.is_empty() => {
                h.push_str("<ul class=\"regions\">\n");
                for reg in r {
                    let text = reg
                        .get("text")
                        .and_then(Value::as_str)
                        .map(str::to_string)
                        .unwrap_or_else(|| reg.to_string());
                    let _ = writeln!(h, "<li>{}</li>", esc(&text));
                }
                h.push_str("</ul>\n");
            }
            _ => h.push_str("<p>no systematic region in the residuals</p>\n"),
        }
        if let Some(sum) = s.get("summary").and_then(Value::as_str) {
            let _ = writeln!(h, "<p class=\"verdict\">{}</p>", esc(sum));
        }
    }
    if let Some(r) = d.get("residuals") {
        h.push_str("<table class=\"runs\"><caption>runs tests of the residuals (last diagnosed model)</caption>\n<tr><th>along</th><th>runs</th><th>expected</th><th>z</th><th>p</th><th>lag-1 autocorrelation</th></tr>\n");
        for (key, along) in [("runs_y", "y"), ("runs_t", "t")] {
            if let Some(t) = r.get(key) {
                let _ = writeln!(
                    h,
                    "<tr><td>{along}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                    num(t.get("runs")),
                    num(t.get("expected")),
                    num(t.get("z")),
                    num(t.get("p_value")),
                    num(t.get("lag1_autocorrelation"))
                );
            }
        }
        h.push_str("</table>\n");
    }
    if let Some(c) = d.get("candidates").and_then(Value::as_array)
        && !c.is_empty()
    {
        h.push_str("<table class=\"candidates\"><caption>candidate effects on the last diagnosed model (best first)</caption>\n<tr><th>effect</th><th>delta AIC</th><th>LR p</th><th>chi2_red</th><th>accepted</th><th>explanation</th></tr>\n");
        for x in c {
            let accepted = x.get("accepted").and_then(Value::as_bool).unwrap_or(false);
            // not refined on the full model: delta AIC at the coarse minimum, an upper bound
            let bound = if x.get("refined").and_then(Value::as_bool) == Some(false) {
                "&le; "
            } else {
                ""
            };
            let _ = writeln!(
                h,
                "<tr class=\"{}\"><td><code>{}</code></td><td>{}{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                if accepted { "accepted" } else { "rejected" },
                esc(x.get("effect").and_then(Value::as_str).unwrap_or("?")),
                bound,
                num(x.get("delta_aic")),
                num(x.get("p_value")),
                num(x.get("chi2_red")),
                if accepted { "yes" } else { "no" },
                esc(x.get("explanation").and_then(Value::as_str).unwrap_or(""))
            );
        }
        h.push_str("</table>\n");
    }
    h.push_str("</section>\n");
}

pub(super) fn section_history(h: &mut String, diagnosis: Option<&Value>, summary: Option<&Value>) {
    h.push_str("<section id=\"history\">\n<h2>Error history</h2>\n");
    let steps = diagnosis
        .and_then(|d| d.get("steps"))
        .or_else(|| {
            summary
                .and_then(|s| s.get("analysis"))
                .and_then(|a| a.get("steps"))
        })
        .and_then(Value::as_array);
    match steps {
        Some(s) if !s.is_empty() => {
            h.push_str("<table class=\"steps\"><tr><th>step</th><th>model</th><th>added</th><th>chi2_red</th><th>RMSE</th><th>AIC</th></tr>\n");
            for (i, st) in s.iter().enumerate() {
                let _ = writeln!(
                    h,
                    "<tr><td>{i}</td><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                    esc(&effects(st)),
                    esc(st.get("added").and_then(Value::as_str).unwrap_or("-")),
                    num(st.get("chi2_red")),
                    num(st.get("rmse")),
                    num(st.get("aic"))
                );
            }
            h.push_str("</table>\n");
            h.push_str(&history_bars(s));
        }
        _ => h.push_str(
            "<p class=\"absent\">no error history in this folder (it comes from \
                         <code>segflow diagnose --auto --json</code> or a run)</p>\n",
        ),
    }
    h.push_str("</section>\n");
}

/// A small inline bar chart of chi2_red per step on a log scale (the picture of the history,
/// also when history.svg is not in the folder).
fn history_bars(steps: &[Value]) -> String {
    let vals: Vec<f64> = steps
        .iter()
        .map(|s| {
            s.get("chi2_red")
                .and_then(Value::as_f64)
                .unwrap_or(f64::NAN)
        })
        .collect();
    let logs: Vec<f64> = vals
        .iter()
        .map(|v| if *v > 0.0 { v.log10() } else { f64::NAN })
        .collect();
    let finite: Vec<f64> = logs.iter().copied().filter(|v| v.is_finite()).collect();
    if finite.is_empty() {
        return String::new();
    }
    let lo = finite.iter().copied().fold(0.0_f64, f64::min).floor();
    let hi = finite.iter().copied().fold(1.0_f64, f64::max).ceil();
    let (w, bar_h, gap, label_w) = (560.0, 22.0, 8.0, 200.0);
    let height = steps.len() as f64 * (bar_h + gap) + 30.0;
    let x = |l: f64| label_w + (l - lo) / (hi - lo) * (w - label_w - 70.0);
    let mut s = format!(
        "<svg class=\"bars\" xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{height}\" \
         viewBox=\"0 0 {w} {height}\" role=\"img\" aria-label=\"chi2_red per step, log scale\">\n"
    );
    for (i, (v, l)) in vals.iter().zip(&logs).enumerate() {
        let y = i as f64 * (bar_h + gap) + 4.0;
        let label = format!("step {i}: {}", effects(&steps[i]));
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"{}\" font-size=\"12\" text-anchor=\"end\">{}</text>",
            label_w - 6.0,
            y + bar_h * 0.7,
            esc(&label)
        );
        if l.is_finite() {
            let colour = if *v <= 1.5 { "#2a9d5b" } else { "#c0392b" };
            let _ = writeln!(
                s,
                "<rect x=\"{label_w}\" y=\"{y}\" width=\"{:.1}\" height=\"{bar_h}\" fill=\"{colour}\"/>\
                 <text x=\"{:.1}\" y=\"{}\" font-size=\"12\">{}</text>",
                (x(*l) - label_w).max(1.0),
                x(*l).max(label_w + 1.0) + 4.0,
                y + bar_h * 0.7,
                num(Some(&Value::from(*v)))
            );
        }
    }
    let axis_y = steps.len() as f64 * (bar_h + gap) + 8.0;
    let mut k = lo;
    while k <= hi + 1e-9 {
        let _ = writeln!(
            s,
            "<line x1=\"{0:.1}\" x2=\"{0:.1}\" y1=\"0\" y2=\"{axis_y}\" stroke=\"#999\" stroke-width=\"0.5\"/>\
             <text x=\"{0:.1}\" y=\"{1}\" font-size=\"11\" text-anchor=\"middle\">{2}</text>",
            x(k),
            axis_y + 14.0,
            esc(&format!("{}", 10f64.powf(k)))
        );
        k += 1.0;
    }
    s.push_str("</svg>\n<p class=\"caption\">chi2_red per step (log scale; green: within the noise, chi2_red &lt;= 1.5)</p>\n");
    s
}

pub(super) fn section_pictures(
    h: &mut String,
    out: &Path,
    files: &[PathBuf],
) -> anyhow::Result<()> {
    h.push_str("<section id=\"pictures\">\n<h2>Pictures</h2>\n");
    let mut n = 0;
    for rel in files {
        let ext = rel
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default();
        let path = out.join(rel);
        let name = esc(&rel.display().to_string());
        match ext.as_str() {
            "svg" => {
                let text = std::fs::read_to_string(&path)
                    .with_context(|| format!("reading picture {}", path.display()))?;
                let _ = writeln!(
                    h,
                    "<figure class=\"picture\">{}<figcaption>{name}</figcaption></figure>",
                    inline_svg(&text)
                );
                n += 1;
            }
            "png" | "jpg" | "jpeg" | "gif" => {
                let bytes = std::fs::read(&path)
                    .with_context(|| format!("reading picture {}", path.display()))?;
                let mime = if ext == "jpg" { "jpeg" } else { ext.as_str() };
                let _ = writeln!(
                    h,
                    "<figure class=\"picture\"><img alt=\"{name}\" src=\"data:image/{mime};base64,{}\"><figcaption>{name}</figcaption></figure>",
                    base64(&bytes)
                );
                n += 1;
            }
            _ => {}
        }
    }
    if n == 0 {
        h.push_str("<p class=\"absent\">no picture (*.svg, *.png) in this folder</p>\n");
    }
    h.push_str("</section>\n");
    Ok(())
}

/// An SVG document as markup to place in the page: without its XML declaration and doctype.
/// One that holds script, event handlers or foreign content (not written by segflow) is
/// shown through an `<img>` instead, where a browser runs none of it.
pub(super) fn inline_svg(text: &str) -> String {
    let lower = text.to_ascii_lowercase();
    let active = lower.contains("<script")
        || lower.contains("javascript:")
        || lower.contains("<foreignobject")
        || has_event_attribute(&lower);
    let start = lower.find("<svg").unwrap_or(0);
    if active || !lower.contains("<svg") {
        return format!(
            "<img alt=\"picture\" src=\"data:image/svg+xml;base64,{}\">",
            base64(text.as_bytes())
        );
    }
    text[start..].trim_end().to_string()
}

/// Whether the (lower-case) markup has an attribute `on...=` (an event handler).
fn has_event_attribute(lower: &str) -> bool {
    let b = lower.as_bytes();
    (1..b.len().saturating_sub(2)).any(|i| {
        if !(b[i - 1].is_ascii_whitespace() && b[i] == b'o' && b[i + 1] == b'n') {
            return false;
        }
        let mut j = i + 2;
        while j < b.len() && b[j].is_ascii_alphabetic() {
            j += 1;
        }
        j > i + 2 && j < b.len() && b[j] == b'='
    })
}

pub(super) fn section_files(h: &mut String, out: &Path, files: &[PathBuf]) {
    h.push_str("<section id=\"files\">\n<h2>Data files</h2>\n");
    let data: Vec<&PathBuf> = files
        .iter()
        .filter(|p| {
            matches!(
                p.extension().and_then(|e| e.to_str()),
                Some("csv" | "json" | "toml" | "txt")
            )
        })
        .collect();
    if data.is_empty() {
        h.push_str("<p class=\"absent\">no data file (*.csv, *.json, *.toml, *.txt)</p>\n");
    } else {
        h.push_str("<table class=\"files\"><tr><th>file</th><th>bytes</th><th>header</th></tr>\n");
        for rel in data {
            let path = out.join(rel);
            let bytes = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
            let header = if rel.extension().and_then(|e| e.to_str()) == Some("csv") {
                first_line(&path)
            } else {
                String::new()
            };
            let r = rel.display().to_string();
            let _ = writeln!(
                h,
                "<tr><td><a href=\"{}\">{}</a></td><td>{bytes}</td><td><code>{}</code></td></tr>",
                esc(&r),
                esc(&r),
                esc(&header)
            );
        }
        h.push_str("</table>\n");
    }
    h.push_str("</section>\n");
}

fn first_line(path: &Path) -> String {
    use std::io::BufRead;
    std::fs::File::open(path)
        .ok()
        .and_then(|f| std::io::BufReader::new(f).lines().next())
        .and_then(Result::ok)
        .map(|l| l.chars().take(200).collect())
        .unwrap_or_default()
}
