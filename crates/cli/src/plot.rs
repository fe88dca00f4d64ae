//! Plots of results against time, as PNG and SVG (plotters).
//!
//! Text is drawn with an embedded DejaVu Sans font (plotters' `ab_glyph` feature), so plotting
//! needs no system fonts and works the same on a bare CI machine.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;

use crate::engine::Results;

/// The embedded font (DejaVu Sans, license in `assets/LICENSE-DejaVu.txt`).
static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
const FAMILY: &str = "sans-serif";
const WIDTH: u32 = 1000;
const HEIGHT: u32 = 600;
/// Height of each panel when a figure has several units.
const PANEL_HEIGHT: u32 = 330;
/// Longest series drawn point by point; longer ones are thinned evenly (keeping the last point).
const MAX_POINTS: usize = 4000;

/// Line colors (the "tab10" palette: distinct and readable on white).
const COLORS: [(u8, u8, u8); 10] = [
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
];

fn color(i: usize) -> RGBColor {
    let (r, g, b) = COLORS[i % COLORS.len()];
    RGBColor(r, g, b)
}

fn ensure_font() -> Result<(), String> {
    static DONE: OnceLock<Result<(), String>> = OnceLock::new();
    DONE.get_or_init(|| {
        plotters::style::register_font(FAMILY, FontStyle::Normal, FONT)
            .map_err(|_| "the embedded plot font is invalid".to_string())
    })
    .clone()
}

/// The output file stem of plot group `index` of `count` groups: `plot` for a single group, else
/// `plot_<patterns>` with the patterns made file-name safe (`*.T` -> `plot_all.T`).
pub fn file_stem(patterns: &[String], index: usize, count: usize) -> String {
    if count <= 1 {
        return "plot".into();
    }
    let mut s = String::from("plot_");
    let joined = patterns.join("+");
    for c in joined.chars() {
        match c {
            '*' => s.push_str("all"),
            '?' => s.push('X'),
            c if c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-' | '+') => s.push(c),
            _ => s.push('_'),
        }
    }
    if s.len() > 80 || s == "plot_" {
        s = format!("plot_{}", index + 1);
    }
    s
}

/// Plots the variables of `results` matching `patterns` into `<dir>/<stem>.png` and `.svg`;
/// returns the files written. Errors if nothing matches or nothing was recorded.
pub fn plot_group(
    results: &Results,
    patterns: &[String],
    dir: &Path,
    stem: &str,
    title: &str,
) -> Result<Vec<PathBuf>, String> {
    let sel = results.select(patterns);
    if sel.names.is_empty() {
        return Err(format!(
            "--plot {}: no recorded variable matches (recorded: {})",
            patterns.join(","),
            preview(&results.names)
        ));
    }
    if sel.time.is_empty() {
        return Err(format!(
            "--plot {}: no output time was recorded",
            patterns.join(",")
        ));
    }
    ensure_font()?;
    // One panel per unit, stacked.
    let n_panels = panels(&sel).len() as u32;
    let height = if n_panels <= 1 {
        HEIGHT
    } else {
        40 + PANEL_HEIGHT * n_panels
    };
    let png = dir.join(format!("{stem}.png"));
    let svg = dir.join(format!("{stem}.svg"));
    {
        let root = BitMapBackend::new(&png, (WIDTH, height)).into_drawing_area();
        draw(&root, &sel, title).map_err(|e| format!("cannot draw `{}`: {e}", png.display()))?;
    }
    {
        let root = SVGBackend::new(&svg, (WIDTH, height)).into_drawing_area();
        draw(&root, &sel, title).map_err(|e| format!("cannot draw `{}`: {e}", svg.display()))?;
    }
    Ok(vec![png, svg])
}

fn preview(names: &[String]) -> String {
    if names.is_empty() {
        return "none".into();
    }
    let mut s = names.iter().take(8).cloned().collect::<Vec<_>>().join(", ");
    if names.len() > 8 {
        s.push_str(&format!(", ... ({} in all)", names.len()));
    }
    s
}

fn label(name: &str, unit: &str) -> String {
    if unit.is_empty() {
        name.to_string()
    } else {
        format!("{name} [{unit}]")
    }
}

/// The y-axis label of a panel: the variable with its unit for one variable, else the common
/// unit (panels hold one unit each; mixed units only if called on a mixed set).
pub fn y_label(sel: &Results) -> String {
    if sel.names.len() == 1 {
        return label(&sel.names[0], &sel.units[0]);
    }
    let first = sel.units.first().map_or("", String::as_str);
    if sel.units.iter().all(|u| u == first) {
        if first.is_empty() {
            "value".into()
        } else {
            format!("value [{first}]")
        }
    } else {
        "value (units in legend)".into()
    }
}

/// Axis range from finite values, padded by 5 %; never empty.
fn range(values: impl Iterator<Item = f64>, pad: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    if hi - lo <= f64::EPSILON * hi.abs().max(lo.abs()) || !(hi - lo).is_finite() {
        let d = if lo == 0.0 { 1.0 } else { 0.05 * lo.abs() };
        return (lo - d, hi + d);
    }
    if pad {
        let d = 0.05 * (hi - lo);
        (lo - d, hi + d)
    } else {
        (lo, hi)
    }
}

/// Tick labels for an axis spanning `lo..hi`: scientific when the magnitudes are very small or
/// large, else plain decimals with as many digits as the tick spacing needs (same style on the
/// whole axis).
pub fn tick(v: f64, lo: f64, hi: f64) -> String {
    let mag = lo.abs().max(hi.abs());
    let step = ((hi - lo) / 10.0).abs();
    if v == 0.0 || v.abs() < 1e-12 * mag {
        return "0".into();
    }
    if !(1e-3..1e6).contains(&mag) || !step.is_normal() {
        return format!("{v:.2e}");
    }
    let decimals = (-step.log10().floor() + 1.0).clamp(0.0, 12.0) as usize;
    let s = format!("{v:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        &s
    };
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

/// Groups the variables by unit, in order of first appearance: one panel per unit.
fn panels(sel: &Results) -> Vec<Vec<usize>> {
    let mut out: Vec<(String, Vec<usize>)> = Vec::new();
    for (i, u) in sel.units.iter().enumerate() {
        match out.iter_mut().find(|(v, _)| v == u) {
            Some((_, idx)) => idx.push(i),
            None => out.push((u.clone(), vec![i])),
        }
    }
    out.into_iter().map(|(_, idx)| idx).collect()
}

/// Runs of consecutive finite points, thinned to at most [`MAX_POINTS`] overall.
fn segments(t: &[f64], y: &[f64]) -> Vec<Vec<(f64, f64)>> {
    let n = t.len().min(y.len());
    let stride = n.div_ceil(MAX_POINTS).max(1);
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut cur = Vec::new();
    for i in (0..n).filter(|i| i % stride == 0 || *i == n - 1) {
        if t[i].is_finite() && y[i].is_finite() {
            cur.push((t[i], y[i]));
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    sel: &Results,
    title: &str,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    let groups = panels(sel);
    let root = root.titled(title, (FAMILY, 22))?;
    let areas = root.split_evenly((groups.len(), 1));
    let (t0, t1) = range(sel.time.iter().copied(), false);
    for (area, idx) in areas.iter().zip(&groups) {
        let part = subset(sel, idx);
        draw_panel(area, &part, idx[0], t0, t1)?;
    }
    root.present()?;
    Ok(())
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    sel: &Results,
    color_offset: usize,
    t0: f64,
    t1: f64,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (y0, y1) = range(sel.columns.iter().flatten().copied(), true);
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .margin_right(30)
        .x_label_area_size(45)
        .y_label_area_size(85)
        .build_cartesian_2d(t0..t1, y0..y1)?;
    let xfmt = move |v: &f64| tick(*v, t0, t1);
    let yfmt = move |v: &f64| tick(*v, y0, y1);
    chart
        .configure_mesh()
        .x_desc("time [s]")
        .y_desc(y_label(sel))
        .label_style((FAMILY, 14))
        .axis_desc_style((FAMILY, 16))
        .x_label_formatter(&xfmt)
        .y_label_formatter(&yfmt)
        .light_line_style(RGBColor(240, 240, 240))
        .draw()?;
    for (i, (name, col)) in sel.names.iter().zip(&sel.columns).enumerate() {
        let color = color(color_offset + i);
        let segs = segments(&sel.time, col);
        for (k, seg) in segs.into_iter().enumerate() {
            let s = chart.draw_series(LineSeries::new(seg, color.stroke_width(2)))?;
            if k == 0 {
                s.label(label(name, &sel.units[i])).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
            }
        }
    }
    chart
        .configure_series_labels()
        .label_font((FAMILY, 14))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()?;
    Ok(())
}

/// The columns `idx` of `r` as results of their own.
fn subset(r: &Results, idx: &[usize]) -> Results {
    Results {
        names: idx.iter().map(|&i| r.names[i].clone()).collect(),
        units: idx.iter().map(|&i| r.units[i].clone()).collect(),
        time: r.time.clone(),
        columns: idx.iter().map(|&i| r.columns[i].clone()).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Results {
        let mut r = Results::new(
            vec!["C1.v".into(), "R1.i".into(), "hx.T".into()],
            vec!["V".into(), "A".into(), "K".into()],
        );
        for k in 0..=200 {
            let t = k as f64 * 0.01;
            let gap = if k == 50 { f64::NAN } else { (-t).exp() };
            r.push_row(t, &[1.0 - (-t).exp(), gap, 300.0]);
        }
        r
    }

    #[test]
    fn writes_png_and_svg() {
        let dir = std::env::temp_dir().join(format!("t2t-plot-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let files = plot_group(&sample(), &["*".into()], &dir, "plot", "rc").unwrap();
        let png = std::fs::read(&files[0]).unwrap();
        assert_eq!(&png[1..4], b"PNG");
        assert!(png.len() > 5000, "a real picture: {} bytes", png.len());
        let svg = std::fs::read_to_string(&files[1]).unwrap();
        assert!(svg.contains("<svg") && svg.contains("time [s]") && svg.contains("C1.v [V]"));
        // A constant series and a single point still plot.
        let mut one = Results::new(vec!["x".into()], vec![]);
        one.push_row(0.0, &[0.0]);
        plot_group(&one, &["x".into()], &dir, "one", "one").unwrap();
        assert!(plot_group(&sample(), &["nope".into()], &dir, "p", "t")
            .unwrap_err()
            .contains("no recorded variable"));
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn labels() {
        let r = sample();
        assert_eq!(y_label(&r.select(&["C1.v".into()])), "C1.v [V]");
        assert_eq!(y_label(&r), "value (units in legend)");
        assert_eq!(file_stem(&["*.T".into()], 0, 1), "plot");
        assert_eq!(
            file_stem(&["*.T".into(), "C1.v".into()], 0, 2),
            "plot_all.T+C1.v"
        );
        assert_eq!(tick(0.5, 0.0, 1.0), "0.5");
        assert_eq!(tick(0.0005, 0.0, 0.005), "0.0005");
        assert_eq!(tick(0.001, 0.0, 0.005), "0.001");
        assert_eq!(tick(1e-7, 0.0, 1e-6), "1.00e-7");
        assert_eq!(tick(300.0, 290.0, 310.0), "300");
        assert_eq!(tick(-0.0, -1.0, 1.0), "0");
        assert_eq!(panels(&r), vec![vec![0], vec![1], vec![2]]);
        assert_eq!(range([2.0, 2.0].into_iter(), true), (1.9, 2.1));
        assert_eq!(segments(&[0.0, 1.0, 2.0], &[1.0, f64::NAN, 3.0]).len(), 2);
    }
}
