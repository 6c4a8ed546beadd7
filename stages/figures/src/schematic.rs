//! Drawn schematics for the thesis's diagram figures, and the placeholder box
//! for photos that cannot be regenerated: block diagrams laid out on a grid,
//! the spring-wing mechanical model (Fig 1.1a / 1.2a / 2.3a) and the
//! generalised Maxwell model (Fig C.4). Hand-written SVG in the style
//! module's font and palette.

use std::fmt::Write;

use crate::style;

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

const INK: &str = "#222222";

fn hex(c: plotters::style::RGBColor) -> String {
    format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2)
}

/// Text, centred vertically at (x, y), one `<tspan>` per line of `label`
/// (lines split at '\n'); returns the box it covers, estimated.
fn text(out: &mut String, x: f64, y: f64, label: &str, size: impl Into<f64>, anchor: &str) -> Rect {
    let size: f64 = size.into();
    let lines: Vec<&str> = label.split('\n').collect();
    let lh = size * 1.2;
    let y0 = y - lh * (lines.len() as f64 - 1.0) / 2.0 + size * 0.35;
    let _ = write!(
        out,
        "<text font-family=\"{}\" font-size=\"{size}\" text-anchor=\"{anchor}\" fill=\"{INK}\">",
        style::FONT
    );
    for (i, l) in lines.iter().enumerate() {
        let _ = write!(
            out,
            "<tspan x=\"{x:.1}\" y=\"{:.1}\">{}</tspan>",
            y0 + lh * i as f64,
            escape(l)
        );
    }
    out.push_str("</text>\n");
    text_box(x, y, label, size, anchor)
}

/// The box [`text`] covers with `label`, estimated.
fn text_box(x: f64, y: f64, label: &str, size: f64, anchor: &str) -> Rect {
    let lines: Vec<&str> = label.split('\n').collect();
    let w = lines
        .iter()
        .map(|l| text_width(l, size))
        .fold(0.0, f64::max);
    let x0 = match anchor {
        "start" => x,
        "end" => x - w,
        _ => x - w / 2.0,
    };
    let h = size * 1.2 * lines.len() as f64;
    Rect(x0, y - h / 2.0, x0 + w, y + h / 2.0)
}

/// A label's width at `size`, estimated generously from its printed
/// characters (the figure font averages under half an em).
fn text_width(label: &str, size: f64) -> f64 {
    crate::markup::plain(label).chars().count() as f64 * 0.5 * size
}

/// An axis-aligned box (x0, y0, x1, y1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect(pub f64, pub f64, pub f64, pub f64);

impl Rect {
    fn overlaps(&self, o: &Rect) -> bool {
        self.0 < o.2 && o.0 < self.2 && self.1 < o.3 && o.1 < self.3
    }
}

fn svg_open(w: f64, h: f64) -> String {
    format!(
        "<svg width=\"{w:.0}\" height=\"{h:.0}\" viewBox=\"0 0 {w:.0} {h:.0}\" xmlns=\"http://www.w3.org/2000/svg\">\n<rect x=\"0\" y=\"0\" width=\"{w:.0}\" height=\"{h:.0}\" fill=\"#FFFFFF\"/>\n<defs><marker id=\"arrow\" viewBox=\"0 0 10 10\" refX=\"9\" refY=\"5\" markerWidth=\"7\" markerHeight=\"7\" orient=\"auto-start-reverse\"><path d=\"M 0 0 L 10 5 L 0 10 z\" fill=\"{INK}\"/></marker></defs>\n"
    )
}

/// The closed document, its markup typeset.
fn finish(mut out: String) -> String {
    out.push_str("</svg>\n");
    crate::markup::typeset(&out)
}

/// Greedy word wrap at `width` printed characters (markup not counted).
pub fn wrap(s: &str, width: usize) -> Vec<String> {
    let printed = |t: &str| crate::markup::plain(t).chars().count();
    let mut lines = Vec::new();
    let mut cur = String::new();
    for w in s.split_whitespace() {
        if !cur.is_empty() && printed(&cur) + 1 + printed(w) > width {
            lines.push(std::mem::take(&mut cur));
        }
        if !cur.is_empty() {
            cur.push(' ');
        }
        cur.push_str(w);
    }
    if !cur.is_empty() {
        lines.push(cur);
    }
    lines
}

/// A box stating what a figure of the thesis shows (a photo, a diagram, or
/// data we do not have) and why it is not regenerated.
pub fn placeholder_svg(number: &str, original: &str, why: &str) -> String {
    let (w, width_chars) = (style::WIDTH as f64, 78);
    let body: Vec<String> = wrap(&format!("The original shows: {original}"), width_chars);
    let reason: Vec<String> = wrap(&format!("Not regenerated: {why}"), width_chars);
    let lh = 16.0;
    let h = 70.0 + lh * (body.len() + reason.len()) as f64 + 20.0;
    let mut out = svg_open(w, h);
    let _ = writeln!(
        out,
        "<rect x=\"6\" y=\"6\" width=\"{:.0}\" height=\"{:.0}\" fill=\"#F4F4F4\" stroke=\"#888888\" stroke-width=\"1.5\" stroke-dasharray=\"8 5\"/>",
        w - 12.0,
        h - 12.0
    );
    let _ = writeln!(
        out,
        "<text x=\"{:.1}\" y=\"34\" font-family=\"{}\" font-size=\"{}\" font-weight=\"bold\" text-anchor=\"middle\" fill=\"{INK}\">{} — not regenerated</text>",
        w / 2.0,
        style::FONT,
        style::TITLE_SIZE,
        escape(number)
    );
    let mut y = 62.0;
    for l in &body {
        let _ = writeln!(
            out,
            "<text x=\"22\" y=\"{y:.1}\" font-family=\"{}\" font-size=\"{}\" fill=\"{INK}\">{}</text>",
            style::FONT,
            style::TICK_SIZE + 1,
            escape(l)
        );
        y += lh;
    }
    y += 6.0;
    for l in &reason {
        let _ = writeln!(
            out,
            "<text x=\"22\" y=\"{y:.1}\" font-family=\"{}\" font-size=\"{}\" font-style=\"italic\" fill=\"#555555\">{}</text>",
            style::FONT,
            style::TICK_SIZE + 1,
            escape(l)
        );
        y += lh;
    }
    finish(out)
}

/// Shape of a block-diagram node.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum Shape {
    #[default]
    Block,
    /// Rounded box: a physical component (motor, spring, wing).
    Device,
    /// Summing junction (circle with the label inside, e.g. "Σ" or "×").
    Junction,
    /// Free text, no border.
    Text,
}

#[derive(Clone, Debug, Default)]
pub struct Node {
    pub id: String,
    /// Lines separated by '\n'.
    pub label: String,
    /// Grid position (fractions allowed).
    pub col: f64,
    pub row: f64,
    pub shape: Shape,
    /// Palette index for the border; `None` = ink.
    pub colour: Option<usize>,
}

#[derive(Clone, Debug, Default)]
pub struct Edge {
    pub from: String,
    pub to: String,
    pub label: String,
    pub dashed: bool,
    /// Bend points in grid coordinates (for feedback paths).
    pub via: Vec<(f64, f64)>,
}

/// Nodes on a grid joined by arrows.
#[derive(Clone, Debug, Default)]
pub struct BlockDiagram {
    pub nodes: Vec<Node>,
    pub edges: Vec<Edge>,
    /// A line of text under the diagram.
    pub note: Option<String>,
}

/// Text of a block diagram: the size of the figure's tick labels at
/// [`style::READABLE_WIDTH`], so a diagram no wider prints it at 7 pt or more.
const TEXT: f64 = style::TICK_SIZE as f64 / 1.24 + 0.6;
const LINE: f64 = TEXT * 1.2;
const MARGIN: f64 = 10.0;
/// Radius of a junction's circle.
const JUNCTION: f64 = 16.0;

/// The grid a block diagram is laid out on: as wide as prints readably,
/// split into equal columns; each box a share of its cell, as tall as its
/// longest wrapped label.
struct Grid {
    cell_w: f64,
    cell_h: f64,
    box_w: f64,
    box_h: f64,
    top: f64,
}

impl Grid {
    fn point(&self, (c, r): (f64, f64)) -> (f64, f64) {
        (
            MARGIN + self.cell_w * (c + 0.5),
            self.top + self.cell_h * (r + 0.5),
        )
    }
    /// Characters a box's line holds (the font's average width, where
    /// [`text_width`] errs wide to keep texts apart).
    fn box_chars(&self) -> usize {
        ((self.box_w - 8.0) / (0.44 * TEXT)).floor().max(4.0) as usize
    }
}

/// A label re-wrapped to `chars` a line, keeping its own line breaks.
fn wrapped(label: &str, chars: usize) -> String {
    label
        .split('\n')
        .flat_map(|l| {
            let w = wrap(l, chars);
            if w.is_empty() { vec![String::new()] } else { w }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

impl Node {
    /// Where a line from the centre towards (tx, ty) leaves the node.
    fn border(&self, g: &Grid, tx: f64, ty: f64) -> (f64, f64) {
        let (cx, cy) = g.point((self.col, self.row));
        let (dx, dy) = (tx - cx, ty - cy);
        let len = (dx * dx + dy * dy).sqrt();
        if len < 1e-9 {
            return (cx, cy);
        }
        let half_h = if self.shape == Shape::Text {
            LINE
        } else {
            g.box_h / 2.0
        };
        let t = match self.shape {
            Shape::Junction => JUNCTION / len,
            _ => (g.box_w / 2.0 / dx.abs().max(1e-9)).min(half_h / dy.abs().max(1e-9)),
        };
        (cx + t * dx, cy + t * dy)
    }
    /// Where a path arriving from bend point (px, py) meets the node: straight
    /// down/up or across when the point lies within the box's extent.
    fn border_from(&self, g: &Grid, px: f64, py: f64) -> (f64, f64) {
        let (cx, cy) = g.point((self.col, self.row));
        let (hw, hh) = (g.box_w / 2.0, g.box_h / 2.0);
        if matches!(self.shape, Shape::Block | Shape::Device) {
            if (px - cx).abs() <= hw - 4.0 && (py - cy).abs() > hh {
                return (px, cy + (py - cy).signum() * hh);
            }
            if (py - cy).abs() <= hh - 4.0 && (px - cx).abs() > hw {
                return (cx + (px - cx).signum() * hw, py);
            }
        }
        self.border(g, px, py)
    }
    /// The box the node's shape covers.
    fn outline(&self, g: &Grid) -> Rect {
        let (cx, cy) = g.point((self.col, self.row));
        let (hw, hh) = match self.shape {
            Shape::Junction => (JUNCTION, JUNCTION),
            _ => (g.box_w / 2.0, g.box_h / 2.0),
        };
        Rect(cx - hw, cy - hh, cx + hw, cy + hh)
    }
}

/// A drawn block diagram, with the boxes its text and its nodes cover.
pub struct Drawn {
    pub svg: String,
    /// Each text's box, and the node it belongs to (`None`: an edge label
    /// or the note).
    pub texts: Vec<(Rect, Option<usize>)>,
    pub nodes: Vec<Rect>,
}

impl Drawn {
    /// Texts that overlap another text or a node not their own.
    pub fn overlaps(&self) -> Vec<String> {
        let mut found = Vec::new();
        for (i, (a, own)) in self.texts.iter().enumerate() {
            for (b, _) in &self.texts[i + 1..] {
                if a.overlaps(b) {
                    found.push(format!("text {a:?} overlaps text {b:?}"));
                }
            }
            for (k, n) in self.nodes.iter().enumerate() {
                if *own != Some(k) && a.overlaps(n) {
                    found.push(format!("text {a:?} overlaps node {n:?}"));
                }
            }
        }
        found
    }
}

impl BlockDiagram {
    pub fn to_svg(&self) -> Result<String, String> {
        Ok(self.draw()?.svg)
    }

    /// The grid and the node labels wrapped to its boxes.
    fn layout(&self) -> (Grid, Vec<String>) {
        let cols = self.nodes.iter().map(|n| n.col).fold(0.0, f64::max) + 1.0;
        let cell_w = (style::READABLE_WIDTH as f64 - 2.0 * MARGIN) / cols;
        let mut g = Grid {
            cell_w,
            cell_h: 0.0,
            box_w: cell_w * 0.76,
            box_h: 0.0,
            top: MARGIN + 2.0 * LINE,
        };
        let chars = g.box_chars();
        let labels: Vec<String> = self
            .nodes
            .iter()
            .map(|n| match n.shape {
                Shape::Junction => n.label.clone(),
                _ => wrapped(&n.label, chars),
            })
            .collect();
        let lines = labels
            .iter()
            .map(|l| l.split('\n').count())
            .max()
            .unwrap_or(1);
        g.box_h = LINE * lines as f64 + 10.0;
        // room between rows for two lines of edge labels
        g.cell_h = g.box_h + 2.0 * LINE + 14.0;
        (g, labels)
    }

    /// Lays the diagram out as wide as prints readably, its labels wrapped
    /// to the boxes and the edge labels where they cover no box.
    pub fn draw(&self) -> Result<Drawn, String> {
        if self.nodes.is_empty() {
            return Err("a block diagram needs nodes".into());
        }
        let find = |id: &str| {
            self.nodes
                .iter()
                .position(|n| n.id == id)
                .ok_or_else(|| format!("edge names unknown node `{id}`"))
        };
        let (g, labels) = self.layout();
        // every node and every bend of an edge inside the drawing
        let bends = self
            .edges
            .iter()
            .flat_map(|e| e.via.iter().map(|v| v.1 + 0.75));
        let rows = self
            .nodes
            .iter()
            .map(|n| n.row + 1.0)
            .chain(bends)
            .fold(0.0, f64::max);
        let w = style::READABLE_WIDTH as f64;
        let note = self
            .note
            .as_ref()
            .map(|n| wrapped(n, ((w - 2.0 * MARGIN) / (0.5 * TEXT)) as usize));
        let note_h = note
            .as_ref()
            .map_or(0.0, |n| LINE * n.split('\n').count() as f64 + 10.0);
        let h = g.top + g.cell_h * rows + note_h + MARGIN;
        let mut out = svg_open(w, h);
        let mut texts = Vec::new();
        let outlines: Vec<Rect> = self.nodes.iter().map(|n| n.outline(&g)).collect();
        for e in &self.edges {
            let (a, b) = (&self.nodes[find(&e.from)?], &self.nodes[find(&e.to)?]);
            let mut pts: Vec<(f64, f64)> = e.via.iter().map(|&p| g.point(p)).collect();
            if pts.is_empty() {
                let (ca, cb) = (g.point((a.col, a.row)), g.point((b.col, b.row)));
                pts = vec![a.border(&g, cb.0, cb.1), b.border(&g, ca.0, ca.1)];
            } else {
                let (first, last) = (pts[0], pts[pts.len() - 1]);
                pts.insert(0, a.border_from(&g, first.0, first.1));
                pts.push(b.border_from(&g, last.0, last.1));
            }
            let d: Vec<String> = pts
                .iter()
                .enumerate()
                .map(|(i, (x, y))| format!("{}{x:.1} {y:.1}", if i == 0 { "M " } else { " L " }))
                .collect();
            let dash = if e.dashed {
                " stroke-dasharray=\"6 4\""
            } else {
                ""
            };
            let _ = writeln!(
                out,
                "<path d=\"{}\" fill=\"none\" stroke=\"{INK}\" stroke-width=\"1.6\"{dash} marker-end=\"url(#arrow)\"/>",
                d.concat()
            );
            if !e.label.is_empty() {
                texts.push((edge_label(&mut out, &g, &pts, &e.label, &outlines), None));
            }
        }
        for (k, n) in self.nodes.iter().enumerate() {
            let (cx, cy) = g.point((n.col, n.row));
            let stroke = n
                .colour
                .map(|c| hex(style::series_colour(c)))
                .unwrap_or_else(|| INK.to_string());
            let Rect(x0, y0, x1, y1) = outlines[k];
            match n.shape {
                Shape::Block | Shape::Device => {
                    let (r, fill) = if n.shape == Shape::Device {
                        (12, "#EEF4FA")
                    } else {
                        (2, "#FFFFFF")
                    };
                    let _ = writeln!(
                        out,
                        "<rect x=\"{x0:.1}\" y=\"{y0:.1}\" width=\"{:.1}\" height=\"{:.1}\" rx=\"{r}\" fill=\"{fill}\" stroke=\"{stroke}\" stroke-width=\"1.8\"/>",
                        x1 - x0,
                        y1 - y0
                    );
                }
                Shape::Junction => {
                    let _ = writeln!(
                        out,
                        "<circle cx=\"{cx:.1}\" cy=\"{cy:.1}\" r=\"{JUNCTION}\" fill=\"#FFFFFF\" stroke=\"{stroke}\" stroke-width=\"1.8\"/>"
                    );
                }
                Shape::Text => {}
            }
            let size = if n.shape == Shape::Junction {
                style::LABEL_SIZE as f64
            } else {
                TEXT
            };
            texts.push((text(&mut out, cx, cy, &labels[k], size, "middle"), Some(k)));
        }
        if let Some(note) = &note {
            let y = h - MARGIN - note_h / 2.0;
            texts.push((text(&mut out, w / 2.0, y, note, TEXT, "middle"), None));
        }
        Ok(Drawn {
            svg: finish(out),
            texts,
            nodes: outlines,
        })
    }
}

/// An edge's label, on the longest segment of its path `pts`: beside a
/// vertical one; above a horizontal one, or, when it does not fit between
/// the boxes there, above the boxes' tops.
fn edge_label(out: &mut String, g: &Grid, pts: &[(f64, f64)], label: &str, boxes: &[Rect]) -> Rect {
    let seg = (0..pts.len() - 1)
        .max_by(|&i, &j| {
            let l = |k: usize| (pts[k + 1].0 - pts[k].0).hypot(pts[k + 1].1 - pts[k].1);
            l(i).total_cmp(&l(j))
        })
        .unwrap_or(0);
    let (a, b) = (pts[seg], pts[seg + 1]);
    let (mx, my) = ((a.0 + b.0) / 2.0, (a.1 + b.1) / 2.0);
    let lines = label.split('\n').count() as f64;
    if (b.0 - a.0).abs() < 1.0 {
        return text(out, mx + 5.0, my, label, TEXT, "start");
    }
    if (b.1 - a.1).abs() >= 1.0 {
        // a slanted segment leaves free the quadrant right of its midpoint
        // above it when it falls to the right, below when it rises
        let falls = (b.1 - a.1) / (b.0 - a.0) > 0.0;
        let dy = (4.0 + LINE * lines / 2.0) * if falls { -1.0 } else { 1.0 };
        return text(out, mx + 4.0, my + dy, label, TEXT, "start");
    }
    let above = |y: f64| y - 4.0 - LINE * lines / 2.0;
    let beside = text_box(mx, above(my), label, TEXT, "middle");
    if !boxes.iter().any(|r| r.overlaps(&beside)) {
        return text(out, mx, above(my), label, TEXT, "middle");
    }
    // above the tops of the boxes the segment runs between
    let top = boxes
        .iter()
        .filter(|r| r.1 <= my && my <= r.3)
        .map(|r| r.1)
        .fold(my - g.box_h / 2.0, f64::min);
    text(out, mx, above(top), label, TEXT, "middle")
}

/// A zigzag spring from (x0, y) to (x1, y).
fn spring_h(out: &mut String, x0: f64, x1: f64, y: f64, colour: &str) {
    let n = 8;
    let lead = (x1 - x0) * 0.15;
    let mut d = format!("M {x0:.1} {y:.1} L {:.1} {y:.1}", x0 + lead);
    let step = (x1 - x0 - 2.0 * lead) / n as f64;
    for i in 0..n {
        let x = x0 + lead + step * (i as f64 + 0.5);
        let yy = if i % 2 == 0 { y - 10.0 } else { y + 10.0 };
        let _ = write!(d, " L {x:.1} {yy:.1}");
    }
    let _ = write!(d, " L {:.1} {y:.1} L {x1:.1} {y:.1}", x1 - lead);
    let _ = writeln!(
        out,
        "<path d=\"{d}\" fill=\"none\" stroke=\"{colour}\" stroke-width=\"2\"/>"
    );
}

/// A dashpot from (x0, y) to (x1, y).
fn dashpot_h(out: &mut String, x0: f64, x1: f64, y: f64, colour: &str) {
    let m = (x0 + x1) / 2.0;
    let _ = writeln!(
        out,
        "<path d=\"M {x0:.1} {y:.1} L {:.1} {y:.1} M {:.1} {:.1} L {:.1} {:.1} L {:.1} {:.1} L {:.1} {:.1} M {:.1} {:.1} L {:.1} {:.1} M {:.1} {y:.1} L {x1:.1} {y:.1}\" fill=\"none\" stroke=\"{colour}\" stroke-width=\"2\"/>",
        m - 4.0,
        m + 12.0,
        y - 11.0,
        m - 10.0,
        y - 11.0,
        m - 10.0,
        y + 11.0,
        m + 12.0,
        y + 11.0,
        m - 4.0,
        y - 8.0,
        m - 4.0,
        y + 8.0,
        m - 4.0
    );
}

/// Hatched ground along a vertical line at x.
fn ground_v(out: &mut String, x: f64, y0: f64, y1: f64) {
    let _ = writeln!(
        out,
        "<path d=\"M {x:.1} {y0:.1} L {x:.1} {y1:.1}\" stroke=\"{INK}\" stroke-width=\"3\"/>"
    );
    let mut y = y0;
    while y < y1 {
        let _ = writeln!(
            out,
            "<path d=\"M {x:.1} {y:.1} L {:.1} {:.1}\" stroke=\"{INK}\" stroke-width=\"1\"/>",
            x - 8.0,
            y + 8.0
        );
        y += 9.0;
    }
}

/// The wing on its hinge at (x, y): a plate seen from above, swept by θ.
fn wing(out: &mut String, x: f64, y: f64) {
    let blue = hex(style::PALETTE[0]);
    let _ = writeln!(
        out,
        "<circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"7\" fill=\"#FFFFFF\" stroke=\"{INK}\" stroke-width=\"2\"/>"
    );
    let _ = writeln!(
        out,
        "<path d=\"M {:.1} {:.1} L {:.1} {:.1} L {:.1} {:.1} L {:.1} {:.1} Z\" fill=\"{blue}\" fill-opacity=\"0.25\" stroke=\"{blue}\" stroke-width=\"2\"/>",
        x + 7.0,
        y - 4.0,
        x + 110.0,
        y - 26.0,
        x + 116.0,
        y - 10.0,
        x + 7.0,
        y + 4.0
    );
    let _ = writeln!(
        out,
        "<path d=\"M {:.1} {:.1} A 70 70 0 0 1 {:.1} {:.1}\" fill=\"none\" stroke=\"{INK}\" stroke-width=\"1.3\" marker-end=\"url(#arrow)\"/>",
        x + 68.0,
        y - 30.0,
        x + 70.0,
        y + 22.0
    );
    text(out, x + 92.0, y + 6.0, "θ", style::LABEL_SIZE, "start");
    text(
        out,
        x + 64.0,
        y + 44.0,
        "wing: inertia I_{t},\naero torque Γ|θ̇|θ̇",
        style::TICK_SIZE - 1,
        "middle",
    );
}

/// Which arrangement the spring-wing drawing shows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Arrangement {
    Parallel,
    Series,
}

/// The spring-wing model: an actuator driving a rigid wing with a parallel
/// spring (to ground) or a series spring (between actuator and wing), and the
/// torques on the wing. `damping` adds a loss label to the spring (e.g.
/// "k(1 + iγ)" for structural damping).
pub fn spring_wing_svg(arrangements: &[Arrangement], damping: Option<&str>) -> String {
    // one above the other, so each prints at the size it is drawn
    let (pw, ph) = (400.0, 230.0);
    let h = ph * arrangements.len().max(1) as f64;
    let mut out = svg_open(pw, h);
    let orange = hex(style::PALETTE[1]);
    let green = hex(style::PALETTE[2]);
    for (i, a) in arrangements.iter().enumerate() {
        let _ = writeln!(out, "<g transform=\"translate(0 {:.0})\">", ph * i as f64);
        let x0 = 0.0;
        let y = 110.0;
        ground_v(&mut out, x0 + 30.0, 50.0, 170.0);
        match a {
            Arrangement::Parallel => {
                text(
                    &mut out,
                    x0 + pw / 2.0,
                    22.0,
                    "parallel spring-wing",
                    style::LABEL_SIZE,
                    "middle",
                );
                // actuator branch (top) and spring branch (bottom) join at the hinge
                let hx = x0 + 250.0;
                let _ = writeln!(
                    out,
                    "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"90\" height=\"34\" rx=\"6\" fill=\"#FFFFFF\" stroke=\"{orange}\" stroke-width=\"2\"/>",
                    x0 + 80.0,
                    y - 62.0
                );
                text(
                    &mut out,
                    x0 + 125.0,
                    y - 45.0,
                    "actuator τ(t)",
                    style::TICK_SIZE,
                    "middle",
                );
                let _ = writeln!(
                    out,
                    "<path d=\"M {:.1} {:.1} L {:.1} {:.1} M {:.1} {:.1} L {:.1} {:.1}\" fill=\"none\" stroke=\"{INK}\" stroke-width=\"2\"/>",
                    x0 + 30.0,
                    y - 45.0,
                    x0 + 80.0,
                    y - 45.0,
                    x0 + 170.0,
                    y - 45.0,
                    x0 + 215.0,
                    y - 45.0
                );
                let _ = writeln!(
                    out,
                    "<path d=\"M {:.1} {:.1} L {:.1} {:.1}\" stroke=\"{INK}\" stroke-width=\"2\"/>",
                    x0 + 215.0,
                    y - 45.0,
                    x0 + 215.0,
                    y + 45.0
                );
                spring_h(&mut out, x0 + 30.0, x0 + 215.0, y + 45.0, &green);
                text(
                    &mut out,
                    x0 + 120.0,
                    y + 72.0,
                    &format!("spring {}", damping.unwrap_or("k_{p}")),
                    style::TICK_SIZE,
                    "middle",
                );
                let _ = writeln!(
                    out,
                    "<path d=\"M {:.1} {y:.1} L {:.1} {y:.1}\" stroke=\"{INK}\" stroke-width=\"2\"/>",
                    x0 + 215.0,
                    hx - 7.0
                );
                wing(&mut out, hx, y);
            }
            Arrangement::Series => {
                text(
                    &mut out,
                    x0 + pw / 2.0,
                    22.0,
                    "series spring-wing",
                    style::LABEL_SIZE,
                    "middle",
                );
                let _ = writeln!(
                    out,
                    "<path d=\"M {:.1} {y:.1} L {:.1} {y:.1}\" stroke=\"{INK}\" stroke-width=\"2\"/>",
                    x0 + 30.0,
                    x0 + 50.0
                );
                let _ = writeln!(
                    out,
                    "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"70\" height=\"40\" rx=\"6\" fill=\"#FFFFFF\" stroke=\"{orange}\" stroke-width=\"2\"/>",
                    x0 + 50.0,
                    y - 20.0
                );
                text(
                    &mut out,
                    x0 + 85.0,
                    y,
                    "motor\nφ(t)",
                    style::TICK_SIZE,
                    "middle",
                );
                spring_h(&mut out, x0 + 120.0, x0 + 243.0, y, &green);
                text(
                    &mut out,
                    x0 + 182.0,
                    y + 32.0,
                    &format!("spring {}", damping.unwrap_or("k_{s}")),
                    style::TICK_SIZE,
                    "middle",
                );
                wing(&mut out, x0 + 250.0, y);
            }
        }
        out.push_str("</g>\n");
    }
    finish(out)
}

/// A generalised Maxwell model: a parallel spring and one spring–dashpot
/// branch per `(spring, dashpot, note)`, between a fixed wall and the strained
/// end (Fig C.4).
pub fn maxwell_svg(parallel_spring: &str, branches: &[(&str, &str, &str)]) -> String {
    let rows = branches.len() + 1;
    let (w, row_h) = (560.0, 62.0);
    let h = 40.0 + row_h * rows as f64 + 30.0;
    let mut out = svg_open(w, h);
    let (xl, xr) = (60.0, 430.0);
    let (top, bottom) = (40.0, 40.0 + row_h * (rows as f64 - 1.0));
    ground_v(&mut out, xl, top - 18.0, bottom + 18.0);
    let _ = writeln!(
        out,
        "<path d=\"M {xr:.1} {:.1} L {xr:.1} {:.1}\" stroke=\"{INK}\" stroke-width=\"3\"/>",
        top - 18.0,
        bottom + 18.0
    );
    let _ = writeln!(
        out,
        "<path d=\"M {xr:.1} {:.1} L {:.1} {:.1}\" stroke=\"{INK}\" stroke-width=\"2\" marker-end=\"url(#arrow)\"/>",
        (top + bottom) / 2.0,
        xr + 50.0,
        (top + bottom) / 2.0
    );
    text(
        &mut out,
        xr + 60.0,
        (top + bottom) / 2.0 - 14.0,
        "strain ε",
        style::TICK_SIZE,
        "start",
    );
    let green = hex(style::PALETTE[2]);
    let red = hex(style::PALETTE[1]);
    spring_h(&mut out, xl, xr, top, &green);
    text(
        &mut out,
        (xl + xr) / 2.0,
        top - 22.0,
        parallel_spring,
        style::TICK_SIZE,
        "middle",
    );
    for (i, (k, eta, note)) in branches.iter().enumerate() {
        let y = top + row_h * (i + 1) as f64;
        let colour = if note.is_empty() {
            green.clone()
        } else {
            red.clone()
        };
        let mid = (xl + xr) / 2.0;
        spring_h(&mut out, xl, mid, y, &colour);
        dashpot_h(&mut out, mid, xr, y, &colour);
        text(
            &mut out,
            (xl + mid) / 2.0,
            y - 20.0,
            k,
            style::TICK_SIZE,
            "middle",
        );
        text(
            &mut out,
            (mid + xr) / 2.0,
            y - 20.0,
            eta,
            style::TICK_SIZE,
            "middle",
        );
        if !note.is_empty() {
            text(
                &mut out,
                xr + 12.0,
                y + 18.0,
                note,
                style::TICK_SIZE - 1,
                "start",
            );
        }
    }
    finish(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn svg_size(s: &str) -> Option<(f64, f64)> {
        let tag = &s[s.find("<svg")?..];
        let attr = |k: &str| -> Option<f64> {
            let i = tag.find(&format!(" {k}=\""))? + k.len() + 3;
            tag[i..i + tag[i..].find('"')?].parse().ok()
        };
        Some((attr("width")?, attr("height")?))
    }

    #[test]
    fn wraps_words() {
        assert_eq!(wrap("aa bb cc dd", 5), ["aa bb", "cc dd"]);
        assert_eq!(wrap("", 5), Vec::<String>::new());
        assert_eq!(wrap("averyverylongword x", 4), ["averyverylongword", "x"]);
        // a script's braces take no room on the line
        assert_eq!(wrap("k_{s} and k_{p}", 11), ["k_{s} and k_{p}"]);
    }

    #[test]
    fn placeholder_states_the_original_and_the_reason() {
        let s = placeholder_svg(
            "Figure 1.3a",
            "a photo of a silicone spring & its couplers",
            "a photograph",
        );
        assert!(
            s.contains("Figure 1.3a")
                && s.contains("silicone spring &amp; its")
                && s.contains("a photograph")
        );
        assert!(s.contains("stroke-dasharray"));
        assert!(svg_size(&s).is_some());
    }

    #[test]
    fn block_diagram_draws_every_node_and_edge_and_rejects_unknown_nodes() {
        let n = |id: &str, col: f64, shape| Node {
            id: id.into(),
            label: format!("{id}\nline 2"),
            col,
            row: 0.0,
            shape,
            colour: None,
        };
        let mut d = BlockDiagram {
            nodes: vec![
                n("encoder", 0.0, Shape::Block),
                n("sum", 1.0, Shape::Junction),
                n("motor", 2.0, Shape::Device),
            ],
            edges: vec![
                Edge {
                    from: "encoder".into(),
                    to: "sum".into(),
                    label: "θ".into(),
                    ..Default::default()
                },
                Edge {
                    from: "motor".into(),
                    to: "encoder".into(),
                    label: "feedback".into(),
                    dashed: true,
                    via: vec![(2.0, 1.0), (0.0, 1.0)],
                },
            ],
            note: Some("note".into()),
        };
        let s = d.to_svg().unwrap();
        assert_eq!(s.matches("<path d=").count(), 3, "two edges and the marker");
        assert!(
            s.contains(">encoder</tspan>")
                && s.contains(">line 2</tspan>")
                && s.contains("<circle")
        );
        assert!(s.contains("stroke-dasharray=\"6 4\""));
        // Arrows end on the node's border, not at its centre
        let (g, _) = d.layout();
        let (cx, cy) = g.point((1.0, 0.0));
        assert!(
            s.contains(&format!("L {:.1} {cy:.1}", cx - JUNCTION)),
            "{s}"
        );
        d.edges.push(Edge {
            from: "nope".into(),
            to: "sum".into(),
            ..Default::default()
        });
        assert!(d.to_svg().unwrap_err().contains("nope"));
    }

    #[test]
    fn mechanical_drawings_have_their_parts() {
        let s = spring_wing_svg(
            &[Arrangement::Parallel, Arrangement::Series],
            Some("k(1 + iγ)"),
        );
        assert!(
            s.contains("parallel spring-wing")
                && s.contains("series spring-wing")
                && s.contains("k(1 + iγ)")
        );
        assert_eq!(svg_size(&s), Some((400.0, 460.0)));
        let m = maxwell_svg("E_o", &[("E_2", "η_2", ""), ("E_3", "η_3", "negative")]);
        assert!(m.contains("E_o") && m.contains("η_3") && m.contains("negative"));
    }
}
