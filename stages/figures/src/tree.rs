//! Phylogenies: a rectangular tree with state pies at nodes and coloured tips.

use plotters::prelude::*;

use crate::style;

/// One node; `parent` is `None` for the root, `length` is the branch to the parent.
#[derive(Clone, Debug)]
pub struct TreeNode {
    pub parent: Option<usize>,
    pub length: f64,
    pub label: String,
    /// State probabilities drawn as a pie (tips: one-hot for a coded state, or
    /// uniform for unknown).
    pub probs: Option<Vec<f64>>,
}

#[derive(Clone, Debug, Default)]
pub struct TreeChart {
    pub nodes: Vec<TreeNode>,
    pub state_labels: Vec<String>,
    pub x_label: String,
    /// Draw internal node labels (e.g. ape node numbers).
    pub show_internal_labels: bool,
    /// Nodes to ring and annotate, e.g. the inferred origin of a trait.
    pub marked: Vec<(usize, String)>,
}

struct Layout {
    x: Vec<f64>,
    y: Vec<f64>,
    children: Vec<Vec<usize>>,
    tips: usize,
}

fn layout(nodes: &[TreeNode]) -> Result<Layout, String> {
    let n = nodes.len();
    let mut children = vec![Vec::new(); n];
    let mut root = None;
    for (i, node) in nodes.iter().enumerate() {
        match node.parent {
            Some(p) if p < n => children[p].push(i),
            Some(p) => return Err(format!("node {i} has parent {p} outside the tree")),
            None if root.is_none() => root = Some(i),
            None => return Err("the tree has two roots".into()),
        }
    }
    let root = root.ok_or("the tree has no root")?;
    let (mut x, mut y) = (vec![f64::NAN; n], vec![f64::NAN; n]);
    let mut next_tip = 0.0;
    // Iterative post-order so deep trees cannot overflow the stack.
    let mut stack = vec![(root, false)];
    x[root] = 0.0;
    while let Some((i, done)) = stack.pop() {
        if !done {
            stack.push((i, true));
            for &c in children[i].iter().rev() {
                x[c] = x[i] + nodes[c].length.max(0.0);
                stack.push((c, false));
            }
        } else if children[i].is_empty() {
            y[i] = next_tip;
            next_tip += 1.0;
        } else {
            let first = y[children[i][0]];
            let last = y[*children[i].last().unwrap()];
            y[i] = (first + last) / 2.0;
        }
    }
    if x.iter().any(|v| v.is_nan()) {
        return Err("the tree has nodes not connected to the root".into());
    }
    Ok(Layout {
        x,
        y,
        children,
        tips: next_tip as usize,
    })
}

impl TreeChart {
    pub fn to_svg(&self) -> Result<String, String> {
        let lay = layout(&self.nodes)?;
        let height = (lay.tips as u32 * 18 + 110).max(240);
        // as wide as still prints the labels readably
        let width = style::READABLE_WIDTH;
        let depth = lay.x.iter().copied().fold(0.0, f64::max).max(1e-9);
        let (left, right, top) = (20.0, width as f64 - 150.0, 20.0);
        let px = |x: f64| (left + (right - left) * x / depth) as i32;
        let py = |y: f64| (top + 18.0 * y) as i32;
        style::draw_svg((width, height), |root| {
            let e = |r: Result<(), DrawingAreaErrorKind<_>>| r.map_err(|e| e.to_string());
            let ink = BLACK.mix(0.8).stroke_width(1);
            for (i, kids) in lay.children.iter().enumerate() {
                if let (Some(&a), Some(&b)) = (kids.first(), kids.last()) {
                    e(root.draw(&PathElement::new(
                        vec![(px(lay.x[i]), py(lay.y[a])), (px(lay.x[i]), py(lay.y[b]))],
                        ink,
                    )))?;
                }
                for &c in kids {
                    e(root.draw(&PathElement::new(
                        vec![(px(lay.x[i]), py(lay.y[c])), (px(lay.x[c]), py(lay.y[c]))],
                        ink,
                    )))?;
                }
            }
            let font = (style::FONT, style::TICK_SIZE);
            for (i, node) in self.nodes.iter().enumerate() {
                let (cx, cy) = (px(lay.x[i]), py(lay.y[i]));
                let tip = lay.children[i].is_empty();
                if let Some(p) = &node.probs {
                    pie(root, (cx, cy), if tip { 5 } else { 7 }, p).map_err(|e| e.to_string())?;
                }
                if tip {
                    e(root.draw(&Text::new(node.label.clone(), (cx + 10, cy - 6), font)))?;
                } else if self.show_internal_labels && !node.label.is_empty() {
                    e(root.draw(&Text::new(node.label.clone(), (cx - 4, cy + 8), font)))?;
                }
            }
            for (i, text) in &self.marked {
                let (cx, cy) = (px(lay.x[*i]), py(lay.y[*i]));
                e(root.draw(&Circle::new(
                    (cx, cy),
                    11,
                    style::PALETTE[7].stroke_width(2),
                )))?;
                e(root.draw(&Text::new(
                    text.clone(),
                    (cx - 30, cy - 26),
                    (style::FONT, style::TICK_SIZE),
                )))?;
            }
            // Axis and legend along the bottom.
            let base = py(lay.tips as f64) + 8;
            e(root.draw(&PathElement::new(
                vec![(px(0.0), base), (px(depth), base)],
                ink,
            )))?;
            for k in 0..=4 {
                let v = depth * k as f64 / 4.0;
                e(root.draw(&PathElement::new(
                    vec![(px(v), base), (px(v), base + 4)],
                    ink,
                )))?;
                e(root.draw(&Text::new(
                    format!("{:.0}", depth - v),
                    (px(v) - 8, base + 6),
                    font,
                )))?;
            }
            e(root.draw(&Text::new(
                self.x_label.clone(),
                (px(depth / 2.0) - 60, base + 22),
                (style::FONT, style::LABEL_SIZE),
            )))?;
            for (s, label) in self.state_labels.iter().enumerate() {
                let x = 20 + 150 * s as i32;
                let y = base + 44;
                e(root.draw(&Rectangle::new(
                    [(x, y), (x + 12, y + 12)],
                    state_colour(s).filled(),
                )))?;
                e(root.draw(&Text::new(label.clone(), (x + 16, y), font)))?;
            }
            Ok(())
        })
    }
}

/// Colour of a character state (palette order; a third state is grey).
pub fn state_colour(state: usize) -> RGBColor {
    match state {
        0 => style::PALETTE[0],
        1 => style::PALETTE[1],
        2 => RGBColor(150, 150, 150),
        s => style::series_colour(s),
    }
}

fn pie<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    c: (i32, i32),
    r: i32,
    probs: &[f64],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let total: f64 = probs.iter().filter(|p| p.is_finite() && **p > 0.0).sum();
    let mut start = -std::f64::consts::FRAC_PI_2;
    for (s, &p) in probs.iter().enumerate() {
        if !(p.is_finite() && p > 0.0) || total <= 0.0 {
            continue;
        }
        let sweep = std::f64::consts::TAU * p / total;
        let steps = ((sweep / 0.15).ceil() as usize).max(2);
        let mut pts = vec![c];
        for k in 0..=steps {
            let a = start + sweep * k as f64 / steps as f64;
            pts.push((
                c.0 + (r as f64 * a.cos()).round() as i32,
                c.1 + (r as f64 * a.sin()).round() as i32,
            ));
        }
        area.draw(&Polygon::new(pts, state_colour(s).filled()))?;
        start += sweep;
    }
    area.draw(&Circle::new(c, r, BLACK.stroke_width(1)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cherry() -> Vec<TreeNode> {
        let n = |parent, length, label: &str, probs: Option<Vec<f64>>| TreeNode {
            parent,
            length,
            label: label.into(),
            probs,
        };
        vec![
            n(None, 0.0, "root", Some(vec![0.7, 0.3])),
            n(Some(0), 2.0, "A", Some(vec![1.0, 0.0])),
            n(Some(0), 1.0, "inner", Some(vec![0.2, 0.8])),
            n(Some(2), 1.0, "B", Some(vec![0.0, 1.0])),
            n(Some(2), 1.0, "C", None),
        ]
    }

    #[test]
    fn tips_are_ordered_and_internal_nodes_centred() {
        let lay = layout(&cherry()).unwrap();
        assert_eq!(lay.tips, 3);
        assert_eq!((lay.y[1], lay.y[3], lay.y[4]), (0.0, 1.0, 2.0));
        assert_eq!(lay.y[2], 1.5);
        assert_eq!(lay.x[3], 2.0);
    }

    #[test]
    fn renders_labels_and_rejects_broken_trees() {
        let chart = TreeChart {
            nodes: cherry(),
            state_labels: vec!["synchronous".into(), "asynchronous".into()],
            x_label: "Myr before present".into(),
            ..Default::default()
        };
        let svg = chart.to_svg().unwrap();
        assert!(
            crate::style::svg_texts(&svg).iter().any(|t| t == "A"),
            "tip label missing"
        );
        assert!(svg.contains("asynchronous"));
        let mut two_roots = cherry();
        two_roots[4].parent = None;
        assert!(
            TreeChart {
                nodes: two_roots,
                ..Default::default()
            }
            .to_svg()
            .is_err()
        );
    }

    #[test]
    fn a_tree_of_the_insect_orders_prints_its_labels_readably() {
        // 26 tips, as the order-level tree, with node numbers
        let mut nodes = vec![TreeNode {
            parent: None,
            length: 0.0,
            label: "27".into(),
            probs: None,
        }];
        for i in 0..25 {
            let parent = nodes.len() - if i == 0 { 1 } else { 2 };
            nodes.push(TreeNode {
                parent: Some(parent),
                length: 1.0,
                label: format!("tip{i}"),
                probs: None,
            });
            nodes.push(TreeNode {
                parent: Some(parent),
                length: 1.0,
                label: format!("{}", 28 + i),
                probs: None,
            });
        }
        nodes.last_mut().unwrap().label = "tip25".into();
        let chart = TreeChart {
            nodes,
            show_internal_labels: true,
            x_label: "Myr".into(),
            ..Default::default()
        };
        let svg = chart.to_svg().unwrap();
        let pt = crate::style::smallest_printed_text(&svg).unwrap();
        assert!(
            pt >= crate::style::MIN_TEXT_PT,
            "labels print at {pt:.1} pt"
        );
    }
}
