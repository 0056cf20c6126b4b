//! Line plots of time series ([`LinePlot`]), used by the systems' run folders.

use super::svg::*;
use std::fmt::Write as _;

/// One series of a [`LinePlot`].
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// `(x, y)` points.
    pub points: Vec<(f64, f64)>,
    /// Stroke colour (SVG colour text).
    pub colour: String,
    /// Dashed line.
    pub dashed: bool,
    /// Draw markers instead of a line.
    pub markers: bool,
}

/// A line plot (time series and the like): axis labels, series and optional vertical marker
/// lines `(x, label)`; the legend on the right shows each series with its own symbol.
#[derive(Debug, Clone, Default)]
pub struct LinePlot {
    /// Title.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// The series.
    pub series: Vec<Series>,
    /// Vertical marker lines.
    pub vlines: Vec<(f64, String)>,
}

impl LinePlot {
    /// Renders the plot as an SVG document (640 px wide plus the legend).
    pub fn svg(&self) -> String {
        let legend: Vec<Legend> = self
            .series
            .iter()
            .map(|s| Legend {
                label: s.label.clone(),
                colour: s.colour.clone(),
                symbol: if s.markers {
                    Symbol::Dot
                } else if s.dashed {
                    Symbol::Dashed
                } else {
                    Symbol::Line
                },
            })
            .collect();
        let legend_w = legend
            .iter()
            .map(|l| 25.0 + text_width(&l.label, LEGEND_SIZE))
            .fold(120.0f64, f64::max)
            + 20.0;
        let (pw, h) = (470.0, 420.0);
        let (ml, mt, mb) = (70.0, 40.0, 50.0);
        let w = ml + pw + legend_w;
        let mut pts = self
            .series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .peekable();
        let (mut x0, mut x1, mut y0, mut y1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        let any = pts.peek().is_some();
        for &(x, y) in pts {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
        if !any {
            (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
        }
        if x1 <= x0 {
            x1 = x0 + 1.0;
        }
        if y1 <= y0 {
            y1 = y0 + 1.0;
        }
        let pad = 0.05 * (y1 - y0);
        let (y0, y1) = (y0 - pad, y1 + pad);
        let ph = h - mt - mb;
        let px = |x: f64| ml + (x - x0) / (x1 - x0) * pw;
        let py = |y: f64| h - mb - (y - y0) / (y1 - y0) * ph;
        let mut svg = Svg::new(w, h);
        svg.text(ml + pw / 2.0, 22.0, 14.0, "middle", &self.title);
        svg.rect(ml, mt, pw, ph, "none", Some("#000000"));
        for t in ticks(x0, x1, 5) {
            svg.line(px(t), h - mb, px(t), h - mb + 5.0, "#000000", 1.0);
            svg.text(px(t), h - mb + 18.0, 12.0, "middle", &fmt_tick(t));
        }
        for t in ticks(y0, y1, 5) {
            svg.line(ml - 5.0, py(t), ml, py(t), "#000000", 1.0);
            svg.text(ml - 8.0, py(t) + 4.0, 12.0, "end", &fmt_tick(t));
        }
        svg.text(ml + pw / 2.0, h - 12.0, 12.0, "middle", &self.x_label);
        svg.vtext(16.0, mt + ph / 2.0, 12.0, &self.y_label);
        for (x, label) in &self.vlines {
            if x.is_finite() && *x >= x0 && *x <= x1 {
                let _ = writeln!(
                    svg.body,
                    r#"<line x1="{0:.1}" y1="{1}" x2="{0:.1}" y2="{2}" stroke="grey" stroke-dasharray="2,3"/>"#,
                    px(*x),
                    mt,
                    h - mb
                );
                svg.text_coloured(px(*x) + 3.0, mt + 12.0, 12.0, "start", "grey", label);
            }
        }
        for se in &self.series {
            let good: Vec<(f64, f64)> = se
                .points
                .iter()
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .map(|&(x, y)| (px(x), py(y)))
                .collect();
            if se.markers {
                for &(x, y) in &good {
                    svg.circle(x, y, 2.5, &se.colour);
                }
            } else {
                svg.styled_polyline(&good, &se.colour, 1.5, se.dashed);
            }
        }
        for (k, e) in legend.iter().enumerate() {
            svg.legend_entry(ml + pw + 12.0, mt + 14.0 + LEGEND_ROW * k as f64, e);
        }
        svg.finish()
    }
}
