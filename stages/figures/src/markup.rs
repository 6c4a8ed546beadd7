//! Sub- and superscripts in a figure's text. A label writes `_{…}` for a
//! subscript and `^{…}` for a superscript (`t_{0}/T_{n}`, `N^{−0.37}`,
//! `G_{K}`); every chart passes its SVG through [`typeset`], which turns
//! them into `<tspan baseline-shift>`s, so axis labels, legends and panel
//! titles print math as math. The braces are required: an underscore
//! without one (a trial id such as `robobee_dsa`) stays as written.

/// Where a piece of a label sits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shift {
    Base,
    Sub,
    Super,
}

/// A label cut into its pieces on, below and above the baseline; an
/// unclosed `{` is text.
pub fn pieces(label: &str) -> Vec<(Shift, &str)> {
    let mut out = Vec::new();
    let mut rest = label;
    loop {
        let next = ["_{", "^{"]
            .iter()
            .filter_map(|m| rest.find(m).map(|i| (i, *m)))
            .min();
        let Some((i, mark)) = next else { break };
        let Some(len) = rest[i + 2..].find('}') else {
            break;
        };
        if i > 0 {
            out.push((Shift::Base, &rest[..i]));
        }
        let shift = if mark == "_{" {
            Shift::Sub
        } else {
            Shift::Super
        };
        out.push((shift, &rest[i + 2..i + 2 + len]));
        rest = &rest[i + 3 + len..];
    }
    if !rest.is_empty() {
        out.push((Shift::Base, rest));
    }
    out
}

/// The label as it reads without its markup (`t_{0}` reads `t0`): what a
/// layout counts when it estimates the label's width.
pub fn plain(label: &str) -> String {
    pieces(label).into_iter().map(|(_, s)| s).collect()
}

/// SVG character data for `label` (already XML-escaped): scripts in
/// `<tspan>`s at font size `script`.
fn tspans(label: &str, script: f64) -> String {
    pieces(label)
        .into_iter()
        .map(|(shift, s)| match shift {
            Shift::Base => s.to_string(),
            Shift::Sub => {
                format!("<tspan baseline-shift=\"sub\" font-size=\"{script}\">{s}</tspan>")
            }
            Shift::Super => {
                format!("<tspan baseline-shift=\"super\" font-size=\"{script}\">{s}</tspan>")
            }
        })
        .collect()
}

/// Every `font-size` in `svg`, in user units.
pub fn font_sizes(svg: &str) -> impl Iterator<Item = f64> + '_ {
    svg.match_indices("font-size=\"").filter_map(|(i, key)| {
        let rest = &svg[i + key.len()..];
        rest[..rest.find('"')?]
            .trim_end_matches("px")
            .parse::<f64>()
            .ok()
    })
}

/// `svg` with the markup of every `<text>` element typeset. A script is
/// four fifths of its text's size, but never smaller than the smallest
/// text the figure already has (its tick labels), so a figure that prints
/// its text readably prints its scripts readably too. Text already
/// typeset has no markup left: typesetting twice changes nothing.
pub fn typeset(svg: &str) -> String {
    if !svg.contains("_{") && !svg.contains("^{") {
        return svg.to_string();
    }
    let smallest = font_sizes(svg).reduce(f64::min).unwrap_or(0.0);
    let mut out = String::with_capacity(svg.len() + 256);
    let mut rest = svg;
    while let Some(i) = rest.find("<text") {
        let Some(len) = rest[i..].find("</text>") else {
            break;
        };
        out.push_str(&rest[..i]);
        let element = &rest[i..i + len];
        let size = font_sizes(&element[..element.find('>').unwrap_or(0)])
            .next()
            .unwrap_or(smallest);
        let script = ((size * 0.8).max(smallest) * 100.0).round() / 100.0;
        // character data lies between a tag's '>' and the next '<'
        let mut parts = element.split('>');
        out.push_str(parts.next().unwrap_or(""));
        for part in parts {
            out.push('>');
            let (data, tag) = part.split_at(part.find('<').unwrap_or(part.len()));
            out.push_str(&tspans(data, script));
            out.push_str(tag);
        }
        rest = &rest[i + len..];
    }
    out.push_str(rest);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn braces_mark_the_scripts_and_nothing_else() {
        assert_eq!(
            pieces("t_{0}/T_{n}"),
            [
                (Shift::Base, "t"),
                (Shift::Sub, "0"),
                (Shift::Base, "/T"),
                (Shift::Sub, "n")
            ]
        );
        assert_eq!(
            pieces("N^{−0.37} + C"),
            [
                (Shift::Base, "N"),
                (Shift::Super, "−0.37"),
                (Shift::Base, " + C")
            ]
        );
        // an identifier's underscore and an unclosed brace are text
        assert_eq!(pieces("robobee_dsa_3"), [(Shift::Base, "robobee_dsa_3")]);
        assert_eq!(pieces("x_{1"), [(Shift::Base, "x_{1")]);
        assert_eq!(plain("G_{K} at f_{r}"), "GK at fr");
        assert_eq!(plain(""), "");
    }

    #[test]
    fn scripts_become_shifted_spans_no_smaller_than_the_tick_labels() {
        let svg = "<svg><text x=\"1\" font-size=\"12\">t_{0}/T_{n} &amp; x</text>\
                   <text font-size=\"9\">tick</text></svg>";
        let out = typeset(svg);
        assert_eq!(
            out,
            "<svg><text x=\"1\" font-size=\"12\">t<tspan baseline-shift=\"sub\" font-size=\"9.6\">0</tspan>/T\
             <tspan baseline-shift=\"sub\" font-size=\"9.6\">n</tspan> &amp; x</text>\
             <text font-size=\"9\">tick</text></svg>"
        );
        assert_eq!(typeset(&out), out, "typesetting twice changes nothing");
        // a script of the smallest text stays at its size
        let small = typeset("<svg><text font-size=\"9\">N^{2}</text></svg>");
        assert!(
            small.contains("baseline-shift=\"super\" font-size=\"9\">2<"),
            "{small}"
        );
        // text outside <text> elements and markup-free SVGs are untouched
        let plain = "<svg><desc>a_{b}</desc></svg>";
        assert_eq!(typeset(plain), plain);
    }

    #[test]
    fn the_renderer_reads_the_spans_as_sub_and_superscripts() {
        use resvg::usvg::{self, BaselineShift, Node};
        let chart = crate::LineChart {
            x_label: "t_{0}/T_{n}".into(),
            y_label: "N^{−0.37}".into(),
            series: vec![crate::Series::line("G_{K}", vec![0.0, 1.0], vec![0.0, 1.0])],
            legend: true,
            ..Default::default()
        };
        let svg = chart.to_svg().unwrap();
        assert!(!svg.contains("_{") && !svg.contains("^{"), "markup left");
        let opts = usvg::Options {
            fontdb: crate::compare::fonts(),
            ..Default::default()
        };
        let tree = usvg::Tree::from_str(&svg, &opts).unwrap();
        fn texts(g: &usvg::Group, out: &mut Vec<(String, Vec<BaselineShift>)>) {
            for n in g.children() {
                match n {
                    Node::Group(g) => texts(g, out),
                    Node::Text(t) => {
                        for c in t.chunks() {
                            for s in c.spans() {
                                let piece = c.text()[s.start()..s.end()].to_string();
                                out.push((piece, s.baseline_shift().to_vec()));
                            }
                        }
                    }
                    _ => {}
                }
            }
        }
        let mut spans = Vec::new();
        texts(tree.root(), &mut spans);
        let shifted = |text: &str, want: &BaselineShift| {
            spans
                .iter()
                .any(|(t, b)| t == text && b.iter().any(|s| s == want))
        };
        assert!(shifted("0", &BaselineShift::Subscript), "{spans:?}");
        assert!(shifted("n", &BaselineShift::Subscript), "{spans:?}");
        assert!(shifted("K", &BaselineShift::Subscript), "{spans:?}");
        assert!(shifted("−0.37", &BaselineShift::Superscript), "{spans:?}");
        // and the base letters stay on the baseline
        assert!(
            spans
                .iter()
                .any(|(t, b)| t == "t" && b.iter().all(|s| *s == BaselineShift::Baseline))
        );
    }
}
