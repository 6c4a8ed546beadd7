//! Scatter charts with error bars and arrows: points with optional horizontal
//! and vertical error bars (mean ± SD), arrows from one point to another, and
//! ordinary line series (fits) on the same axes.

use plotters::prelude::*;

use crate::line::{Series, SeriesStyle};
use crate::style;

/// Points with optional symmetric error bars (same length as `x`).
#[derive(Clone, Debug, Default)]
pub struct ErrorSeries {
    pub label: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub x_err: Option<Vec<f64>>,
    pub y_err: Option<Vec<f64>>,
    /// Palette index; `None` takes the series' position.
    pub colour: Option<usize>,
}

/// An arrow from `from` to `to` in data coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Arrow {
    pub from: (f64, f64),
    pub to: (f64, f64),
}

/// A scatter chart with error bars, arrows (drawn grey, under the points)
/// and line series.
#[derive(Clone, Debug, Default)]
pub struct ErrorBarChart {
    pub x_label: String,
    pub y_label: String,
    pub points: Vec<ErrorSeries>,
    pub lines: Vec<Series>,
    pub arrows: Vec<Arrow>,
    /// Legend entry for the arrows (none when `None`).
    pub arrow_label: Option<String>,
    pub x_range: Option<(f64, f64)>,
    pub y_range: Option<(f64, f64)>,
    pub legend: bool,
}

const ARROW: RGBColor = RGBColor(150, 150, 150);

impl ErrorBarChart {
    /// The ranges drawn: the asked ones widened to every error bar, arrow
    /// and line (nothing is clipped), padded by 5 % where the data set them.
    pub fn ranges(&self) -> ((f64, f64), (f64, f64)) {
        let mut xs: Vec<f64> = Vec::new();
        let mut ys: Vec<f64> = Vec::new();
        for s in &self.points {
            for i in 0..s.x.len().min(s.y.len()) {
                let ex = s
                    .x_err
                    .as_ref()
                    .and_then(|e| e.get(i))
                    .copied()
                    .filter(|v| v.is_finite())
                    .unwrap_or(0.0);
                let ey = s
                    .y_err
                    .as_ref()
                    .and_then(|e| e.get(i))
                    .copied()
                    .filter(|v| v.is_finite())
                    .unwrap_or(0.0);
                xs.extend([s.x[i] - ex, s.x[i] + ex]);
                ys.extend([s.y[i] - ey, s.y[i] + ey]);
            }
        }
        for a in &self.arrows {
            xs.extend([a.from.0, a.to.0]);
            ys.extend([a.from.1, a.to.1]);
        }
        for l in &self.lines {
            xs.extend(l.x.iter().copied());
            ys.extend(l.y.iter().copied());
        }
        (
            style::axis_range(self.x_range, xs.into_iter(), 0.05),
            style::axis_range(self.y_range, ys.into_iter(), 0.05),
        )
    }

    /// Renders the chart as an SVG document.
    pub fn to_svg(&self) -> Result<String, String> {
        let ((x0, x1), (y0, y1)) = self.ranges();
        style::draw_svg(style::canvas(), |root| {
            // every drawn point, bar end and line vertex counts as data
            let mut points: Vec<(f64, f64)> = Vec::new();
            for s in &self.points {
                for j in 0..s.x.len().min(s.y.len()) {
                    let e = |v: &Option<Vec<f64>>| {
                        v.as_ref().and_then(|v| v.get(j)).copied().unwrap_or(0.0)
                    };
                    let (ex, ey) = (e(&s.x_err), e(&s.y_err));
                    points.extend([
                        (s.x[j], s.y[j]),
                        (s.x[j], s.y[j] - ey),
                        (s.x[j], s.y[j] + ey),
                        (s.x[j] - ex, s.y[j]),
                        (s.x[j] + ex, s.y[j]),
                    ]);
                }
            }
            for l in &self.lines {
                points.extend(l.x.iter().copied().zip(l.y.iter().copied()));
            }
            let mut labels: Vec<&str> = self.points.iter().map(|s| s.label.as_str()).collect();
            labels.extend(self.lines.iter().map(|l| l.label.as_str()));
            labels.extend(self.arrow_label.as_deref());
            labels.retain(|l| !l.is_empty());
            let legend =
                style::place_legend(&points, (x0, x1), (y0, y1), &labels, self.y_range.is_none());
            let y1 = if self.legend { legend.y_top } else { y1 };
            let mut chart =
                style::xy_axes(root, (x0, x1), (y0, y1), &self.x_label, &self.y_label, None)?;
            // Arrows first, so points sit on top of them.
            let finite = |p: (f64, f64)| p.0.is_finite() && p.1.is_finite();
            let arrows: Vec<Arrow> = self
                .arrows
                .iter()
                .copied()
                .filter(|a| finite(a.from) && finite(a.to))
                .collect();
            if !arrows.is_empty() {
                let anno = chart
                    .draw_series(
                        arrows
                            .iter()
                            .map(|a| PathElement::new(vec![a.from, a.to], ARROW.stroke_width(1))),
                    )
                    .map_err(|e| e.to_string())?;
                if let (true, Some(label)) = (self.legend, &self.arrow_label) {
                    anno.label(label.clone()).legend(|(x, y)| {
                        PathElement::new(vec![(x, y), (x + 18, y)], ARROW.stroke_width(1))
                    });
                }
                for a in &arrows {
                    let (fx, fy) = chart.backend_coord(&a.from);
                    let (tx, ty) = chart.backend_coord(&a.to);
                    if let Some(head) =
                        arrow_head((fx as f64, fy as f64), (tx as f64, ty as f64), 7.0)
                    {
                        root.draw(&Polygon::new(head, ARROW.filled()))
                            .map_err(|e| e.to_string())?;
                    }
                }
            }
            for (i, s) in self.lines.iter().enumerate() {
                let colour = style::series_colour(s.colour.unwrap_or(self.points.len() + i));
                let pts =
                    s.x.iter()
                        .copied()
                        .zip(s.y.iter().copied())
                        .filter(|(x, y)| x.is_finite() && y.is_finite());
                let anno = match s.style {
                    SeriesStyle::Line => {
                        chart.draw_series(LineSeries::new(pts, colour.stroke_width(2)))
                    }
                    SeriesStyle::Dashed => {
                        chart.draw_series(DashedLineSeries::new(pts, 6, 4, colour.stroke_width(2)))
                    }
                    SeriesStyle::Points => {
                        chart.draw_series(pts.map(|p| Circle::new(p, 3, colour.filled())))
                    }
                }
                .map_err(|e| e.to_string())?;
                if self.legend && !s.label.is_empty() {
                    anno.label(s.label.clone()).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2))
                    });
                }
            }
            for (i, s) in self.points.iter().enumerate() {
                let colour = style::series_colour(s.colour.unwrap_or(i));
                let n = s.x.len().min(s.y.len());
                let err = |e: &Option<Vec<f64>>, j: usize| {
                    e.as_ref()
                        .and_then(|v| v.get(j))
                        .copied()
                        .filter(|v| v.is_finite() && *v > 0.0)
                };
                let mut bars: Vec<PathElement<(f64, f64)>> = Vec::new();
                for j in (0..n).filter(|&j| s.x[j].is_finite() && s.y[j].is_finite()) {
                    let (x, y) = (s.x[j], s.y[j]);
                    if let Some(e) = err(&s.y_err, j) {
                        bars.push(PathElement::new(
                            vec![(x, y - e), (x, y + e)],
                            colour.stroke_width(1),
                        ));
                    }
                    if let Some(e) = err(&s.x_err, j) {
                        bars.push(PathElement::new(
                            vec![(x - e, y), (x + e, y)],
                            colour.stroke_width(1),
                        ));
                    }
                }
                chart.draw_series(bars).map_err(|e| e.to_string())?;
                let pts = (0..n)
                    .map(|j| (s.x[j], s.y[j]))
                    .filter(|(x, y)| x.is_finite() && y.is_finite());
                let anno = chart
                    .draw_series(pts.map(|p| Circle::new(p, 3, colour.filled())))
                    .map_err(|e| e.to_string())?;
                if self.legend && !s.label.is_empty() {
                    anno.label(s.label.clone())
                        .legend(move |(x, y)| Circle::new((x + 9, y), 3, colour.filled()));
                }
            }
            if self.legend {
                chart
                    .configure_series_labels()
                    .position(legend.position)
                    .background_style(WHITE.mix(0.85))
                    .border_style(BLACK.mix(0.3))
                    .label_font((style::FONT, style::TICK_SIZE))
                    .draw()
                    .map_err(|e| e.to_string())?;
            }
            Ok(())
        })
    }
}

/// Triangle of an arrow head (pixel coordinates) at `to`, pointing away from
/// `from`, `size` pixels long; `None` for a zero-length arrow.
pub fn arrow_head(from: (f64, f64), to: (f64, f64), size: f64) -> Option<Vec<(i32, i32)>> {
    let (dx, dy) = (to.0 - from.0, to.1 - from.1);
    let len = (dx * dx + dy * dy).sqrt();
    if len.is_nan() || len <= 1e-9 {
        return None;
    }
    let (ux, uy) = (dx / len, dy / len);
    let (bx, by) = (to.0 - size * ux, to.1 - size * uy);
    let (px, py) = (-uy * size * 0.45, ux * size * 0.45);
    let r = |x: f64, y: f64| (x.round() as i32, y.round() as i32);
    Some(vec![
        r(to.0, to.1),
        r(bx + px, by + py),
        r(bx - px, by - py),
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arrow_head_points_at_the_tip() {
        let h = arrow_head((0.0, 0.0), (10.0, 0.0), 4.0).unwrap();
        assert_eq!(h[0], (10, 0));
        // base corners 4 px behind the tip, symmetric about the shaft
        assert_eq!(h[1].0, 6);
        assert_eq!(h[2].0, 6);
        assert_eq!(h[1].1, -h[2].1);
        assert!(arrow_head((1.0, 1.0), (1.0, 1.0), 4.0).is_none());
    }

    #[test]
    fn extent_includes_error_bars_and_arrows() {
        let c = ErrorBarChart {
            points: vec![ErrorSeries {
                label: "a".into(),
                x: vec![1.0, 2.0],
                y: vec![1.0, 2.0],
                y_err: Some(vec![0.5, 1.0]),
                ..Default::default()
            }],
            arrows: vec![Arrow {
                from: (2.0, 2.0),
                to: (5.0, 0.0),
            }],
            ..Default::default()
        };
        let ((x0, x1), (y0, y1)) = c.ranges();
        assert!(x0 < 1.0 && x1 > 5.0);
        assert!(y0 < 0.0 && y1 > 3.0);
    }

    #[test]
    fn renders_labels_and_skips_non_finite() {
        let c = ErrorBarChart {
            x_label: "Weis-Fogh number N".into(),
            y_label: "t95".into(),
            points: vec![ErrorSeries {
                label: "start-up".into(),
                x: vec![1.0, f64::NAN, 3.0],
                y: vec![0.5, 1.0, 1.5],
                x_err: Some(vec![0.1, 0.1, f64::NAN]),
                y_err: None,
                colour: None,
            }],
            arrows: vec![Arrow {
                from: (1.0, 0.5),
                to: (0.8, 0.4),
            }],
            arrow_label: Some("start → step".into()),
            legend: true,
            ..Default::default()
        };
        let svg = c.to_svg().unwrap();
        assert!(svg.starts_with("<svg"));
        assert!(svg.contains("Weis-Fogh number N"));
        assert!(svg.contains("start-up"));
        assert!(svg.contains("start → step"));
    }
}
