//! Heatmaps over a regular grid, with a colour bar and optional overlaid curves.

use plotters::prelude::*;

use crate::line::Series;
use crate::style;

/// Values z[iy][ix] at cell centres x[ix], y[iy]. NaN cells are drawn grey and
/// named in the legend by `missing_label` (e.g. "no oscillation").
#[derive(Clone, Debug, Default)]
pub struct Heatmap {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub z: Vec<Vec<f64>>,
    pub x_label: String,
    pub y_label: String,
    pub z_label: String,
    /// Colour scale limits; `None` fits the finite data.
    pub z_range: Option<(f64, f64)>,
    pub overlays: Vec<Series>,
    pub missing_label: Option<String>,
}

const MISSING: RGBColor = RGBColor(200, 200, 200);

impl Heatmap {
    fn check(&self) -> Result<(), String> {
        if self.x.is_empty()
            || self.y.is_empty()
            || self.z.len() != self.y.len()
            || self.z.iter().any(|r| r.len() != self.x.len())
        {
            return Err(format!(
                "heatmap grid is {}×{} but z is {} rows",
                self.x.len(),
                self.y.len(),
                self.z.len()
            ));
        }
        Ok(())
    }

    /// The colour-scale limits: given, or the finite data's range.
    fn limits(&self) -> (f64, f64) {
        self.z_range.unwrap_or_else(|| {
            let vals = self.z.iter().flatten().copied().filter(|v| v.is_finite());
            let (lo, hi) = vals.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
            if lo.is_finite() && hi > lo {
                (lo, hi)
            } else {
                (0.0, 1.0)
            }
        })
    }

    /// One heatmap with its colour bar.
    pub fn to_svg(&self) -> Result<String, String> {
        self.check()?;
        let (width, _) = style::canvas();
        style::draw_svg(style::canvas(), |root| {
            let (main, bar) = root.split_horizontally(width - 90);
            let limits = self.limits();
            self.draw(&main, limits, None)?;
            colour_bar(&bar, limits, &self.z_label)?;
            Ok(())
        })
    }

    /// Panels on a grid (row-major, `cols` per row) sharing one colour scale and bar.
    pub fn grid_svg(panels: &[(String, Heatmap)], cols: usize) -> Result<String, String> {
        if panels.is_empty() || cols == 0 {
            return Err("a heatmap grid needs panels and columns".into());
        }
        for (_, p) in panels {
            p.check()?;
        }
        let rows = panels.len().div_ceil(cols);
        let (lo, hi) = panels
            .iter()
            .map(|(_, p)| p.limits())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |a, l| {
                (a.0.min(l.0), a.1.max(l.1))
            });
        let limits = panels[0].1.z_range.unwrap_or((lo, hi));
        // as wide and tall as still prints the tick labels readably
        let row = 250.min((style::READABLE_HEIGHT - 20) / rows as u32);
        let (w, h) = (style::READABLE_WIDTH, row * rows as u32 + 20);
        style::draw_svg((w, h), |root| {
            let (main, bar) = root.split_horizontally(w - 90);
            let areas = main.split_evenly((rows, cols));
            for (area, (title, p)) in areas.iter().zip(panels) {
                p.draw(area, limits, Some(title))?;
            }
            colour_bar(&bar, limits, &panels[0].1.z_label)?;
            Ok(())
        })
    }

    fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, plotters::coord::Shift>,
        (zmin, zmax): (f64, f64),
        title: Option<&str>,
    ) -> Result<(), String> {
        let edges = |c: &[f64]| -> Vec<f64> {
            if c.len() == 1 {
                return vec![c[0] - 0.5, c[0] + 0.5];
            }
            let mut e = vec![c[0] - (c[1] - c[0]) / 2.0];
            e.extend(c.windows(2).map(|w| (w[0] + w[1]) / 2.0));
            e.push(c[c.len() - 1] + (c[c.len() - 1] - c[c.len() - 2]) / 2.0);
            e
        };
        let (xe, ye) = (edges(&self.x), edges(&self.y));
        let mut builder = ChartBuilder::on(area);
        builder
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(52);
        if let Some(t) = title {
            builder.caption(t, (style::FONT, style::TICK_SIZE));
        }
        let mut chart = builder
            .build_cartesian_2d(xe[0]..xe[xe.len() - 1], ye[0]..ye[ye.len() - 1])
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(self.x_label.as_str())
            .y_desc(self.y_label.as_str())
            .axis_desc_style((style::FONT, style::LABEL_SIZE))
            .label_style((style::FONT, style::TICK_SIZE))
            .x_label_formatter(&style::tick)
            .y_label_formatter(&style::tick)
            .x_labels(5)
            .y_labels(5)
            .draw()
            .map_err(|e| e.to_string())?;
        let cells = (0..self.y.len()).flat_map(|iy| (0..self.x.len()).map(move |ix| (ix, iy)));
        chart
            .draw_series(cells.map(|(ix, iy)| {
                let v = self.z[iy][ix];
                let colour = if v.is_finite() {
                    style::sequential((v - zmin) / (zmax - zmin))
                } else {
                    MISSING
                };
                Rectangle::new(
                    [(xe[ix], ye[iy]), (xe[ix + 1], ye[iy + 1])],
                    colour.filled(),
                )
            }))
            .map_err(|e| e.to_string())?;
        for (i, s) in self.overlays.iter().enumerate() {
            let colour = if i == 0 {
                BLACK
            } else {
                style::series_colour(i)
            };
            let pts: Vec<(f64, f64)> =
                s.x.iter()
                    .copied()
                    .zip(s.y.iter().copied())
                    .filter(|(x, y)| x.is_finite() && y.is_finite())
                    .collect();
            match s.style {
                crate::SeriesStyle::Dashed => chart
                    .draw_series(DashedLineSeries::new(
                        pts,
                        6,
                        4,
                        colour.stroke_width(2).into(),
                    ))
                    .map(|_| ()),
                _ => chart
                    .draw_series(LineSeries::new(pts, colour.stroke_width(2)))
                    .map(|_| ()),
            }
            .map_err(|e| e.to_string())?;
        }
        // a value beyond a fixed colour scale is marked, never silently saturated
        let beyond: Vec<(f64, f64)> = cells_beyond(&self.z, self.z_range)
            .map(|(ix, iy)| (self.x[ix], self.y[iy]))
            .collect();
        chart
            .draw_series(
                beyond
                    .iter()
                    .map(|&p| Cross::new(p, 4, WHITE.stroke_width(2))),
            )
            .map_err(|e| e.to_string())?;
        let mut keys: Vec<(RGBColor, String)> = Vec::new();
        if let Some(label) = &self.missing_label {
            if self.z.iter().flatten().any(|v| !v.is_finite()) {
                keys.push((MISSING, label.clone()));
            }
        }
        if let (false, Some((lo, hi))) = (beyond.is_empty(), self.z_range) {
            let range = format!("{}–{}", style::tick(&lo), style::tick(&hi));
            keys.push((BLACK, format!("×: outside the scale {range}")));
        }
        for (k, (colour, label)) in keys.into_iter().enumerate() {
            let y = 16 + 16 * k as i32;
            area.draw(&Rectangle::new([(70, y), (82, y + 12)], colour.filled()))
                .map_err(|e| e.to_string())?;
            area.draw(&Text::new(label, (86, y), (style::FONT, style::TICK_SIZE)))
                .map_err(|e| e.to_string())?;
        }
        Ok(())
    }
}

/// The cells (ix, iy) whose finite value lies outside the fixed colour
/// scale `z_range`.
fn cells_beyond(
    z: &[Vec<f64>],
    z_range: Option<(f64, f64)>,
) -> impl Iterator<Item = (usize, usize)> + '_ {
    z.iter().enumerate().flat_map(move |(iy, row)| {
        row.iter().enumerate().filter_map(move |(ix, v)| {
            let (lo, hi) = z_range?;
            (v.is_finite() && (*v < lo || *v > hi)).then_some((ix, iy))
        })
    })
}

fn colour_bar<DB: DrawingBackend>(
    bar: &DrawingArea<DB, plotters::coord::Shift>,
    (zmin, zmax): (f64, f64),
    label: &str,
) -> Result<(), String> {
    let mut cb = ChartBuilder::on(bar)
        .margin_top(12)
        .margin_bottom(56)
        .margin_right(40)
        .y_label_area_size(0)
        .right_y_label_area_size(40)
        .build_cartesian_2d(0.0..1.0, zmin..zmax)
        .map_err(|e| e.to_string())?;
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(label)
        .axis_desc_style((style::FONT, style::TICK_SIZE))
        .label_style((style::FONT, style::TICK_SIZE))
        .y_label_formatter(&style::tick)
        .draw()
        .map_err(|e| e.to_string())?;
    let steps = 64;
    cb.draw_series((0..steps).map(|i| {
        let (a, b) = (i as f64 / steps as f64, (i + 1) as f64 / steps as f64);
        let (za, zb) = (zmin + a * (zmax - zmin), zmin + b * (zmax - zmin));
        Rectangle::new(
            [(0.0, za), (1.0, zb)],
            style::sequential((a + b) / 2.0).filled(),
        )
    }))
    .map_err(|e| e.to_string())?;
    Ok(())
}

/// A small "+" at (x, y), half-widths `dx` and `dy`, as two overlay segments
/// (heatmaps overlay lines only).
pub fn plus_marker(x: f64, y: f64, dx: f64, dy: f64) -> [Series; 2] {
    let segment = |x: Vec<f64>, y: Vec<f64>| Series {
        label: String::new(),
        x,
        y,
        style: crate::line::SeriesStyle::Line,
        colour: None,
    };
    [
        segment(vec![x - dx, x + dx], vec![y, y]),
        segment(vec![x, x], vec![y - dy, y + dy]),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_every_cell_and_rejects_ragged_grids() {
        let map = Heatmap {
            x: vec![0.0, 1.0, 2.0],
            y: vec![0.0, 1.0],
            z: vec![vec![0.0, 0.5, 1.0], vec![f64::NAN, 0.2, 0.3]],
            x_label: "K_r".into(),
            y_label: "t0/Tn".into(),
            z_label: "power (W)".into(),
            missing_label: Some("no oscillation".into()),
            ..Default::default()
        };
        let svg = map.to_svg().unwrap();
        assert!(svg.contains("no oscillation") && svg.contains("power (W)"));
        // The grey of a missing cell is present.
        assert!(svg.contains("#C8C8C8"), "missing cell not drawn");
        let grid =
            Heatmap::grid_svg(&[("a".into(), map.clone()), ("b".into(), map.clone())], 2).unwrap();
        assert!(
            crate::style::svg_texts(&grid).iter().any(|t| t == "a"),
            "panel title missing"
        );
        // a value beyond a fixed scale is marked and counted, not saturated silently
        let fixed = Heatmap {
            z_range: Some((0.0, 0.5)),
            ..map.clone()
        };
        assert_eq!(
            cells_beyond(&fixed.z, fixed.z_range).collect::<Vec<_>>(),
            [(2, 0)]
        );
        let svg = fixed.to_svg().unwrap();
        assert!(
            crate::style::svg_texts(&svg)
                .iter()
                .any(|t| t == "×: outside the scale 0.0–0.5"),
            "no flag"
        );
        assert_eq!(cells_beyond(&map.z, None).count(), 0);
        let bad = Heatmap {
            z: vec![vec![1.0]],
            ..map
        };
        assert!(bad.to_svg().is_err());
    }
}
