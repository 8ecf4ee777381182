//! Plots as PNG and SVG, drawn from data already written to CSV (so a user can redraw
//! them with any tool). plotters with its pure-Rust font rasteriser and an embedded
//! DejaVu Sans, so no system font library is needed.
//!
//! Log axes are drawn by plotting log10 of the values and labelling ticks with the
//! powers of ten, which keeps one chart type for every plot.

pub mod irregularity;

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;

static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

fn register_font() {
    REGISTER.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// One curve of a chart.
#[derive(Clone, Debug)]
pub struct Line {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    /// Index into the palette.
    pub color: usize,
    /// Draw markers instead of a line.
    pub markers: bool,
}

/// A horizontal reference line (a limit).
#[derive(Clone, Debug)]
pub struct HLine {
    pub y: f64,
    pub label: String,
}

/// A shaded x range (a zone of the track).
#[derive(Clone, Debug)]
pub struct Span {
    pub x0: f64,
    pub x1: f64,
    pub label: String,
}

#[derive(Clone, Debug, Default)]
pub struct Chart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub x_log: bool,
    pub y_log: bool,
    pub lines: Vec<Line>,
    pub hlines: Vec<HLine>,
    pub spans: Vec<Span>,
    /// Put the legend in the lower left corner instead of the upper right.
    pub legend_lower_left: bool,
}

#[derive(Debug, thiserror::Error)]
#[error("plot {path}: {detail}")]
pub struct PlotError {
    pub path: String,
    pub detail: String,
}

const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];
const SPAN_FILL: [RGBColor; 4] = [
    RGBColor(235, 240, 250),
    RGBColor(250, 238, 230),
    RGBColor(234, 246, 234),
    RGBColor(246, 236, 246),
];

/// Write `stem.png` and `stem.svg` with the charts stacked vertically. Each file is
/// drawn under a temporary name and renamed when complete.
pub fn save(
    stem: &Path,
    charts: &[Chart],
    width: u32,
    panel_height: u32,
) -> Result<Vec<PathBuf>, PlotError> {
    register_font();
    let h = panel_height * charts.len().max(1) as u32;
    let mut out = Vec::new();
    for ext in ["png", "svg"] {
        let path = stem.with_extension(ext);
        let tmp = stem.with_extension(format!("tmp.{ext}"));
        let err = |d: String| PlotError {
            path: path.display().to_string(),
            detail: d,
        };
        if ext == "png" {
            let root = BitMapBackend::new(&tmp, (width, h)).into_drawing_area();
            draw_all(&root, charts).map_err(err)?;
            root.present().map_err(|e| err(e.to_string()))?;
        } else {
            let root = SVGBackend::new(&tmp, (width, h)).into_drawing_area();
            draw_all(&root, charts).map_err(err)?;
            root.present().map_err(|e| err(e.to_string()))?;
        }
        std::fs::rename(&tmp, &path).map_err(|e| err(e.to_string()))?;
        out.push(path);
    }
    Ok(out)
}

fn draw_all<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    charts: &[Chart],
) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let panels = root.split_evenly((charts.len().max(1), 1));
    for (c, area) in charts.iter().zip(panels.iter()) {
        draw_chart(area, c)?;
    }
    Ok(())
}

fn tf(v: f64, log: bool) -> Option<f64> {
    if log {
        (v > 0.0 && v.is_finite()).then(|| v.log10())
    } else {
        v.is_finite().then_some(v)
    }
}

fn tick_label(v: f64, log: bool) -> String {
    if log {
        let p = v.round();
        if (v - p).abs() < 1e-6 {
            format!("1e{}", p as i64)
        } else {
            String::new()
        }
    } else {
        let a = v.abs();
        if a < 1e-12 {
            return "0".into();
        }
        if a != 0.0 && !(1e-3..1e5).contains(&a) {
            format!("{v:.1e}")
        } else {
            let s = format!("{v:.4}");
            let s = s.trim_end_matches('0').trim_end_matches('.');
            if s == "-0" {
                "0".into()
            } else {
                s.to_string()
            }
        }
    }
}

fn draw_chart<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, c: &Chart) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    let mut xs = Vec::new();
    let mut ys = Vec::new();
    for l in &c.lines {
        for &(x, y) in &l.points {
            if let (Some(a), Some(b)) = (tf(x, c.x_log), tf(y, c.y_log)) {
                xs.push(a);
                ys.push(b);
            }
        }
    }
    for hl in &c.hlines {
        if let Some(b) = tf(hl.y, c.y_log) {
            ys.push(b);
        }
    }
    let range = |v: &[f64]| -> (f64, f64) {
        let lo = v.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        if !lo.is_finite() || !hi.is_finite() {
            return (0.0, 1.0);
        }
        if hi - lo < 1e-12 * (1.0 + lo.abs()) {
            return (lo - 0.5 * (1.0 + lo.abs()), hi + 0.5 * (1.0 + hi.abs()));
        }
        (lo, hi)
    };
    let (x0, x1) = range(&xs);
    let (y0, y1) = range(&ys);
    let pad = 0.05 * (y1 - y0);
    let (y0, y1) = (y0 - pad, y1 + pad);
    let mut chart = ChartBuilder::on(area)
        .caption(&c.title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(75)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(e)?;
    let (xl, yl) = (c.x_log, c.y_log);
    chart
        .configure_mesh()
        .x_desc(&c.x_label)
        .y_desc(&c.y_label)
        .x_labels(if xl {
            ((x1 - x0).ceil() as usize + 1).max(2)
        } else {
            8
        })
        .y_labels(if yl {
            ((y1 - y0).ceil() as usize + 1).max(2)
        } else {
            8
        })
        .x_label_formatter(&|v| tick_label(*v, xl))
        .y_label_formatter(&|v| tick_label(*v, yl))
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .draw()
        .map_err(e)?;
    for (i, s) in c.spans.iter().enumerate() {
        let (Some(a), Some(b)) = (tf(s.x0, xl), tf(s.x1, xl)) else {
            continue;
        };
        let (a, b) = (a.max(x0), b.min(x1));
        if b <= a {
            continue;
        }
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(a, y0), (b, y1)],
                SPAN_FILL[i % SPAN_FILL.len()].filled(),
            )))
            .map_err(e)?;
        chart
            .draw_series(std::iter::once(Text::new(
                s.label.clone(),
                (a + 0.01 * (x1 - x0), y1 - 0.04 * (y1 - y0)),
                ("sans-serif", 13),
            )))
            .map_err(e)?;
    }
    for hl in &c.hlines {
        if let Some(y) = tf(hl.y, yl) {
            chart
                .draw_series(LineSeries::new(
                    vec![(x0, y), (x1, y)],
                    BLACK.stroke_width(1),
                ))
                .map_err(e)?
                .label(hl.label.clone())
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
        }
    }
    for l in &c.lines {
        let col = PALETTE[l.color % PALETTE.len()];
        let pts: Vec<(f64, f64)> = l
            .points
            .iter()
            .filter_map(|&(x, y)| Some((tf(x, xl)?, tf(y, yl)?)))
            .collect();
        // A line without a label stays out of the legend.
        if l.markers {
            let a = chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, 3, col.filled())))
                .map_err(e)?;
            if !l.label.is_empty() {
                a.label(l.label.clone())
                    .legend(move |(x, y)| Circle::new((x + 10, y), 3, col.filled()));
            }
        } else {
            let a = chart
                .draw_series(LineSeries::new(pts, col.stroke_width(1)))
                .map_err(e)?;
            if !l.label.is_empty() {
                a.label(l.label.clone()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(2))
                });
            }
        }
    }
    if c.lines.iter().filter(|l| !l.label.is_empty()).count() + c.hlines.len() > 1 {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 13))
            .position(if c.legend_lower_left {
                SeriesLabelPosition::LowerLeft
            } else {
                SeriesLabelPosition::UpperRight
            })
            .draw()
            .map_err(e)?;
    }
    Ok(())
}

/// Thin a long series for drawing while keeping its envelope: the points are cut into
/// `max / 2` runs and each run keeps its minimum and maximum, in order.
pub fn decimate_minmax(p: &[(f64, f64)], max: usize) -> Vec<(f64, f64)> {
    if p.len() <= max || max < 4 {
        return p.to_vec();
    }
    let runs = max / 2;
    let per = p.len().div_ceil(runs);
    let mut out = Vec::with_capacity(max + 2);
    for c in p.chunks(per) {
        let (mut lo, mut hi) = (0, 0);
        for (i, q) in c.iter().enumerate() {
            if q.1 < c[lo].1 {
                lo = i;
            }
            if q.1 > c[hi].1 {
                hi = i;
            }
        }
        let (a, b) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        out.push(c[a]);
        if b != a {
            out.push(c[b]);
        }
    }
    out
}

/// Thin a series on a log x axis: keep at most `max` points spread evenly in log x
/// (the geometric mean of y over each bin), so a spectrum's dense high end does not
/// dominate the file.
pub fn decimate_log(p: &[(f64, f64)], max: usize) -> Vec<(f64, f64)> {
    let pos: Vec<(f64, f64)> = p
        .iter()
        .cloned()
        .filter(|q| q.0 > 0.0 && q.1 > 0.0)
        .collect();
    if pos.len() <= max || max < 2 {
        return pos;
    }
    let (a, b) = (pos[0].0.log10(), pos[pos.len() - 1].0.log10());
    let w = (b - a) / max as f64;
    let mut out = Vec::with_capacity(max);
    let mut i = 0;
    for k in 0..max {
        let edge = a + (k + 1) as f64 * w;
        let (mut sx, mut sy, mut n) = (0.0, 0.0, 0);
        while i < pos.len() && (pos[i].0.log10() <= edge || k == max - 1) {
            sx += pos[i].0.ln();
            sy += pos[i].1.ln();
            n += 1;
            i += 1;
        }
        if n > 0 {
            out.push(((sx / n as f64).exp(), (sy / n as f64).exp()));
        }
    }
    out
}
