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

/// Text, centred at (x, y), one `<tspan>` per line of `label` (lines split at '\n').
fn text(out: &mut String, x: f64, y: f64, label: &str, size: u32, anchor: &str) {
    let lines: Vec<&str> = label.split('\n').collect();
    let lh = size as f64 * 1.2;
    let y0 = y - lh * (lines.len() as f64 - 1.0) / 2.0 + size as f64 * 0.35;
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
}

fn svg_open(w: f64, h: f64) -> String {
    format!(
        "<svg width=\"{w:.0}\" height=\"{h:.0}\" viewBox=\"0 0 {w:.0} {h:.0}\" xmlns=\"http://www.w3.org/2000/svg\">\n<rect x=\"0\" y=\"0\" width=\"{w:.0}\" height=\"{h:.0}\" fill=\"#FFFFFF\"/>\n<defs><marker id=\"arrow\" viewBox=\"0 0 10 10\" refX=\"9\" refY=\"5\" markerWidth=\"7\" markerHeight=\"7\" orient=\"auto-start-reverse\"><path d=\"M 0 0 L 10 5 L 0 10 z\" fill=\"{INK}\"/></marker></defs>\n"
    )
}

/// Greedy word wrap at `width` characters.
pub fn wrap(s: &str, width: usize) -> Vec<String> {
    let mut lines = Vec::new();
    let mut cur = String::new();
    for w in s.split_whitespace() {
        if !cur.is_empty() && cur.chars().count() + 1 + w.chars().count() > width {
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
    out.push_str("</svg>\n");
    out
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

const CELL_W: f64 = 195.0;
const CELL_H: f64 = 95.0;
const BOX_W: f64 = 138.0;
const BOX_H: f64 = 52.0;
const MARGIN: f64 = 30.0;

impl Node {
    fn centre(&self) -> (f64, f64) {
        (
            MARGIN + CELL_W * (self.col + 0.5),
            MARGIN + CELL_H * (self.row + 0.5),
        )
    }
    /// Where a line from the centre towards (tx, ty) leaves the node.
    fn border(&self, tx: f64, ty: f64) -> (f64, f64) {
        let (cx, cy) = self.centre();
        let (dx, dy) = (tx - cx, ty - cy);
        let len = (dx * dx + dy * dy).sqrt();
        if len < 1e-9 {
            return (cx, cy);
        }
        let t = match self.shape {
            Shape::Junction => 16.0 / len,
            Shape::Text => (BOX_W / 2.0 / dx.abs().max(1e-9)).min(12.0 / dy.abs().max(1e-9)),
            _ => (BOX_W / 2.0 / dx.abs().max(1e-9)).min(BOX_H / 2.0 / dy.abs().max(1e-9)),
        };
        (cx + t * dx, cy + t * dy)
    }
    /// Where a path arriving from bend point (px, py) meets the node: straight
    /// down/up or across when the point lies within the box's extent.
    fn border_from(&self, px: f64, py: f64) -> (f64, f64) {
        let (cx, cy) = self.centre();
        if matches!(self.shape, Shape::Block | Shape::Device) {
            if (px - cx).abs() <= BOX_W / 2.0 - 4.0 && (py - cy).abs() > BOX_H / 2.0 {
                return (px, cy + (py - cy).signum() * BOX_H / 2.0);
            }
            if (py - cy).abs() <= BOX_H / 2.0 - 4.0 && (px - cx).abs() > BOX_W / 2.0 {
                return (cx + (px - cx).signum() * BOX_W / 2.0, py);
            }
        }
        self.border(px, py)
    }
}

fn grid_point((c, r): (f64, f64)) -> (f64, f64) {
    (MARGIN + CELL_W * (c + 0.5), MARGIN + CELL_H * (r + 0.5))
}

impl BlockDiagram {
    pub fn to_svg(&self) -> Result<String, String> {
        if self.nodes.is_empty() {
            return Err("a block diagram needs nodes".into());
        }
        let find = |id: &str| {
            self.nodes
                .iter()
                .find(|n| n.id == id)
                .ok_or_else(|| format!("edge names unknown node `{id}`"))
        };
        let cols = self.nodes.iter().map(|n| n.col).fold(0.0, f64::max) + 1.0;
        let rows = self.nodes.iter().map(|n| n.row).fold(0.0, f64::max) + 1.0;
        let w = 2.0 * MARGIN + CELL_W * cols;
        let h = 2.0 * MARGIN + CELL_H * rows + if self.note.is_some() { 30.0 } else { 0.0 };
        let mut out = svg_open(w, h);
        for e in &self.edges {
            e.draw(&mut out, find(&e.from)?, find(&e.to)?);
        }
        for n in &self.nodes {
            n.draw(&mut out);
        }
        if let Some(note) = &self.note {
            text(
                &mut out,
                w / 2.0,
                h - 24.0,
                note,
                style::TICK_SIZE,
                "middle",
            );
        }
        out.push_str("</svg>\n");
        Ok(out)
    }
}

impl Edge {
    /// The edge from `a` to `b` (through its bend points, meeting each node
    /// at its border) with its label above the middle of its longest
    /// segment, or beside it when that segment is vertical.
    fn draw(&self, out: &mut String, a: &Node, b: &Node) {
        let mut pts: Vec<(f64, f64)> = self.via.iter().map(|&p| grid_point(p)).collect();
        if pts.is_empty() {
            let (ca, cb) = (a.centre(), b.centre());
            pts = vec![a.border(cb.0, cb.1), b.border(ca.0, ca.1)];
        } else {
            let (first, last) = (pts[0], pts[pts.len() - 1]);
            pts.insert(0, a.border_from(first.0, first.1));
            pts.push(b.border_from(last.0, last.1));
        }
        let d: Vec<String> = pts
            .iter()
            .enumerate()
            .map(|(i, (x, y))| format!("{}{x:.1} {y:.1}", if i == 0 { "M " } else { " L " }))
            .collect();
        let dash = if self.dashed {
            " stroke-dasharray=\"6 4\""
        } else {
            ""
        };
        let _ = writeln!(
            out,
            "<path d=\"{}\" fill=\"none\" stroke=\"{INK}\" stroke-width=\"1.6\"{dash} marker-end=\"url(#arrow)\"/>",
            d.concat()
        );
        if !self.label.is_empty() {
            // Label the longest segment, above its midpoint.
            let seg = (0..pts.len() - 1)
                .max_by(|&i, &j| {
                    let l = |k: usize| (pts[k + 1].0 - pts[k].0).hypot(pts[k + 1].1 - pts[k].1);
                    l(i).total_cmp(&l(j))
                })
                .unwrap_or(0);
            let (mx, my) = (
                (pts[seg].0 + pts[seg + 1].0) / 2.0,
                (pts[seg].1 + pts[seg + 1].1) / 2.0,
            );
            let vertical = (pts[seg + 1].0 - pts[seg].0).abs() < 1.0;
            let lines = self.label.split('\n').count() as f64;
            if vertical {
                text(
                    out,
                    mx + 6.0,
                    my,
                    &self.label,
                    style::TICK_SIZE - 1,
                    "start",
                );
            } else {
                text(
                    out,
                    mx,
                    my - 8.0 - 7.0 * (lines - 1.0),
                    &self.label,
                    style::TICK_SIZE - 1,
                    "middle",
                );
            }
        }
    }
}

impl Node {
    /// The node's outline by its shape, and its label.
    fn draw(&self, out: &mut String) {
        let (cx, cy) = self.centre();
        let stroke = self
            .colour
            .map(|c| hex(style::series_colour(c)))
            .unwrap_or_else(|| INK.to_string());
        match self.shape {
            Shape::Block | Shape::Device => {
                let r = if self.shape == Shape::Device { 12 } else { 2 };
                let fill = if self.shape == Shape::Device {
                    "#EEF4FA"
                } else {
                    "#FFFFFF"
                };
                let _ = writeln!(
                    out,
                    "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"{BOX_W}\" height=\"{BOX_H}\" rx=\"{r}\" fill=\"{fill}\" stroke=\"{stroke}\" stroke-width=\"1.8\"/>",
                    cx - BOX_W / 2.0,
                    cy - BOX_H / 2.0
                );
            }
            Shape::Junction => {
                let _ = writeln!(
                    out,
                    "<circle cx=\"{cx:.1}\" cy=\"{cy:.1}\" r=\"16\" fill=\"#FFFFFF\" stroke=\"{stroke}\" stroke-width=\"1.8\"/>"
                );
            }
            Shape::Text => {}
        }
        let size = if self.shape == Shape::Junction {
            style::LABEL_SIZE + 2
        } else {
            style::TICK_SIZE
        };
        text(out, cx, cy, &self.label, size, "middle");
    }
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
        "wing: inertia I_t,\naero torque Γ|θ̇|θ̇",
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
    let (pw, ph) = (400.0, 230.0);
    let w = pw * arrangements.len().max(1) as f64;
    let mut out = svg_open(w, ph);
    let orange = hex(style::PALETTE[1]);
    let green = hex(style::PALETTE[2]);
    for (i, a) in arrangements.iter().enumerate() {
        let x0 = pw * i as f64;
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
                    &format!("spring {}", damping.unwrap_or("k_p")),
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
                    &format!("spring {}", damping.unwrap_or("k_s")),
                    style::TICK_SIZE,
                    "middle",
                );
                wing(&mut out, x0 + 250.0, y);
            }
        }
    }
    out.push_str("</svg>\n");
    out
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
    out.push_str("</svg>\n");
    out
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
        // Arrows end on the box border, not at the centre: the circle of `sum` is centred at x = 30 + 195·1.5.
        assert!(
            s.contains(&format!(
                "L {:.1} {:.1}",
                30.0 + 195.0 * 1.5 - 16.0,
                30.0 + 95.0 * 0.5
            )),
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
        assert_eq!(svg_size(&s), Some((800.0, 230.0)));
        let m = maxwell_svg("E_o", &[("E_2", "η_2", ""), ("E_3", "η_3", "negative")]);
        assert!(m.contains("E_o") && m.contains("η_3") && m.contains("negative"));
    }
}
