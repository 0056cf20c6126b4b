//! `segflow report OUT [--file PATH]`: one self-contained HTML page (inline CSS and SVG, no
//! network, no external file) of what an output folder holds: the summary, the parameters
//! with their intervals and the predictions, where the model fails, the error history and
//! every picture.
//!
//! It reads what the commands write and shows what it finds; a section whose file is not in
//! the folder says so:
//!
//! ```text
//! OUT/summary.txt, summary.json   `segflow run` / `segflow demo`: the summary, run facts
//! OUT/fit.json                    `segflow fit --json` (or the run's fit of the source's model)
//! OUT/diagnosis.json              `segflow diagnose [--auto] --json` (or the run's diagnosis)
//! OUT/**/*.svg, *.png             pictures (`--plots DIR`, OUT/plots); SVGs are inlined
//! OUT/**/*.csv, *.json            listed as the folder's data files
//! ```
//!
//! The page is written to `OUT/report.html` (atomically) unless `--file` says otherwise.
//! `segflow demo` writes it at the end of its run.

use crate::fsutil::write_atomic;
use anyhow::Context;
use clap::Args;
use serde_json::Value;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

mod html;
mod sections;

use html::esc;
use sections::{
    section_failures, section_files, section_history, section_parameters, section_pictures,
    section_summary,
};

/// Arguments of `segflow report`.
#[derive(Debug, Args)]
pub struct ReportArgs {
    /// The output folder (of `segflow run`, `segflow demo`, or holding the JSON of
    /// `segflow fit --json` / `segflow diagnose --json` as fit.json / diagnosis.json).
    #[arg(value_name = "OUT")]
    pub out: PathBuf,
    /// Where to write the page (default OUT/report.html).
    #[arg(long, value_name = "PATH")]
    pub file: Option<PathBuf>,
}

/// Runs `segflow report`.
pub fn run(args: ReportArgs) -> anyhow::Result<()> {
    let path = write_report_to(&args.out, args.file.as_deref())?;
    println!("wrote {}", path.display());
    Ok(())
}

/// Writes `OUT/report.html`; returns its path.
pub fn write_report(out: &Path) -> anyhow::Result<PathBuf> {
    write_report_to(out, None)
}

/// Writes the report of `out` to `file` (default `OUT/report.html`); returns the path.
pub fn write_report_to(out: &Path, file: Option<&Path>) -> anyhow::Result<PathBuf> {
    if !out.is_dir() {
        return Err(super::UsageError(format!(
            "{} is not a folder (give the output folder of a run, or one holding fit.json / \
             diagnosis.json)",
            out.display()
        ))
        .into());
    }
    let path = file.map_or_else(|| out.join("report.html"), Path::to_path_buf);
    let html = render(out)?;
    write_atomic(&path, html.as_bytes()).with_context(|| format!("writing {}", path.display()))?;
    Ok(path)
}

/// The section ids of the page, in order (the test suite checks them in the rendered page).
pub const SECTIONS: [&str; 6] = [
    "summary",
    "parameters",
    "failures",
    "history",
    "pictures",
    "files",
];

/// The HTML page of the folder `out`.
pub fn render(out: &Path) -> anyhow::Result<String> {
    let fit = read_json(&out.join("fit.json"))?;
    let diagnosis = read_json(&out.join("diagnosis.json"))?;
    let summary_json = read_json(&out.join("summary.json"))?;
    let summary_txt = match std::fs::read_to_string(out.join("summary.txt")) {
        Ok(t) => Some(t),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
        Err(e) => {
            return Err(e)
                .with_context(|| format!("reading {}", out.join("summary.txt").display()));
        }
    };
    let files = list_files(out)?;
    let title = format!(
        "segflow report: {}",
        out.file_name().map_or_else(
            || out.display().to_string(),
            |n| n.to_string_lossy().into_owned()
        )
    );

    let mut h = String::new();
    h.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    h.push_str("<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n");
    let _ = writeln!(h, "<title>{}</title>", esc(&title));
    h.push_str(STYLE);
    h.push_str("</head>\n<body>\n");
    let _ = writeln!(h, "<h1>{}</h1>", esc(&title));
    let _ = writeln!(
        h,
        "<p class=\"meta\">folder <code>{}</code>; written by segflow {}</p>",
        esc(&out.display().to_string()),
        esc(super::VERSION)
    );
    h.push_str("<nav><a href=\"#summary\">Summary</a> <a href=\"#parameters\">Parameters</a> \
                <a href=\"#failures\">Where the model fails</a> <a href=\"#history\">Error history</a> \
                <a href=\"#pictures\">Pictures</a> <a href=\"#files\">Data files</a></nav>\n");

    section_summary(
        &mut h,
        summary_txt.as_deref(),
        summary_json.as_ref(),
        fit.as_ref(),
        diagnosis.as_ref(),
    );
    section_parameters(&mut h, fit.as_ref(), diagnosis.as_ref());
    section_failures(&mut h, diagnosis.as_ref());
    section_history(&mut h, diagnosis.as_ref(), summary_json.as_ref());
    section_pictures(&mut h, out, &files)?;
    section_files(&mut h, out, &files);
    h.push_str(CHECK_SCRIPT);
    h.push_str("</body>\n</html>\n");
    Ok(h)
}

/// A JSON file of the folder, `None` when absent; a file that is there but not JSON is an
/// error naming it.
fn read_json(path: &Path) -> anyhow::Result<Option<Value>> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(e).with_context(|| format!("reading {}", path.display())),
    };
    serde_json::from_str(&text).map(Some).map_err(|e| {
        anyhow::anyhow!(
            "{}: line {}, column {}: not JSON: {e}",
            path.display(),
            e.line(),
            e.column()
        )
    })
}

/// Every file under `out` (sorted, relative), hidden files and folders left out, at most
/// six folders deep and 5000 files (a run's VTK frames are many but are not shown).
fn list_files(out: &Path) -> anyhow::Result<Vec<PathBuf>> {
    fn walk(root: &Path, dir: &Path, depth: usize, acc: &mut Vec<PathBuf>) -> anyhow::Result<()> {
        let mut entries: Vec<_> = std::fs::read_dir(dir)
            .with_context(|| format!("reading folder {}", dir.display()))?
            .filter_map(Result::ok)
            .collect();
        entries.sort_by_key(|e| e.file_name());
        for e in entries {
            let name = e.file_name();
            if name.to_string_lossy().starts_with('.') || acc.len() >= 5000 {
                continue;
            }
            let p = e.path();
            let ft = e.file_type()?;
            if ft.is_dir() && depth < 6 {
                walk(root, &p, depth + 1, acc)?;
            } else if ft.is_file() {
                acc.push(p.strip_prefix(root).unwrap_or(&p).to_path_buf());
            }
        }
        Ok(())
    }
    let mut acc = Vec::new();
    walk(out, out, 0, &mut acc)?;
    Ok(acc)
}

const STYLE: &str = "<style>
body { font-family: system-ui, sans-serif; margin: 1.5em auto; max-width: 1100px; padding: 0 1em; color: #222; }
h1 { font-size: 1.5em; } h2 { border-bottom: 1px solid #ccc; padding-bottom: 0.2em; margin-top: 1.6em; }
nav a { margin-right: 1em; } .meta, .caption, .absent { color: #666; } .absent { font-style: italic; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.92em; }
caption { text-align: left; font-weight: bold; padding: 0.3em 0; }
th, td { border: 1px solid #ddd; padding: 0.25em 0.6em; text-align: left; vertical-align: top; }
th { background: #f4f4f4; } tr.accepted td { background: #eef8ee; }
pre.summary { background: #f7f7f7; padding: 0.8em; overflow-x: auto; white-space: pre-wrap; }
.verdict { font-weight: 500; } figure.picture { display: inline-block; margin: 0.5em; vertical-align: top; }
figure.picture svg, figure.picture img { max-width: 100%; height: auto; border: 1px solid #eee; }
figcaption { font-size: 0.85em; color: #555; text-align: center; }
</style>
";

/// Checks in the page itself that it rendered: every section is there and every inline
/// picture has a size; the result is written into the page (`#render-check`) so that a
/// headless browser's dump shows it, and a failure is a console error.
const CHECK_SCRIPT: &str = "<p id=\"render-check\" class=\"meta\"></p>
<script>
(function () {
  var ids = ['summary', 'parameters', 'failures', 'history', 'pictures', 'files'];
  var missing = ids.filter(function (id) { return !document.getElementById(id); });
  var svgs = document.querySelectorAll('svg');
  var empty = 0;
  svgs.forEach(function (s) { var r = s.getBoundingClientRect(); if (!(r.width > 0 && r.height > 0)) { empty++; } });
  var text = 'rendered: ' + (ids.length - missing.length) + ' sections, ' + svgs.length + ' inline pictures, ' + empty + ' empty';
  document.getElementById('render-check').textContent = text;
  if (missing.length || empty) { console.error('segflow report: ' + text + '; missing ' + missing.join(', ')); }
})();
</script>
";

#[cfg(test)]
mod tests {
    use super::html::{base64, esc};
    use super::sections::{inline_svg, param_rows};

    #[test]
    fn base64_matches_rfc4648_vectors() {
        for (input, want) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(input.as_bytes()), want);
        }
    }

    #[test]
    fn text_is_escaped() {
        assert_eq!(
            esc("a<b & \"c\" 'd'\u{1b}"),
            "a&lt;b &amp; &quot;c&quot; &#39;d&#39;&#27;"
        );
    }

    #[test]
    fn svg_with_script_is_not_inlined() {
        let plain = "<?xml version=\"1.0\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\"></svg>\n";
        assert!(inline_svg(plain).starts_with("<svg"));
        let active = "<svg xmlns=\"http://www.w3.org/2000/svg\"><script>alert(1)</script></svg>";
        assert!(inline_svg(active).starts_with("<img"));
        let handler = "<svg xmlns=\"http://www.w3.org/2000/svg\" onload=\"alert(1)\"></svg>";
        assert!(inline_svg(handler).starts_with("<img"));
        let words = "<svg xmlns=\"http://www.w3.org/2000/svg\"><text>onset = 2 s</text></svg>";
        assert!(inline_svg(words).starts_with("<svg"));
    }

    #[test]
    fn params_in_either_shape_give_the_same_rows() {
        let by_name =
            serde_json::json!({"beta": {"value": 2.5, "std_err": 0.1, "ci95": [2.3, 2.7]}});
        let list =
            serde_json::json!([{"name": "beta", "value": 2.5, "std_err": 0.1, "ci95": [2.3, 2.7]}]);
        assert_eq!(param_rows(&by_name), param_rows(&list));
        assert_eq!(param_rows(&by_name)[0][3], "[2.3000, 2.7000]");
    }
}
