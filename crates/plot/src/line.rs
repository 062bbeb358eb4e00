//! Stacked line-plot panels.

use crate::PlotError;
use crate::style::{PALETTE, ensure_fonts, tick};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// One curve.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend label.
    pub name: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates (non-finite values are skipped).
    pub y: Vec<f64>,
    /// Draw dashed (for references and thresholds).
    pub dashed: bool,
    /// Palette index, so one run keeps its colour across panels; by position if `None`.
    pub color: Option<usize>,
}

impl Series {
    /// A solid curve.
    pub fn new(name: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self {
            name: name.into(),
            x,
            y,
            dashed: false,
            color: None,
        }
    }
}

/// One panel: axes with curves.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Panel {
    /// Ordinate label, with unit.
    pub y_label: String,
    /// The curves.
    pub series: Vec<Series>,
    /// Fixed ordinate range; automatic if `None`.
    pub y_range: Option<(f64, f64)>,
}

/// Panels stacked vertically over a shared abscissa.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Figure {
    /// Title above the first panel.
    pub title: String,
    /// Abscissa label, with unit.
    pub x_label: String,
    /// The panels, top to bottom.
    pub panels: Vec<Panel>,
    /// Pixel size (width, height); default 1000 × 320 per panel + 80.
    pub size: Option<(u32, u32)>,
}

/// Writes `figure` as a PNG and an SVG.
pub fn save_figure(figure: &Figure, png: &Path, svg: &Path) -> Result<(), PlotError> {
    ensure_fonts();
    let n = figure.panels.len().max(1) as u32;
    let size = figure.size.unwrap_or((1000, 80 + 320 * n));
    let present_err = |p: &Path, e: String| PlotError::Draw {
        path: p.display().to_string(),
        message: e,
    };
    {
        let root = BitMapBackend::new(png, size).into_drawing_area();
        draw(figure, &root, png)?;
        root.present()
            .map_err(|e| present_err(png, e.to_string()))?;
    }
    let root = SVGBackend::new(svg, size).into_drawing_area();
    draw(figure, &root, svg)?;
    root.present()
        .map_err(|e| present_err(svg, e.to_string()))?;
    Ok(())
}

fn draw<DB: DrawingBackend>(
    figure: &Figure,
    root: &DrawingArea<DB, Shift>,
    path: &Path,
) -> Result<(), PlotError> {
    let fail = |m: String| PlotError::Draw {
        path: path.display().to_string(),
        message: m,
    };
    if figure.panels.is_empty() || figure.panels.iter().all(|p| p.series.is_empty()) {
        return Err(PlotError::Data {
            path: path.display().to_string(),
            message: "nothing to plot".into(),
        });
    }
    root.fill(&WHITE).map_err(|e| fail(e.to_string()))?;
    let (top, body) = root.split_vertically(40);
    top.titled(&figure.title, ("sans-serif", 22))
        .map_err(|e| fail(e.to_string()))?;
    let x_range = x_range(figure);
    // One legend per figure, in a column right of the panels, outside the data (issue 14: a
    // semi-transparent legend inside every panel hid peaks and repeated itself).
    let entries = legend_entries(figure);
    let body = if entries.is_empty() {
        body
    } else {
        let (w, _) = body.dim_in_pixel();
        let longest = entries
            .iter()
            .map(|e| e.0.chars().count())
            .max()
            .unwrap_or(0);
        let width = (46 + 8 * longest as u32).clamp(150, w / 3);
        let (plots, legend) = body.split_horizontally(w - width);
        draw_legend(&legend, &entries).map_err(fail)?;
        plots
    };
    let areas = body.split_evenly((figure.panels.len(), 1));
    for (i, (panel, area)) in figure.panels.iter().zip(areas.iter()).enumerate() {
        let last = i + 1 == figure.panels.len();
        draw_panel(
            panel,
            area,
            x_range,
            if last { &figure.x_label } else { "" },
        )
        .map_err(fail)?;
    }
    Ok(())
}

/// A legend entry: label, palette index, dashed.
type Entry = (String, usize, bool);

/// The figure's distinct labelled curves, in order of first appearance (a run drawn in several
/// panels is listed once).
fn legend_entries(figure: &Figure) -> Vec<Entry> {
    let mut entries: Vec<Entry> = Vec::new();
    for panel in &figure.panels {
        for (i, s) in panel.series.iter().enumerate() {
            let e = (s.name.clone(), s.color.unwrap_or(i), s.dashed);
            if !s.name.is_empty() && !entries.contains(&e) {
                entries.push(e);
            }
        }
    }
    entries
}

fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[Entry],
) -> Result<(), String> {
    let font = ("sans-serif", 14).into_font();
    for (k, (name, color, dashed)) in entries.iter().enumerate() {
        let color = PALETTE[color % PALETTE.len()];
        let y = 24 + 22 * k as i32;
        let segments: Vec<(i32, i32)> = if *dashed {
            vec![(6, 13), (17, 24)]
        } else {
            vec![(6, 28)]
        };
        for (a, b) in segments {
            area.draw(&PathElement::new(
                vec![(a, y), (b, y)],
                color.stroke_width(3),
            ))
            .map_err(|e| e.to_string())?;
        }
        area.draw(&Text::new(
            name.clone(),
            (36, y - 8),
            font.clone().color(&BLACK),
        ))
        .map_err(|e| e.to_string())?;
    }
    Ok(())
}

fn x_range(figure: &Figure) -> (f64, f64) {
    let xs = figure
        .panels
        .iter()
        .flat_map(|p| p.series.iter())
        .flat_map(|s| s.x.iter().copied());
    padded(finite_range(xs), 0.0)
}

fn finite_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        })
}

/// A range widened by `pad` of its span, never empty.
fn padded((lo, hi): (f64, f64), pad: f64) -> (f64, f64) {
    if !lo.is_finite() || !hi.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo <= f64::EPSILON * lo.abs().max(1e-300) {
        let d = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        return (lo - d, hi + d);
    }
    let d = (hi - lo) * pad;
    (lo - d, hi + d)
}

fn draw_panel<DB: DrawingBackend>(
    panel: &Panel,
    area: &DrawingArea<DB, Shift>,
    (x0, x1): (f64, f64),
    x_label: &str,
) -> Result<(), String> {
    let ys = panel.series.iter().flat_map(|s| s.y.iter().copied());
    let (y0, y1) = panel
        .y_range
        .unwrap_or_else(|| padded(finite_range(ys), 0.05));
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .x_label_area_size(if x_label.is_empty() { 28 } else { 48 })
        .y_label_area_size(84)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| e.to_string())?;
    let (xs, ys) = (x1 - x0, y1 - y0);
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(panel.y_label.as_str())
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .x_label_formatter(&|v| tick(*v, xs))
        .y_label_formatter(&|v| tick(*v, ys))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| e.to_string())?;
    for (i, s) in panel.series.iter().enumerate() {
        let color = PALETTE[s.color.unwrap_or(i) % PALETTE.len()];
        let pts: Vec<(f64, f64)> =
            s.x.iter()
                .zip(&s.y)
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .map(|(x, y)| (*x, *y))
                .collect();
        let pts = decimate(pts, 1200);
        let style = color.stroke_width(2);
        if s.dashed {
            chart
                .draw_series(DashedLineSeries::new(pts, 8, 5, style))
                .map_err(|e| e.to_string())?;
        } else {
            chart
                .draw_series(LineSeries::new(pts, style))
                .map_err(|e| e.to_string())?;
        }
    }
    Ok(())
}

/// Keeps at most about `2 · buckets` points of a curve ordered in x: the first and last point
/// and, per bucket of equal point count, its minimum and maximum in y (in x order), so spikes
/// and envelopes survive while the files stay small.
pub fn decimate(pts: Vec<(f64, f64)>, buckets: usize) -> Vec<(f64, f64)> {
    if pts.len() <= 2 * buckets || buckets == 0 {
        return pts;
    }
    let size = pts.len().div_ceil(buckets);
    let mut out = Vec::with_capacity(2 * buckets + 2);
    out.push(pts[0]);
    for chunk in pts.chunks(size) {
        let (mut lo, mut hi) = (0, 0);
        for (i, p) in chunk.iter().enumerate() {
            if p.1 < chunk[lo].1 {
                lo = i;
            }
            if p.1 > chunk[hi].1 {
                hi = i;
            }
        }
        let (a, b) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        out.push(chunk[a]);
        if b != a {
            out.push(chunk[b]);
        }
    }
    out.push(pts[pts.len() - 1]);
    out
}

#[cfg(test)]
mod tests {
    #[test]
    fn decimation_keeps_spikes_and_ends() {
        let pts: Vec<(f64, f64)> = (0..10_000)
            .map(|i| {
                (
                    f64::from(i),
                    if i == 4321 {
                        9.0
                    } else {
                        (f64::from(i) * 0.01).sin()
                    },
                )
            })
            .collect();
        let d = super::decimate(pts.clone(), 500);
        assert!(d.len() <= 1002, "{}", d.len());
        assert_eq!(d[0], pts[0]);
        assert_eq!(*d.last().unwrap(), pts[9999]);
        assert!(d.iter().any(|p| p.1 == 9.0));
        assert!(d.windows(2).all(|w| w[1].0 >= w[0].0));
        assert_eq!(super::decimate(pts[..100].to_vec(), 500).len(), 100);
    }

    use super::*;

    #[test]
    fn writes_a_valid_png_and_svg() {
        let dir = std::env::temp_dir().join(format!("impadm-plot-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let t: Vec<f64> = (0..200).map(|i| f64::from(i) * 0.005).collect();
        let fig = Figure {
            title: "test".into(),
            x_label: "t (s)".into(),
            panels: vec![
                Panel {
                    y_label: "x − x_r (m)".into(),
                    series: vec![Series::new(
                        "sin",
                        t.clone(),
                        t.iter().map(|v| 1e-3 * v.sin()).collect(),
                    )],
                    y_range: None,
                },
                Panel {
                    y_label: "n".into(),
                    series: vec![Series::new("", t.clone(), vec![0.5; 200])],
                    y_range: Some((0.0, 1.0)),
                },
            ],
            size: None,
        };
        let (png, svg) = (dir.join("a.png"), dir.join("a.svg"));
        save_figure(&fig, &png, &svg).unwrap();
        let bytes = std::fs::read(&png).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        let text = std::fs::read_to_string(&svg).unwrap();
        assert!(
            text.starts_with("<svg") && text.contains("x − x_r (m)"),
            "{}",
            &text[..200.min(text.len())]
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// Issue 14: every panel drew its own legend inside the data. One legend per figure, right
    /// of the panels, lists each labelled curve once.
    #[test]
    fn one_legend_per_figure_outside_the_panels() {
        let t: Vec<f64> = (0..100).map(f64::from).collect();
        let run = |name: &str, c: usize| {
            let mut s = Series::new(name, t.clone(), t.clone());
            s.color = Some(c);
            s
        };
        let panel = |series| Panel {
            y_label: "y".into(),
            series,
            y_range: None,
        };
        let fig = Figure {
            title: "t".into(),
            x_label: "t (s)".into(),
            panels: vec![
                panel(vec![run("impedance", 0), run("admittance", 1)]),
                panel(vec![run("impedance", 0), run("admittance", 1)]),
            ],
            size: None,
        };
        let dir = std::env::temp_dir().join(format!("impadm-legend-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (png, svg) = (dir.join("l.png"), dir.join("l.svg"));
        save_figure(&fig, &png, &svg).unwrap();
        let text = std::fs::read_to_string(&svg).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        // Each label is drawn once, and right of every data line.
        assert_eq!(text.matches(">\nimpedance\n<").count(), 1, "{text}");
        let label_x: f64 = text
            .split(">\nimpedance\n<")
            .next()
            .and_then(|head| head.rsplit("<text x=\"").next())
            .and_then(|t| t.split('"').next())
            .unwrap()
            .parse()
            .unwrap();
        let max_line_x = text
            .split("<polyline")
            .skip(1)
            .flat_map(|p| {
                let pts = p
                    .split("points=\"")
                    .nth(1)
                    .unwrap()
                    .split('"')
                    .next()
                    .unwrap();
                pts.split(' ')
                    .filter_map(|xy| xy.split(',').next()?.parse::<f64>().ok())
                    .collect::<Vec<_>>()
            })
            .fold(0.0f64, f64::max);
        assert!(
            label_x > max_line_x,
            "legend at x = {label_x}, data up to {max_line_x}"
        );
    }

    #[test]
    fn an_empty_figure_is_an_error() {
        let fig = Figure::default();
        let p = std::env::temp_dir().join("impadm-empty.png");
        assert!(matches!(
            save_figure(&fig, &p, &p.with_extension("svg")),
            Err(PlotError::Data { .. })
        ));
    }
}
