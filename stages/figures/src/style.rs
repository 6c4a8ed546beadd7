//! The look shared by every figure: font, sizes, colours.

use plotters::style::RGBColor;

/// A family bundled with the report's fonts, so text in figures matches the page.
pub const FONT: &str = "Libertinus Serif";
pub const LABEL_SIZE: u32 = 15;
pub const TICK_SIZE: u32 = 12;
pub const TITLE_SIZE: u32 = 16;

/// Default figure size in SVG user units (about a text column wide).
pub const WIDTH: u32 = 560;
pub const HEIGHT: u32 = 380;

/// The report prints a figure at most this wide and tall, in points
/// (`reports/lib/figures.typ`: 0.92 of the A4 text width, at most 15.5 cm
/// tall), so a figure's size in user units sets its text size on paper.
pub const PRINT_WIDTH_PT: f64 = 433.0;
pub const PRINT_HEIGHT_PT: f64 = 439.0;
/// The smallest text a reader can read at print size.
pub const MIN_TEXT_PT: f64 = 7.0;
/// The widest and tallest a figure may be, in user units, for its tick
/// labels to print at [`MIN_TEXT_PT`] or more (plotters writes a font of
/// size s as `font-size` s / 1.24: [`TICK_SIZE`] is 9.68 units).
pub const READABLE_WIDTH: u32 = 598;
pub const READABLE_HEIGHT: u32 = 606;

thread_local! {
    static CANVAS: std::cell::Cell<(u32, u32)> = const { std::cell::Cell::new((WIDTH, HEIGHT)) };
}

/// The size a chart renders at: [`WIDTH`] × [`HEIGHT`], or a panel's size
/// while [`with_canvas`] runs (small multiples draw smaller panels with the
/// same text, so the text stays readable when the figure is printed).
pub fn canvas() -> (u32, u32) {
    CANVAS.with(|c| c.get())
}

/// Runs `draw` with charts rendering at `size`.
pub fn with_canvas<R>(size: (u32, u32), draw: impl FnOnce() -> R) -> R {
    let before = CANVAS.with(|c| c.replace(size));
    let out = draw();
    CANVAS.with(|c| c.set(before));
    out
}

/// How large `svg`'s smallest text prints, in points, when the report fits
/// the figure to the page; `None` when it has no sized text.
pub fn smallest_printed_text(svg: &str) -> Option<f64> {
    let (w, h) = crate::panels::size(svg).ok()?;
    let scale = (PRINT_WIDTH_PT / w).min(PRINT_HEIGHT_PT / h);
    crate::markup::font_sizes(svg)
        .reduce(f64::min)
        .map(|px| px * scale)
}

/// Okabe–Ito palette: distinguishable under the common colour-vision deficiencies.
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(240, 228, 66),
    RGBColor(0, 0, 0),
];

/// The name of palette colour `i` (as [`series_colour`] cycles), for a
/// caption that says which trace is which.
pub fn colour_name(i: usize) -> &'static str {
    [
        "blue",
        "vermillion",
        "bluish green",
        "reddish purple",
        "orange",
        "sky blue",
        "yellow",
        "black",
    ][i % PALETTE.len()]
}

/// Colour of the i-th series (cycles through the palette).
pub fn series_colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// A sequential colour for a value in [0, 1] (viridis, sampled at its anchors
/// and interpolated linearly; perceptually uniform to the eye at this density).
pub fn sequential(t: f64) -> RGBColor {
    const VIRIDIS: [(u8, u8, u8); 9] = [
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
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (VIRIDIS.len() - 1) as f64;
    let i = (x.floor() as usize).min(VIRIDIS.len() - 2);
    let f = x - i as f64;
    let mix = |a: u8, b: u8| (a as f64 + f * (b as f64 - a as f64)).round() as u8;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// The text content of every `<text>` element of an SVG, its spans joined
/// (for tests).
#[cfg(test)]
pub(crate) fn svg_texts(svg: &str) -> Vec<String> {
    svg.split("<text")
        .skip(1)
        .filter_map(|s| Some(&s[s.find('>')? + 1..s.find("</text>")?]))
        .map(|inner| {
            let mut text = String::new();
            let mut in_tag = false;
            for c in inner.chars() {
                match c {
                    '<' => in_tag = true,
                    '>' => in_tag = false,
                    c if !in_tag => text.push(c),
                    _ => {}
                }
            }
            text.trim().to_string()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tick_at_zero_never_reads_negative() {
        assert_eq!(tick(&-1e-17), "0.0");
        assert_eq!(tick(&-0.0), "0.0");
        assert_eq!(tick(&-0.25), "-0.25");
        assert_eq!(tick(&2.0), "2.0");
    }

    #[test]
    fn sequential_hits_its_ends_and_clamps() {
        assert_eq!(sequential(0.0), RGBColor(68, 1, 84));
        assert_eq!(sequential(1.0), RGBColor(253, 231, 37));
        assert_eq!(sequential(7.0), sequential(1.0));
        assert_eq!(sequential(f64::NAN), sequential(0.0));
    }
}

/// A tick label as plotters prints it, except that a tick within rounding of
/// zero reads `0.0`, never `-0.0`.
pub fn tick(v: &f64) -> String {
    use plotters::coord::ranged1d::ValueFormatter;
    let s = <plotters::coord::types::RangedCoordf64 as ValueFormatter<f64>>::format(v);
    match s.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
        _ => s,
    }
}

/// An SVG document of `size` drawn on white by `draw`, with the markup of
/// its text typeset ([`crate::markup`]): every chart is drawn through here.
pub fn draw_svg(
    size: (u32, u32),
    draw: impl FnOnce(
        &plotters::prelude::DrawingArea<plotters::prelude::SVGBackend<'_>, plotters::coord::Shift>,
    ) -> Result<(), String>,
) -> Result<String, String> {
    use plotters::prelude::*;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        draw(&root)?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(crate::markup::typeset(&svg))
}

/// Width of a y axis's ticks and label beside the plot.
pub const Y_LABEL_AREA: u32 = 56;

/// Cartesian axes over two `f64` ranges.
pub type XY = plotters::prelude::Cartesian2d<
    plotters::coord::types::RangedCoordf64,
    plotters::coord::types::RangedCoordf64,
>;

/// The axes of an x–y chart: a left y axis, and a right one when a chart
/// draws a second unit.
pub type Axes<'a, DB> = plotters::chart::DualCoordChartContext<'a, DB, XY, XY>;

/// Axes of an x–y chart on `area`: the shared margins, unmeshed, labelled in
/// the figure font; `right` adds a second y axis (label, range) at the right.
/// Series are drawn in the left axis's coordinates.
pub fn xy_axes<'a, DB: plotters::prelude::DrawingBackend>(
    area: &'a plotters::prelude::DrawingArea<DB, plotters::coord::Shift>,
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
    x_label: &str,
    y_label: &str,
    right: Option<(&str, (f64, f64))>,
) -> Result<Axes<'a, DB>, String> {
    let chart = plotters::prelude::ChartBuilder::on(area)
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(Y_LABEL_AREA)
        .right_y_label_area_size(if right.is_some() { Y_LABEL_AREA } else { 0 })
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| e.to_string())?;
    // the right label area passes to the second axis here, so the left
    // axis's mesh (drawn after) labels the left side only
    let (label, (r0, r1)) = right.unwrap_or(("", (y0, y1)));
    let mut chart = chart.set_secondary_coord(x0..x1, r0..r1);
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .axis_desc_style((FONT, LABEL_SIZE))
        .label_style((FONT, TICK_SIZE))
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .draw()
        .map_err(|e| e.to_string())?;
    if right.is_some() {
        chart
            .configure_secondary_axes()
            .y_desc(label)
            .axis_desc_style((FONT, LABEL_SIZE))
            .label_style((FONT, TICK_SIZE))
            .y_label_formatter(&tick)
            .draw()
            .map_err(|e| e.to_string())?;
    }
    Ok(chart)
}

/// The range an axis shows: `least` (or the data's own extent) widened to
/// every finite value, so no point is ever clipped; where the data set an
/// end, `pad` of the span is added beyond it (a marker at the extreme
/// shows whole). A flat series gets half a unit each side.
pub fn axis_range(
    least: Option<(f64, f64)>,
    values: impl Iterator<Item = f64>,
    pad: f64,
) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    let (a, b) = match (least, lo.is_finite()) {
        (Some(r), false) => return r,
        (None, false) => return (0.0, 1.0),
        (None, true) if hi - lo < 1e-12 => return (lo - 0.5, hi + 0.5),
        (None, true) => (f64::INFINITY, f64::NEG_INFINITY),
        (Some(r), true) => r,
    };
    let span = hi.max(b) - lo.min(a);
    let lower = if lo < a { lo - pad * span } else { a };
    let upper = if hi > b { hi + pad * span } else { b };
    (lower, upper)
}

/// The legend box's size as fractions of the plot (width, height),
/// estimated from the entries' count and longest label.
fn legend_box(labels: &[&str]) -> (f64, f64) {
    let longest = labels
        .iter()
        .map(|l| crate::markup::plain(l).chars().count())
        .max()
        .unwrap_or(0) as f64;
    // label text at TICK_SIZE is about 0.55 em per character, plus the
    // swatch and margins; each entry about 1.6 em high
    let em = TICK_SIZE as f64;
    // the plot inside the margins and the axes' label areas (`xy_axes`)
    let (width, height) = canvas();
    let plot_w = (width as f64 - 24.0 - Y_LABEL_AREA as f64).max(1.0);
    let plot_h = (height as f64 - 24.0 - 44.0).max(1.0);
    let w = ((longest * 0.55 * em + 40.0) / plot_w).min(1.0);
    let h = ((labels.len() as f64 * 1.6 * em + 10.0) / plot_h).min(1.0);
    (w, h)
}

/// The plot corner whose legend box would cover the fewest data points, so
/// a legend sits beside the data rather than over it, with how many it
/// covers there.
pub fn legend_corner(
    points: &[(f64, f64)],
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
    labels: &[&str],
) -> (plotters::prelude::SeriesLabelPosition, usize) {
    use plotters::prelude::SeriesLabelPosition as P;
    let (w, h) = legend_box(labels);
    let (sx, sy) = (x1 - x0, y1 - y0);
    let covered = |right: bool, upper: bool| {
        points
            .iter()
            .filter(|(x, y)| {
                let u = (x - x0) / sx;
                let v = (y - y0) / sy;
                let in_x = if right { u >= 1.0 - w } else { u <= w };
                let in_y = if upper { v >= 1.0 - h } else { v <= h };
                in_x && in_y
            })
            .count()
    };
    // in order of preference when several are free
    [
        (P::UpperRight, true, true),
        (P::UpperLeft, false, true),
        (P::LowerRight, true, false),
        (P::LowerLeft, false, false),
    ]
    .into_iter()
    .map(|(p, right, upper)| (p, covered(right, upper)))
    .min_by_key(|&(_, n)| n)
    .unwrap_or((P::UpperRight, 0))
}

/// Where a legend goes, and the top of the y-axis that makes room for it.
pub struct LegendPlace {
    pub position: plotters::prelude::SeriesLabelPosition,
    pub y_top: f64,
}

/// A legend that covers no data: in a free corner, or, when every corner
/// holds data and the y-axis fits the data (`y_fitted`), above the data on
/// an axis raised by the legend's height. A fixed axis (a probability from
/// 0 to 1) keeps its range and the least-covered corner.
pub fn place_legend(
    points: &[(f64, f64)],
    x: (f64, f64),
    (y0, y1): (f64, f64),
    labels: &[&str],
    y_fitted: bool,
) -> LegendPlace {
    use plotters::prelude::SeriesLabelPosition as P;
    let (position, covered) = legend_corner(points, x, (y0, y1), labels);
    if covered == 0 || !y_fitted {
        return LegendPlace {
            position,
            y_top: y1,
        };
    }
    let (_, h) = legend_box(labels);
    let top = points
        .iter()
        .map(|p| p.1)
        .filter(|y| y.is_finite())
        .fold(y0, f64::max);
    // the data end at 1 - h of the raised axis, a little below the box
    let y_top = y0 + (top - y0) / (1.0 - h.min(0.6)) * 1.02;
    LegendPlace {
        position: P::UpperRight,
        y_top,
    }
}

#[cfg(test)]
mod legend_tests {
    use super::*;
    use plotters::prelude::SeriesLabelPosition as P;

    fn corner(points: &[(f64, f64)]) -> &'static str {
        match legend_corner(points, (0.0, 1.0), (0.0, 1.0), &["cycle a", "cycle b"]).0 {
            P::UpperRight => "upper right",
            P::UpperLeft => "upper left",
            P::LowerRight => "lower right",
            P::LowerLeft => "lower left",
            _ => "other",
        }
    }

    #[test]
    fn the_legend_goes_where_the_data_are_not() {
        assert_eq!(corner(&[]), "upper right");
        // a rising line fills the upper right and lower left
        let rising: Vec<(f64, f64)> = (0..=100)
            .map(|i| (i as f64 / 100.0, i as f64 / 100.0))
            .collect();
        assert_eq!(corner(&rising), "upper left");
        // data everywhere but the lower right
        let mut most: Vec<(f64, f64)> = Vec::new();
        for i in 0..=20 {
            for j in 0..=20 {
                let (x, y) = (i as f64 / 20.0, j as f64 / 20.0);
                if !(x > 0.5 && y < 0.5) {
                    most.push((x, y));
                }
            }
        }
        assert_eq!(corner(&most), "lower right");
    }

    #[test]
    fn a_legend_with_no_free_corner_gets_room_above_the_data() {
        let full: Vec<(f64, f64)> = (0..=20)
            .flat_map(|i| (0..=20).map(move |j| (i as f64 / 20.0, j as f64 / 20.0)))
            .collect();
        let labels = ["cycle a", "cycle b"];
        assert!(legend_corner(&full, (0.0, 1.0), (0.0, 1.0), &labels).1 > 0);
        let place = place_legend(&full, (0.0, 1.0), (0.0, 1.0), &labels, true);
        assert!(place.y_top > 1.0);
        // on the raised axis the upper right corner is free
        let (corner, covered) = legend_corner(&full, (0.0, 1.0), (0.0, place.y_top), &labels);
        assert_eq!((covered, matches!(corner, P::UpperRight)), (0, true));
        // a fixed axis keeps its range
        let fixed = place_legend(&full, (0.0, 1.0), (0.0, 1.0), &labels, false);
        assert_eq!(fixed.y_top, 1.0);
        // with a free corner the axis is not raised
        let rising: Vec<(f64, f64)> = (0..=100)
            .map(|i| (i as f64 / 100.0, i as f64 / 100.0))
            .collect();
        assert_eq!(
            place_legend(&rising, (0.0, 1.0), (0.0, 1.0), &labels, true).y_top,
            1.0
        );
    }
}

#[cfg(test)]
mod print_tests {
    use super::*;

    #[test]
    fn the_readable_size_is_the_one_that_prints_tick_labels_at_the_minimum() {
        let pt = |w: u32, h: u32| {
            let size = TICK_SIZE as f64 / 1.24;
            let svg = format!(
                "<svg width=\"{w}\" height=\"{h}\"><text font-size=\"{size}\">1</text></svg>"
            );
            smallest_printed_text(&svg).unwrap()
        };
        assert!(pt(READABLE_WIDTH, 100) >= MIN_TEXT_PT);
        assert!(pt(READABLE_WIDTH + 2, 100) < MIN_TEXT_PT);
        assert!(pt(100, READABLE_HEIGHT) >= MIN_TEXT_PT);
        assert!(pt(100, READABLE_HEIGHT + 2) < MIN_TEXT_PT);
        // a chart of the default size prints larger than the minimum
        assert!(pt(WIDTH, HEIGHT) > MIN_TEXT_PT);
        assert_eq!(
            smallest_printed_text("<svg width=\"10\" height=\"10\"></svg>"),
            None
        );
    }

    #[test]
    fn a_canvas_is_restored_after_drawing() {
        let inner = with_canvas((100, 50), || (canvas(), with_canvas((7, 8), canvas)));
        assert_eq!(inner, ((100, 50), (7, 8)));
        assert_eq!(canvas(), (WIDTH, HEIGHT));
    }
}
