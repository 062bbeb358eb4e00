//! Heat maps of a scalar over a regular grid, with a colour bar, an optional level contour and
//! overlaid curves (the optimal-n map of thesis figs 4.7/5.8, stability maps with ρ = 1).

use crate::PlotError;
use crate::line::Series;
use crate::style::{PALETTE, ensure_fonts, tick};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// A scalar field `z[iy][ix]` at cell centres `(x[ix], y[iy])` (both ascending, evenly spaced or
/// not; each cell spans halfway to its neighbours).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Heatmap {
    /// Title.
    pub title: String,
    /// Abscissa label, with unit.
    pub x_label: String,
    /// Ordinate label, with unit.
    pub y_label: String,
    /// Colour-bar label, with unit.
    pub z_label: String,
    /// Cell centres along x.
    pub x: Vec<f64>,
    /// Cell centres along y.
    pub y: Vec<f64>,
    /// Values, `z[iy][ix]`; non-finite cells are drawn grey (e.g. unstable runs).
    pub z: Vec<Vec<f64>>,
    /// Colour by `log10 z` (z > 0).
    pub log_scale: bool,
    /// Colour range; automatic from the finite values if `None`.
    pub z_range: Option<(f64, f64)>,
    /// Draw the level set `z = level` (e.g. ρ = 1).
    pub contour: Option<f64>,
    /// Label of the contour in the legend.
    pub contour_label: String,
    /// Curves drawn on top (e.g. the optimal duty per stiffness).
    pub overlays: Vec<Series>,
    /// What the grey cells mean, for the legend (empty: no entry).
    pub missing_label: String,
    /// Pixel size; default 1000 × 640.
    pub size: Option<(u32, u32)>,
}

/// Writes `map` as a PNG and an SVG.
pub fn save_heatmap(map: &Heatmap, png: &Path, svg: &Path) -> Result<(), PlotError> {
    ensure_fonts();
    check(map, png)?;
    let size = map.size.unwrap_or((1000, 640));
    let err = |p: &Path, e: String| PlotError::Draw {
        path: p.display().to_string(),
        message: e,
    };
    {
        let root = BitMapBackend::new(png, size).into_drawing_area();
        draw(map, &root).map_err(|e| err(png, e))?;
        root.present().map_err(|e| err(png, e.to_string()))?;
    }
    let root = SVGBackend::new(svg, size).into_drawing_area();
    draw(map, &root).map_err(|e| err(svg, e))?;
    root.present().map_err(|e| err(svg, e.to_string()))?;
    Ok(())
}

fn check(map: &Heatmap, path: &Path) -> Result<(), PlotError> {
    let bad = |m: &str| {
        Err(PlotError::Data {
            path: path.display().to_string(),
            message: m.to_string(),
        })
    };
    if map.x.is_empty() || map.y.is_empty() {
        return bad("empty grid");
    }
    if map.z.len() != map.y.len() || map.z.iter().any(|r| r.len() != map.x.len()) {
        return bad("z must have one row per y and one column per x");
    }
    let ascending = |v: &[f64]| v.windows(2).all(|w| w[1] > w[0]);
    if !ascending(&map.x) || !ascending(&map.y) {
        return bad("x and y must be strictly increasing");
    }
    Ok(())
}

/// Cell edges: halfway between centres, extended by half a step at the ends.
fn edges(c: &[f64]) -> Vec<f64> {
    if c.len() == 1 {
        return vec![c[0] - 0.5, c[0] + 0.5];
    }
    let mut e = Vec::with_capacity(c.len() + 1);
    e.push(c[0] - 0.5 * (c[1] - c[0]));
    e.extend(c.windows(2).map(|w| 0.5 * (w[0] + w[1])));
    let n = c.len();
    e.push(c[n - 1] + 0.5 * (c[n - 1] - c[n - 2]));
    e
}

/// Viridis, sampled at 9 stops, linearly interpolated.
fn viridis(u: f64) -> RGBColor {
    const STOPS: [(u8, u8, u8); 9] = [
        (68, 1, 84),
        (71, 44, 122),
        (59, 81, 139),
        (44, 113, 142),
        (33, 144, 141),
        (39, 173, 129),
        (92, 200, 99),
        (170, 220, 50),
        (253, 231, 37),
    ];
    let u = u.clamp(0.0, 1.0) * (STOPS.len() - 1) as f64;
    let i = (u.floor() as usize).min(STOPS.len() - 2);
    let f = u - i as f64;
    let mix = |a: u8, b: u8| (f64::from(a) + f * (f64::from(b) - f64::from(a))).round() as u8;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

const MISSING: RGBColor = RGBColor(190, 190, 190);

/// The colour scale: value → [0, 1].
struct Scale {
    lo: f64,
    hi: f64,
    log: bool,
}

impl Scale {
    fn new(map: &Heatmap) -> Self {
        let t = |v: f64| if map.log_scale { v.log10() } else { v };
        let (lo, hi) = match map.z_range {
            Some((a, b)) => (t(a), t(b)),
            None => map
                .z
                .iter()
                .flatten()
                .map(|&v| t(v))
                .filter(|v| v.is_finite())
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                    (a.min(v), b.max(v))
                }),
        };
        let (lo, hi) = if !lo.is_finite() {
            (0.0, 1.0)
        } else if hi - lo < 1e-12 {
            (lo - 0.5, hi + 0.5)
        } else {
            (lo, hi)
        };
        Self {
            lo,
            hi,
            log: map.log_scale,
        }
    }

    fn unit(&self, v: f64) -> Option<f64> {
        let t = if self.log { v.log10() } else { v };
        t.is_finite().then(|| (t - self.lo) / (self.hi - self.lo))
    }
}

fn draw<DB: DrawingBackend>(map: &Heatmap, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.fill(&WHITE).map_err(e)?;
    let (top, body) = root.split_vertically(40);
    top.titled(&map.title, ("sans-serif", 22)).map_err(e)?;
    let w = body.dim_in_pixel().0;
    let (main, bar) = body.split_horizontally(w.saturating_sub(130));
    let scale = Scale::new(map);
    let (xe, ye) = (edges(&map.x), edges(&map.y));
    let mut chart = ChartBuilder::on(&main)
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(72)
        .build_cartesian_2d(xe[0]..xe[xe.len() - 1], ye[0]..ye[ye.len() - 1])
        .map_err(e)?;
    let (xs, ys) = (xe[xe.len() - 1] - xe[0], ye[ye.len() - 1] - ye[0]);
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(map.x_label.as_str())
        .y_desc(map.y_label.as_str())
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .x_label_formatter(&|v| tick(*v, xs))
        .y_label_formatter(&|v| tick(*v, ys))
        .draw()
        .map_err(e)?;
    let cells = map.z.iter().enumerate().flat_map(|(iy, row)| {
        let (xe, ye, scale) = (&xe, &ye, &scale);
        row.iter().enumerate().map(move |(ix, &v)| {
            let color = scale.unit(v).map_or(MISSING, viridis);
            Rectangle::new([(xe[ix], ye[iy]), (xe[ix + 1], ye[iy + 1])], color.filled())
        })
    });
    chart.draw_series(cells).map_err(e)?;
    if let Some(level) = map.contour {
        let segs = contour_segments(map, level);
        let style = BLACK.stroke_width(3);
        let mut first = true;
        for (a, b) in segs {
            let s = chart
                .draw_series(std::iter::once(PathElement::new(vec![a, b], style)))
                .map_err(e)?;
            if first && !map.contour_label.is_empty() {
                s.label(map.contour_label.as_str())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], style));
                first = false;
            }
        }
    }
    if !map.missing_label.is_empty() && map.z.iter().flatten().any(|v| !v.is_finite()) {
        chart
            .draw_series(std::iter::empty::<Rectangle<(f64, f64)>>())
            .map_err(e)?
            .label(map.missing_label.as_str())
            .legend(|(x, y)| Rectangle::new([(x, y - 6), (x + 22, y + 6)], MISSING.filled()));
    }
    for (i, s) in map.overlays.iter().enumerate() {
        let color = PALETTE[(i + 1) % PALETTE.len()];
        let pts: Vec<(f64, f64)> =
            s.x.iter()
                .zip(&s.y)
                .filter(|(a, b)| a.is_finite() && b.is_finite())
                .map(|(a, b)| (*a, *b))
                .collect();
        let style = RGBColor(255, 255, 255).stroke_width(5);
        chart
            .draw_series(LineSeries::new(pts.clone(), style))
            .map_err(e)?;
        chart
            .draw_series(LineSeries::new(pts.clone(), color.stroke_width(3)))
            .map_err(e)?
            .label(s.name.as_str())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 22, y)], color.stroke_width(3))
            });
        chart
            .draw_series(pts.iter().map(|&p| Circle::new(p, 3, color.filled())))
            .map_err(e)?;
    }
    let has_legend = !map.overlays.is_empty()
        || (map.contour.is_some() && !map.contour_label.is_empty())
        || !map.missing_label.is_empty();
    if has_legend {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font(("sans-serif", 14))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .draw()
            .map_err(e)?;
    }
    draw_bar(map, &scale, &bar).map_err(e)
}

fn draw_bar<DB: DrawingBackend>(
    map: &Heatmap,
    scale: &Scale,
    area: &DrawingArea<DB, Shift>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let mut bar = ChartBuilder::on(area)
        .margin_top(12)
        .margin_bottom(60)
        .margin_right(8)
        .y_label_area_size(0)
        .right_y_label_area_size(70)
        .build_cartesian_2d(0.0..1.0, scale.lo..scale.hi)?;
    let span = scale.hi - scale.lo;
    let log = scale.log;
    bar.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(map.z_label.as_str())
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 15))
        .y_label_formatter(&|v| {
            if log {
                format!("{:.0e}", 10f64.powf(*v))
            } else {
                tick(*v, span)
            }
        })
        .draw()?;
    let n = 120;
    bar.draw_series((0..n).map(|i| {
        let a = scale.lo + span * f64::from(i) / f64::from(n);
        let b = scale.lo + span * f64::from(i + 1) / f64::from(n);
        Rectangle::new(
            [(0.0, a), (1.0, b)],
            viridis((f64::from(i) + 0.5) / f64::from(n)).filled(),
        )
    }))?;
    Ok(())
}

type Point = (f64, f64);

/// Marching squares over the cell centres: segments of `z = level` (linear interpolation along
/// edges; saddles split by the centre value).
pub fn contour_segments(map: &Heatmap, level: f64) -> Vec<(Point, Point)> {
    let (x, y, z) = (&map.x, &map.y, &map.z);
    let mut out = Vec::new();
    for iy in 0..y.len().saturating_sub(1) {
        for ix in 0..x.len().saturating_sub(1) {
            let c = [z[iy][ix], z[iy][ix + 1], z[iy + 1][ix + 1], z[iy + 1][ix]];
            let p = [
                (x[ix], y[iy]),
                (x[ix + 1], y[iy]),
                (x[ix + 1], y[iy + 1]),
                (x[ix], y[iy + 1]),
            ];
            // Non-finite values count as above the level (unstable / missing).
            let above: Vec<bool> = c.iter().map(|v| !v.is_finite() || *v > level).collect();
            let cross = |a: usize, b: usize| {
                let (va, vb) = (c[a], c[b]);
                let f = if va.is_finite() && vb.is_finite() && (vb - va).abs() > 0.0 {
                    ((level - va) / (vb - va)).clamp(0.0, 1.0)
                } else {
                    0.5
                };
                (
                    p[a].0 + f * (p[b].0 - p[a].0),
                    p[a].1 + f * (p[b].1 - p[a].1),
                )
            };
            let edges: Vec<Point> = (0..4)
                .filter(|&k| above[k] != above[(k + 1) % 4])
                .map(|k| cross(k, (k + 1) % 4))
                .collect();
            match edges.len() {
                2 => out.push((edges[0], edges[1])),
                4 => {
                    let centre = c.iter().filter(|v| v.is_finite()).sum::<f64>() / 4.0;
                    if (centre > level) == above[0] {
                        out.push((edges[0], edges[3]));
                        out.push((edges[1], edges[2]));
                    } else {
                        out.push((edges[0], edges[1]));
                        out.push((edges[2], edges[3]));
                    }
                }
                _ => {}
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn radial() -> Heatmap {
        let x: Vec<f64> = (0..21).map(|i| f64::from(i) * 0.1 - 1.0).collect();
        let y = x.clone();
        let z = y
            .iter()
            .map(|&b| x.iter().map(|&a| (a * a + b * b).sqrt()).collect())
            .collect();
        Heatmap {
            title: "r".into(),
            x,
            y,
            z,
            contour: Some(0.5),
            contour_label: "r = 0.5".into(),
            ..Heatmap::default()
        }
    }

    #[test]
    fn contour_of_a_cone_is_a_circle() {
        let segs = contour_segments(&radial(), 0.5);
        assert!(segs.len() > 20);
        for (a, b) in segs {
            for p in [a, b] {
                let r = (p.0 * p.0 + p.1 * p.1).sqrt();
                assert!((r - 0.5).abs() < 0.02, "point {p:?} at r = {r}");
            }
        }
    }

    #[test]
    fn writes_png_and_svg_with_missing_cells() {
        let mut m = radial();
        m.z[3][4] = f64::INFINITY;
        m.missing_label = "unstable".into();
        m.log_scale = true;
        m.z[10][10] = 1e-3;
        m.overlays.push(Series::new(
            "curve",
            vec![-0.5, 0.0, 0.5],
            vec![0.2, 0.3, 0.1],
        ));
        let dir = std::env::temp_dir().join(format!("impadm-heat-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        save_heatmap(&m, &dir.join("h.png"), &dir.join("h.svg")).unwrap();
        assert_eq!(&std::fs::read(dir.join("h.png")).unwrap()[..4], b"\x89PNG");
        assert!(
            std::fs::read_to_string(dir.join("h.svg"))
                .unwrap()
                .contains("unstable")
        );
        std::fs::remove_dir_all(dir).ok();
    }

    #[test]
    fn mismatched_shapes_are_errors() {
        let mut m = radial();
        m.z.pop();
        let p = std::env::temp_dir().join("impadm-bad.png");
        assert!(matches!(
            save_heatmap(&m, &p, &p.with_extension("svg")),
            Err(PlotError::Data { .. })
        ));
    }
}
