//! Several finished charts (SVG documents of any chart type) on one grid,
//! each with a panel label, for multi-panel figures.

use crate::style;

/// Width and height of an SVG document from its root element.
pub fn size(svg: &str) -> Result<(f64, f64), String> {
    let start = svg.find("<svg").ok_or("not an SVG document")?;
    let tag = &svg[start..start + svg[start..].find('>').ok_or("unterminated <svg> tag")?];
    let attr = |name: &str| -> Result<f64, String> {
        let key = format!(" {name}=\"");
        let i = tag.find(&key).ok_or(format!("<svg> has no {name}"))? + key.len();
        let j = tag[i..].find('"').ok_or("unterminated attribute")?;
        tag[i..i + j]
            .trim_end_matches("px")
            .parse::<f64>()
            .map_err(|e| e.to_string())
    };
    Ok((attr("width")?, attr("height")?))
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Place `panels` (label, SVG) row-major, `cols` per row; each cell is as
/// large as the largest panel.
pub fn grid(panels: &[(String, String)], cols: usize) -> Result<String, String> {
    if panels.is_empty() || cols == 0 {
        return Err("a panel grid needs panels and columns".into());
    }
    let sizes: Vec<(f64, f64)> = panels
        .iter()
        .map(|(_, s)| size(s))
        .collect::<Result<_, _>>()?;
    let cw = sizes.iter().map(|s| s.0).fold(0.0, f64::max);
    let ch = sizes.iter().map(|s| s.1).fold(0.0, f64::max) + LABEL_ROW as f64;
    let rows = panels.len().div_ceil(cols);
    let (w, h) = (cw * cols.min(panels.len()) as f64, ch * rows as f64);
    let mut out = format!(
        "<svg width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" xmlns=\"http://www.w3.org/2000/svg\">\n<rect width=\"{w}\" height=\"{h}\" fill=\"white\"/>\n"
    );
    for (k, ((label, svg), (pw, ph))) in panels.iter().zip(&sizes).enumerate() {
        let (x, y) = ((k % cols) as f64 * cw, (k / cols) as f64 * ch);
        let body = &svg[svg.find("<svg").unwrap()..];
        let body = body.replacen(
            "<svg",
            &format!(
                "<svg x=\"{x}\" y=\"{}\" width=\"{pw}\" height=\"{ph}\"",
                y + LABEL_ROW as f64
            ),
            1,
        );
        // Drop the child's own width/height (now given by the placement above).
        let body = strip_second(&body, "width=\"");
        let body = strip_second(&body, "height=\"");
        out.push_str(&format!(
            "<text x=\"{}\" y=\"{}\" font-family=\"{}\" font-size=\"{}\" font-weight=\"bold\">{}</text>\n",
            x + 8.0,
            y + 16.0,
            style::FONT,
            style::TITLE_SIZE,
            escape(label)
        ));
        out.push_str(&body);
        out.push('\n');
    }
    out.push_str("</svg>\n");
    Ok(crate::markup::typeset(&out))
}

/// Anything that draws itself as an SVG document.
pub trait Chart {
    fn svg(&self) -> Result<String, String>;
}

macro_rules! chart {
    ($($t:ty),*) => {$(
        impl Chart for $t {
            fn svg(&self) -> Result<String, String> {
                self.to_svg()
            }
        }
    )*};
}
chart!(
    crate::LineChart,
    crate::ErrorBarChart,
    crate::Heatmap,
    crate::TreeChart
);

/// Height of a panel's label row above it.
const LABEL_ROW: u32 = 22;

/// Small multiples: `panels` (label, chart) drawn at a panel size chosen so
/// the whole figure prints its text at [`style::MIN_TEXT_PT`] or more, two
/// per row (three when there are more than six, so the figure still fits a
/// page), each at the same size.
pub fn small_multiples(panels: &[(&str, &dyn Chart)]) -> Result<String, String> {
    if panels.is_empty() {
        return Err("small multiples need panels".into());
    }
    let n = panels.len();
    let cols = match n {
        1 => 1,
        2..=6 => 2,
        _ => 3,
    };
    let rows = n.div_ceil(cols) as u32;
    let width = if n == 1 {
        style::WIDTH
    } else {
        style::READABLE_WIDTH / cols as u32
    };
    let height =
        (style::READABLE_HEIGHT / rows - LABEL_ROW).min(width * style::HEIGHT / style::WIDTH);
    let svgs = style::with_canvas((width, height), || {
        panels
            .iter()
            .map(|(label, chart)| Ok((label.to_string(), chart.svg()?)))
            .collect::<Result<Vec<_>, String>>()
    })?;
    grid(&svgs, cols)
}

/// [`small_multiples`] of charts of one type, each with its label.
pub fn small_multiples_of<C: Chart>(panels: &[(String, C)]) -> Result<String, String> {
    let refs: Vec<(&str, &dyn Chart)> = panels
        .iter()
        .map(|(label, chart)| (label.as_str(), chart as &dyn Chart))
        .collect();
    small_multiples(&refs)
}

/// Remove the second `key…"` attribute in the first tag of `s`.
fn strip_second(s: &str, key: &str) -> String {
    let end = s.find('>').unwrap_or(s.len());
    let tag = &s[..end];
    if let Some(first) = tag.find(key) {
        if let Some(rel) = tag[first + key.len()..].find(key) {
            let i = first + key.len() + rel;
            let j = i + key.len() + tag[i + key.len()..].find('"').map_or(0, |v| v + 1);
            return format!("{}{}", &s[..i], &s[j..]);
        }
    }
    s.to_string()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{LineChart, Series};

    #[test]
    fn grid_places_every_panel_once() {
        let c = LineChart {
            x_label: "x".into(),
            y_label: "y".into(),
            series: vec![Series::line("s", vec![0.0, 1.0], vec![0.0, 1.0])],
            ..Default::default()
        };
        let s = c.to_svg().unwrap();
        let g = grid(
            &[
                ("a".into(), s.clone()),
                ("b".into(), s.clone()),
                ("c".into(), s),
            ],
            2,
        )
        .unwrap();
        assert_eq!(g.matches("<svg").count(), 4);
        let (w, h) = size(&g).unwrap();
        assert_eq!(w, 2.0 * style::WIDTH as f64);
        assert_eq!(h, 2.0 * (style::HEIGHT as f64 + 22.0));
        assert!(grid(&[], 2).is_err());
        assert!(grid(&[("x".into(), "<p/>".into())], 1).is_err());
    }

    fn line() -> LineChart {
        LineChart {
            x_label: "frequency (Hz)".into(),
            y_label: "amplitude (deg)".into(),
            series: vec![Series::line("s", vec![0.0, 1.0, 2.0], vec![0.0, 1.0, 4.0])],
            legend: true,
            ..Default::default()
        }
    }

    #[test]
    fn small_multiples_print_their_text_readably_whatever_the_panel_count() {
        let chart = line();
        for n in 1..=9 {
            let panels: Vec<(&str, &dyn Chart)> =
                (0..n).map(|_| ("a", &chart as &dyn Chart)).collect();
            let svg = small_multiples(&panels).unwrap();
            assert_eq!(svg.matches("<svg").count(), n + 1, "{n} panels");
            let pt = style::smallest_printed_text(&svg).unwrap();
            assert!(
                pt >= style::MIN_TEXT_PT,
                "{n} panels print text at {pt:.1} pt"
            );
            let (w, h) = size(&svg).unwrap();
            assert!(w <= style::READABLE_WIDTH as f64 && h <= style::READABLE_HEIGHT as f64);
        }
        // the old side-by-side grid of full-size charts did not
        let s = chart.to_svg().unwrap();
        let wide = grid(
            &[
                ("a".into(), s.clone()),
                ("b".into(), s.clone()),
                ("c".into(), s),
            ],
            3,
        )
        .unwrap();
        assert!(style::smallest_printed_text(&wide).unwrap() < style::MIN_TEXT_PT);
        // and the canvas is back to the default after drawing
        assert_eq!(style::canvas(), (style::WIDTH, style::HEIGHT));
        assert!(small_multiples(&[]).is_err());
    }

    #[test]
    fn a_heatmap_grid_prints_its_text_readably() {
        let map = crate::Heatmap {
            x: vec![0.0, 1.0],
            y: vec![0.0, 1.0],
            z: vec![vec![0.0, 1.0], vec![1.0, 2.0]],
            x_label: "x".into(),
            y_label: "y".into(),
            z_label: "z".into(),
            ..Default::default()
        };
        for n in [1, 2, 3, 6, 9] {
            let panels: Vec<(String, crate::Heatmap)> =
                (0..n).map(|i| (format!("p{i}"), map.clone())).collect();
            let svg = crate::Heatmap::grid_svg(&panels, 3).unwrap();
            let pt = style::smallest_printed_text(&svg).unwrap();
            assert!(
                pt >= style::MIN_TEXT_PT,
                "{n} heatmaps print text at {pt:.1} pt"
            );
        }
    }
}
