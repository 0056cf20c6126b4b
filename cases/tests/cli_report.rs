//! `segflow report OUT`: the HTML page of an output folder, built here from a small folder
//! made by `segflow fit --json` and `segflow diagnose --auto --json --plots` on a dataset of
//! tests/data, then loaded in headless Chromium (the Debian package `chromium`), which must
//! render it without a console message and show every section. Without Chromium the browser
//! check is skipped with a message (CI installs it, see .ci/run).

use std::path::{Path, PathBuf};
use std::process::Command;

fn segflow() -> Command {
    Command::new(env!("CARGO_BIN_EXE_segflow"))
}

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../tests/data")
        .join(name)
}

/// OUT with fit.json, diagnosis.json (two steps: linear, then asymmetric) and plots/*.svg.
fn fixture(out: &Path) {
    let ds = data("shared-asymmetric");
    let fit = segflow()
        .arg("fit")
        .arg(&ds)
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        fit.status.success(),
        "{}",
        String::from_utf8_lossy(&fit.stderr)
    );
    std::fs::write(out.join("fit.json"), &fit.stdout).unwrap();
    let d = segflow()
        .arg("diagnose")
        .arg(&ds)
        .args(["--auto", "--json", "--plots"])
        .arg(out.join("plots"))
        .output()
        .unwrap();
    assert!(d.status.success(), "{}", String::from_utf8_lossy(&d.stderr));
    std::fs::write(out.join("diagnosis.json"), &d.stdout).unwrap();
}

fn chromium() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("SEGFLOW_CHROMIUM") {
        return Some(PathBuf::from(p));
    }
    ["/usr/bin/chromium", "/usr/bin/chromium-browser"]
        .iter()
        .map(PathBuf::from)
        .find(|p| p.exists())
}

#[test]
fn report_of_a_diagnosis_folder_renders_in_chromium_with_every_section() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    std::fs::create_dir(&out).unwrap();
    fixture(&out);
    let o = segflow().arg("report").arg(&out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let page = out.join("report.html");
    let html = std::fs::read_to_string(&page).unwrap();

    // Self-contained: nothing is fetched (the only URL is the SVG namespace).
    for fetch in ["src=\"http", "href=\"http", "url(http", "@import", "<link"] {
        assert!(!html.contains(fetch), "the page fetches something: {fetch}");
    }
    // The content of the folder is in it: the parameters with intervals, the failure
    // regions of the linear model, the history and the three pictures inlined.
    let fit: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("fit.json")).unwrap()).unwrap();
    let diag: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("diagnosis.json")).unwrap()).unwrap();
    assert!(html.contains("<code>beta</code>"));
    assert!(
        html.contains("<code>alpha</code>"),
        "the final model's alpha"
    );
    let first_region = diag["history"][0]["regions"][0]["text"].as_str().unwrap();
    let escaped = first_region
        .replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;");
    assert!(html.contains(&escaped), "region text: {first_region}");
    assert!(fit["chi2_red"].as_f64().unwrap() > 10.0);
    for picture in [
        "plots/history.svg",
        "plots/profiles.svg",
        "plots/residuals.svg",
        "plots/residuals_start.svg",
    ] {
        assert!(html.contains(&format!("<figcaption>{picture}</figcaption>")));
    }
    assert_eq!(
        html.matches("<svg").count(),
        5,
        "four pictures and the history bars"
    );

    let Some(browser) = chromium() else {
        eprintln!(
            "SKIPPED the browser check: no chromium (apt-get install -y chromium, or set \
             SEGFLOW_CHROMIUM to the browser)"
        );
        return;
    };
    let profile = dir.path().join("chromium-profile");
    let b = Command::new(&browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
            "--enable-logging=stderr",
            "--v=0",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg("--dump-dom")
        .arg(format!("file://{}", page.display()))
        .output()
        .unwrap();
    let dom = String::from_utf8_lossy(&b.stdout);
    let log = String::from_utf8_lossy(&b.stderr);
    assert!(b.status.success(), "chromium failed: {log}");
    let console: Vec<&str> = log.lines().filter(|l| l.contains(":CONSOLE")).collect();
    assert!(console.is_empty(), "console messages: {console:#?}");
    // The page's own check ran in the browser and found every section and a size for every
    // inline picture.
    assert!(
        dom.contains("rendered: 6 sections, 5 inline pictures, 0 empty"),
        "render check: {}",
        dom.lines()
            .find(|l| l.contains("render-check"))
            .unwrap_or("(no render-check element)")
    );
    for heading in [
        "Summary",
        "Parameters and intervals",
        "Where the model fails",
        "Error history",
        "Pictures",
        "Data files",
    ] {
        assert!(dom.contains(&format!("<h2>{heading}</h2>")), "{heading}");
    }
}

#[test]
fn report_of_an_empty_folder_says_what_is_missing_and_bad_json_is_located() {
    let dir = tempfile::tempdir().unwrap();
    let o = segflow()
        .arg("report")
        .arg(dir.path())
        .args(["--file"])
        .arg(dir.path().join("r.html"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let html = std::fs::read_to_string(dir.path().join("r.html")).unwrap();
    assert!(html.contains("no diagnosis.json in this folder"));
    assert!(html.contains("no picture"));

    std::fs::write(
        dir.path().join("fit.json"),
        "{\n  \"chi2\": 1.0,\n  oops\n}\n",
    )
    .unwrap();
    let o = segflow().arg("report").arg(dir.path()).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("fit.json: line 3"), "{err}");

    let o = segflow()
        .arg("report")
        .arg(dir.path().join("nothing-here"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("is not a folder"));
}
