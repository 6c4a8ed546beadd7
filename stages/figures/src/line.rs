//! Line and scatter charts: several series over shared axes.

use plotters::prelude::*;

use crate::style;

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SeriesStyle {
    Line,
    Dashed,
    Points,
}

/// One named series of (x, y) points.
#[derive(Clone, Debug)]
pub struct Series {
    pub label: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub style: SeriesStyle,
    /// Palette index; `None` takes the series' position.
    pub colour: Option<usize>,
}

impl Series {
    /// A series drawn as `style` in palette colour `colour`.
    pub fn styled(
        label: impl Into<String>,
        x: Vec<f64>,
        y: Vec<f64>,
        style: SeriesStyle,
        colour: usize,
    ) -> Self {
        Self {
            label: label.into(),
            x,
            y,
            style,
            colour: Some(colour),
        }
    }

    pub fn line(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self {
            label: label.into(),
            x,
            y,
            style: SeriesStyle::Line,
            colour: None,
        }
    }
}

/// A second y axis at the right, for series in another unit than the left
/// axis's: two units never share one axis.
#[derive(Clone, Debug, Default)]
pub struct RightAxis {
    pub label: String,
    pub series: Vec<Series>,
    /// The least range the axis shows; `None` fits the data.
    pub range: Option<(f64, f64)>,
}

/// A chart with labelled axes (units in the labels) and an optional legend.
#[derive(Clone, Debug, Default)]
pub struct LineChart {
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    /// The least ranges the axes show, widened to every finite point (a
    /// chart never clips its data); `None` fits the data.
    pub x_range: Option<(f64, f64)>,
    pub y_range: Option<(f64, f64)>,
    pub right: Option<RightAxis>,
    pub legend_title: Option<String>,
    pub legend: bool,
}

/// Beyond a marker at the data's extreme, this share of the axis is shown.
const MARKER_PAD: f64 = 0.04;

/// The finite points of a series, the ones drawn.
fn drawn(s: &Series) -> impl Iterator<Item = (f64, f64)> + '_ {
    s.x.iter()
        .copied()
        .zip(s.y.iter().copied())
        .filter(|(x, y)| x.is_finite() && y.is_finite())
}

impl LineChart {
    fn right_series(&self) -> &[Series] {
        self.right.as_ref().map_or(&[], |r| r.series.as_slice())
    }

    /// The x, left y and right y ranges drawn: each holds every finite
    /// point of its series.
    pub fn ranges(&self) -> ((f64, f64), (f64, f64), Option<(f64, f64)>) {
        let all = || self.series.iter().chain(self.right_series());
        let pad = if all().any(|s| s.style == SeriesStyle::Points) {
            MARKER_PAD
        } else {
            0.0
        };
        let ys = |series: &[Series]| {
            series
                .iter()
                .flat_map(drawn)
                .map(|p| p.1)
                .collect::<Vec<f64>>()
        };
        let x = style::axis_range(self.x_range, all().flat_map(drawn).map(|p| p.0), pad);
        let y = style::axis_range(self.y_range, ys(&self.series).into_iter(), pad);
        let right = self
            .right
            .as_ref()
            .map(|r| style::axis_range(r.range, ys(&r.series).into_iter(), pad));
        (x, y, right)
    }

    /// Renders the chart as an SVG document.
    pub fn to_svg(&self) -> Result<String, String> {
        let ((x0, x1), (y0, y1), right) = self.ranges();
        // the right axis's values in the left axis's coordinates
        let (r0, r1) = right.unwrap_or((y0, y1));
        let to_left = |v: f64| y0 + (v - r0) / (r1 - r0) * (y1 - y0);
        let n = self.series.len();
        let series: Vec<(&Series, usize, Vec<(f64, f64)>)> = self
            .series
            .iter()
            .enumerate()
            .map(|(i, s)| (s, s.colour.unwrap_or(i), drawn(s).collect()))
            .chain(self.right_series().iter().enumerate().map(|(j, s)| {
                let pts = drawn(s).map(|(x, y)| (x, to_left(y))).collect();
                (s, s.colour.unwrap_or(n + j), pts)
            }))
            .collect();
        let points: Vec<(f64, f64)> = series.iter().flat_map(|s| s.2.iter().copied()).collect();
        let labels: Vec<&str> = series
            .iter()
            .map(|s| s.0.label.as_str())
            .filter(|l| !l.is_empty())
            .collect();
        // the right axis rises with the left: its range is a least one too
        let fitted = self.y_range.is_none();
        // a right axis narrows the plot the legend must fit in
        let (w, h) = style::canvas();
        let plot = (
            w - if right.is_some() {
                style::Y_LABEL_AREA
            } else {
                0
            },
            h,
        );
        let legend = style::with_canvas(plot, || {
            style::place_legend(&points, (x0, x1), (y0, y1), &labels, fitted)
        });
        // raising the left axis's top for the legend raises the right one alike
        let top = if self.legend { legend.y_top } else { y1 };
        let right = self.right.as_ref().map(|r| {
            (
                r.label.as_str(),
                (r0, r0 + (top - y0) / (y1 - y0) * (r1 - r0)),
            )
        });
        style::draw_svg(style::canvas(), |root| {
            let mut chart = style::xy_axes(
                root,
                (x0, x1),
                (y0, top),
                &self.x_label,
                &self.y_label,
                right,
            )?;
            for (s, colour, pts) in series {
                let colour = style::series_colour(colour);
                let pts = pts.into_iter();
                let anno = match s.style {
                    SeriesStyle::Line => {
                        chart.draw_series(LineSeries::new(pts, colour.stroke_width(2)))
                    }
                    SeriesStyle::Dashed => chart.draw_series(DashedLineSeries::new(
                        pts,
                        6,
                        4,
                        colour.stroke_width(2).into(),
                    )),
                    SeriesStyle::Points => {
                        chart.draw_series(pts.map(|p| Circle::new(p, 3, colour.filled())))
                    }
                }
                .map_err(|e| e.to_string())?;
                // an unlabelled series (a marker's segment) has no legend entry
                if self.legend && !s.label.is_empty() {
                    let anno = anno.label(s.label.clone());
                    if s.style == SeriesStyle::Points {
                        anno.legend(move |(x, y)| Circle::new((x + 9, y), 3, colour.filled()));
                    } else {
                        anno.legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2))
                        });
                    }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renders_series_labels_and_axis_text() {
        let chart = LineChart {
            x_label: "Weis-Fogh number N".into(),
            y_label: "efficiency".into(),
            series: vec![Series::line(
                "γ = 0.1",
                vec![0.0, 1.0, 2.0],
                vec![1.0, 0.9, 0.8],
            )],
            legend: true,
            ..Default::default()
        };
        let svg = chart.to_svg().unwrap();
        assert!(svg.starts_with("<svg"));
        assert!(svg.contains("Weis-Fogh number N"));
        assert!(svg.contains("γ = 0.1"));
        assert!(svg.contains(style::FONT));
    }

    #[test]
    fn the_axes_hold_every_point_whatever_range_was_asked() {
        let chart = LineChart {
            series: vec![
                Series::line("a", vec![0.0, 1.0, 2.0], vec![-1.4, 0.5, f64::NAN]),
                Series::styled(
                    "b",
                    vec![3.0, f64::NAN],
                    vec![0.2, 9.0],
                    SeriesStyle::Points,
                    1,
                ),
            ],
            y_range: Some((-1.0, 1.05)),
            right: Some(RightAxis {
                label: "frequency (Hz)".into(),
                series: vec![Series::line("f", vec![0.0, 4.0], vec![20.0, 30.0])],
                range: Some((0.0, 25.0)),
            }),
            ..Default::default()
        };
        let ((x0, x1), (y0, y1), right) = chart.ranges();
        let (r0, r1) = right.unwrap();
        let inside = |v: f64, (a, b): (f64, f64)| a <= v && v <= b;
        for s in &chart.series {
            for (x, y) in drawn(s) {
                assert!(
                    inside(x, (x0, x1)) && inside(y, (y0, y1)),
                    "({x}, {y}) clipped"
                );
            }
        }
        assert!(inside(30.0, (r0, r1)) && inside(4.0, (x0, x1)));
        // the asked range is kept where the data lie inside it, and a
        // marker at the widened end is not cut in half
        assert_eq!((y1, r0), (1.05, 0.0));
        assert!(y0 < -1.4 && x1 > 4.0);
        // a point not drawn (NaN) widens nothing
        assert!(y1 < 9.0);
        // without an asked range, lines end on their data
        let fit = LineChart {
            series: vec![Series::line("a", vec![1.0, 2.0], vec![3.0, 5.0])],
            ..Default::default()
        };
        assert_eq!(fit.ranges(), ((1.0, 2.0), (3.0, 5.0), None));
        assert_eq!(
            style::axis_range(None, [2.0, 2.0].into_iter(), 0.0),
            (1.5, 2.5)
        );
        assert_eq!(
            style::axis_range(None, [f64::NAN].into_iter(), 0.0),
            (0.0, 1.0)
        );
        assert_eq!(
            style::axis_range(Some((0.0, 1.0)), std::iter::empty(), 0.1),
            (0.0, 1.0)
        );
    }

    #[test]
    fn an_unlabelled_series_has_no_legend_entry() {
        let chart = |second: &str| LineChart {
            x_label: "x".into(),
            y_label: "y".into(),
            series: vec![
                Series::line("fit", vec![0.0, 1.0], vec![0.0, 1.0]),
                Series::line(second, vec![0.0, 1.0], vec![1.0, 0.0]),
            ],
            legend: true,
            ..Default::default()
        };
        let texts = |c: LineChart| style::svg_texts(&c.to_svg().unwrap());
        // a blank label would print an empty legend row
        assert!(texts(chart("")).iter().all(|t| !t.is_empty()));
        assert!(texts(chart("data")).iter().any(|t| t == "data"));
    }

    #[test]
    fn a_second_unit_gets_its_own_axis() {
        let chart = LineChart {
            x_label: "time (s)".into(),
            y_label: "amplitude (deg)".into(),
            series: vec![Series::styled(
                "amplitude",
                vec![0.0, 1.0],
                vec![90.0, 100.0],
                SeriesStyle::Points,
                0,
            )],
            right: Some(RightAxis {
                label: "frequency (Hz)".into(),
                series: vec![Series::line("frequency", vec![0.0, 1.0], vec![3.0, 3.4])],
                range: None,
            }),
            legend: true,
            ..Default::default()
        };
        let svg = chart.to_svg().unwrap();
        let texts = style::svg_texts(&svg);
        assert!(
            texts.iter().any(|t| t == "frequency (Hz)"),
            "no right axis label"
        );
        // the right axis's ticks are its own values, not the left's
        assert!(texts.iter().any(|t| t.starts_with("3.")), "{texts:?}");
        assert!(texts.iter().any(|t| t.starts_with("9")), "{texts:?}");
    }
}
