//! Several finished charts (SVG documents of any chart type) on one grid,
//! each with a panel label, for multi-panel figures.

use crate::style;

/// Width and height of an SVG document from its root element.
fn size(svg: &str) -> Result<(f64, f64), String> {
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
    let ch = sizes.iter().map(|s| s.1).fold(0.0, f64::max) + 22.0;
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
                y + 22.0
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
    Ok(out)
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
}
