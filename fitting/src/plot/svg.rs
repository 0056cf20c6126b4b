//! The SVG document builder of the pictures and its helpers: escaping, legends, ticks,
//! number formats, the palette and the colours every picture shares.

use std::fmt::Write as _;

/// A minimal SVG document builder.
#[derive(Debug, Clone)]
pub struct Svg {
    width: f64,
    height: f64,
    pub(crate) body: String,
}

pub(crate) fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

impl Svg {
    /// An empty picture of `width` x `height` px with a white background.
    pub fn new(width: f64, height: f64) -> Svg {
        let mut s = Svg {
            width,
            height,
            body: String::new(),
        };
        s.rect(0.0, 0.0, width, height, "#ffffff", None);
        s
    }

    /// A line segment.
    pub fn line(&mut self, x1: f64, y1: f64, x2: f64, y2: f64, stroke: &str, width: f64) {
        let _ = writeln!(
            self.body,
            r#"<line x1="{x1:.2}" y1="{y1:.2}" x2="{x2:.2}" y2="{y2:.2}" stroke="{stroke}" stroke-width="{width}"/>"#
        );
    }

    /// A rectangle with optional outline.
    pub fn rect(&mut self, x: f64, y: f64, w: f64, h: f64, fill: &str, stroke: Option<&str>) {
        let st = stroke
            .map(|s| format!(r#" stroke="{s}" stroke-width="1""#))
            .unwrap_or_default();
        let _ = writeln!(
            self.body,
            r#"<rect x="{x:.2}" y="{y:.2}" width="{w:.2}" height="{h:.2}" fill="{fill}"{st}/>"#
        );
    }

    /// A filled circle.
    pub fn circle(&mut self, x: f64, y: f64, r: f64, fill: &str) {
        let _ = writeln!(
            self.body,
            r#"<circle cx="{x:.2}" cy="{y:.2}" r="{r}" fill="{fill}"/>"#
        );
    }

    /// An open circle (outline only).
    pub fn ring(&mut self, x: f64, y: f64, r: f64, stroke: &str) {
        let _ = writeln!(
            self.body,
            r##"<circle cx="{x:.2}" cy="{y:.2}" r="{r}" fill="#ffffff" stroke="{stroke}" stroke-width="1"/>"##
        );
    }

    /// A polyline through `pts` (points that are not finite are left out).
    pub fn polyline(&mut self, pts: &[(f64, f64)], stroke: &str, width: f64) {
        self.styled_polyline(pts, stroke, width, false);
    }

    /// A polyline, dashed or not.
    pub fn styled_polyline(&mut self, pts: &[(f64, f64)], stroke: &str, width: f64, dashed: bool) {
        let p: Vec<String> = pts
            .iter()
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .map(|(x, y)| format!("{x:.2},{y:.2}"))
            .collect();
        if p.is_empty() {
            return;
        }
        let dash = if dashed {
            r#" stroke-dasharray="6,4""#
        } else {
            ""
        };
        let _ = writeln!(
            self.body,
            r#"<polyline points="{}" fill="none" stroke="{stroke}" stroke-width="{width}"{dash}/>"#,
            p.join(" ")
        );
    }

    /// A horizontal error bar from `x1` to `x2` at height `y`, with end caps.
    pub fn hbar(&mut self, x1: f64, x2: f64, y: f64, stroke: &str) {
        self.line(x1, y, x2, y, stroke, 1.2);
        self.line(x1, y - 2.5, x1, y + 2.5, stroke, 1.2);
        self.line(x2, y - 2.5, x2, y + 2.5, stroke, 1.2);
    }

    /// Text in a colour.
    pub fn text_coloured(&mut self, x: f64, y: f64, size: f64, anchor: &str, fill: &str, s: &str) {
        let _ = writeln!(
            self.body,
            r#"<text x="{x:.2}" y="{y:.2}" font-family="sans-serif" font-size="{size}" text-anchor="{anchor}" fill="{fill}">{}</text>"#,
            esc(s)
        );
    }

    /// A legend entry: the series' own symbol at `(x, y)` (text baseline), then its label;
    /// returns the x after it.
    pub fn legend_entry(&mut self, x: f64, y: f64, entry: &Legend) -> f64 {
        let sy = y - 3.5;
        match entry.symbol {
            Symbol::Dot => self.circle(x + 10.0, sy, 2.8, &entry.colour),
            Symbol::DotWithBar => {
                self.circle(x + 10.0, sy, 2.8, &entry.colour);
                self.hbar(x + 2.0, x + 18.0, sy, "#222222");
            }
            Symbol::Ring => self.ring(x + 10.0, sy, 2.8, &entry.colour),
            Symbol::Line => self.line(x, sy, x + 20.0, sy, &entry.colour, 2.0),
            Symbol::LineDot => {
                self.line(x, sy, x + 20.0, sy, &entry.colour, 2.0);
                self.circle(x + 10.0, sy, 3.5, &entry.colour);
            }
            Symbol::Dashed => {
                self.styled_polyline(&[(x, sy), (x + 20.0, sy)], &entry.colour, 2.0, true)
            }
        }
        self.text(x + 25.0, y, LEGEND_SIZE, "start", &entry.label);
        x + 25.0 + text_width(&entry.label, LEGEND_SIZE) + 14.0
    }

    /// The legend entries in rows from `(x, y)` within `width`; returns the y below them.
    pub fn legend_rows(&mut self, x: f64, y: f64, width: f64, entries: &[Legend]) -> f64 {
        let mut cx = x;
        let mut cy = y;
        for e in entries {
            let w = 25.0 + text_width(&e.label, LEGEND_SIZE) + 14.0;
            if cx > x && cx + w > x + width {
                cx = x;
                cy += LEGEND_ROW;
            }
            cx = self.legend_entry(cx, cy, e);
        }
        cy + LEGEND_ROW
    }

    /// Text; `anchor` is `start`, `middle` or `end`.
    pub fn text(&mut self, x: f64, y: f64, size: f64, anchor: &str, s: &str) {
        let _ = writeln!(
            self.body,
            r#"<text x="{x:.2}" y="{y:.2}" font-family="sans-serif" font-size="{size}" text-anchor="{anchor}">{}</text>"#,
            esc(s)
        );
    }

    /// Text rotated by -90 degrees about its anchor point (a vertical axis label).
    pub fn vtext(&mut self, x: f64, y: f64, size: f64, s: &str) {
        let _ = writeln!(
            self.body,
            r#"<text x="{x:.2}" y="{y:.2}" font-family="sans-serif" font-size="{size}" text-anchor="middle" transform="rotate(-90 {x:.2} {y:.2})">{}</text>"#,
            esc(s)
        );
    }

    /// The finished document.
    pub fn finish(&self) -> String {
        format!(
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" \
             version=\"1.1\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\">\n{}</svg>\n",
            self.body,
            w = self.width,
            h = self.height
        )
    }
}

/// How a series is drawn, and so its legend symbol.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Symbol {
    /// Dots (data).
    Dot,
    /// Dots with one-sigma bars (data with errors).
    DotWithBar,
    /// Open circles (data the fit did not compare).
    Ring,
    /// A solid line (a model).
    Line,
    /// A dashed line (the start or source's model).
    Dashed,
    /// A line through dots (a history).
    LineDot,
}

/// One legend entry.
#[derive(Debug, Clone, PartialEq)]
pub struct Legend {
    /// Its text.
    pub label: String,
    /// Its colour.
    pub colour: String,
    /// Its symbol (that of the series).
    pub symbol: Symbol,
}

pub(crate) const LEGEND_SIZE: f64 = 11.0;
pub(crate) const LEGEND_ROW: f64 = 16.0;

/// The width of `s` in px at font size `size`, estimated for a sans-serif face (0.6 em per
/// character: wide enough for the viewer's font, so laid-out labels do not overlap).
pub fn text_width(s: &str, size: f64) -> f64 {
    0.6 * size * s.chars().count() as f64
}

/// "Nice" tick values covering `[lo, hi]`.
pub fn ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let span = (hi - lo).abs().max(1e-300);
    let raw = span / n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let start = (lo / step - 1e-9).ceil() as i64;
    let end = (hi / step + 1e-9).floor() as i64;
    (start..=end).map(|k| k as f64 * step).collect()
}

/// A tick label: at most four decimals, trailing zeros trimmed.
pub fn fmt_tick(v: f64) -> String {
    let s = format!("{v:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}

/// `v` with `digits` significant digits, trailing zeros trimmed (`0.20976` -> `0.21` with 3),
/// in exponent form outside `[1e-3, 1e5)`.
pub fn fmt_sig(v: f64, digits: usize) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    if v == 0.0 {
        return "0".into();
    }
    let digits = digits.max(1);
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        return format!("{v:.*e}", digits - 1);
    }
    let mag = a.log10().floor() as i64;
    let decimals = (digits as i64 - 1 - mag).max(0) as usize;
    let s = format!("{v:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" { "0".into() } else { s }
}

/// A colour from a small palette (the same for every picture).
pub fn palette(k: usize) -> String {
    const P: [&str; 8] = [
        "#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf",
    ];
    P[k % P.len()].to_string()
}

pub(crate) const DATA_COLOUR: &str = "#1f77b4";
pub(crate) const BAR_COLOUR: &str = "#222222";
pub(crate) const START_COLOUR: &str = "#ff7f0e";
pub(crate) const FINAL_COLOUR: &str = "#d62728";
