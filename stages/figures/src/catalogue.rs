//! The thesis's photo and diagram figures, as `data/thesis/placeholders.toml`
//! describes them: a drawn schematic where one is feasible (spring-wing
//! models, block diagrams, the Maxwell model, the dSA kernel), otherwise a
//! box saying what the original shows and why it is not regenerated.

use serde::Deserialize;

use crate::schematic::{
    Arrangement, BlockDiagram, Edge, Node, Shape, maxwell_svg, placeholder_svg, spring_wing_svg,
};
use crate::{LineChart, Series, SeriesStyle, panels};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Catalogue {
    pub figure: Vec<Entry>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Entry {
    pub number: String,
    pub stage: String,
    pub title: String,
    /// What the original figure shows.
    pub original: String,
    /// Why (the rest of) it is not regenerated.
    pub why: String,
    /// For drawn schematics: what we drew (our words, for the caption).
    #[serde(default)]
    pub drawn: String,
    #[serde(default)]
    pub panel: Vec<PanelSpec>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PanelSpec {
    /// `blocks`, `spring_wing`, `maxwell` or `dsa_kernel`.
    pub kind: String,
    #[serde(default)]
    pub title: String,
    // blocks
    #[serde(default)]
    nodes: Vec<NodeSpec>,
    #[serde(default)]
    edges: Vec<EdgeSpec>,
    note: Option<String>,
    // spring_wing
    #[serde(default)]
    arrangements: Vec<String>,
    damping: Option<String>,
    // maxwell
    parallel: Option<String>,
    #[serde(default)]
    branches: Vec<[String; 3]>,
    // dsa_kernel
    pub kappa: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct NodeSpec {
    id: String,
    label: String,
    col: f64,
    row: f64,
    #[serde(default)]
    shape: Option<String>,
    colour: Option<usize>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct EdgeSpec {
    from: String,
    to: String,
    #[serde(default)]
    label: String,
    #[serde(default)]
    dashed: bool,
    #[serde(default)]
    via: Vec<[f64; 2]>,
}

/// The reduced dSA kernel of a `dsa_kernel` panel, computed by the science
/// crate: time in units of 1/r3, force normalised to its peak at `t0`.
pub struct KernelCurve {
    pub kappa: f64,
    pub t: Vec<f64>,
    pub force: Vec<f64>,
    pub t0: f64,
}

/// What a catalogue entry is drawn as.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Placeholder,
    Schematic,
}

/// A rendered entry: its SVG, caption and the data of its plotted curves.
pub struct Rendered {
    pub svg: String,
    pub caption: String,
    pub kind: Kind,
    /// Plotted curves as named columns; for a figure without curves, its
    /// one-row description.
    pub numbers: Vec<(String, Vec<f64>)>,
}

impl Entry {
    /// The κ of every `dsa_kernel` panel, in order, for the science crate to
    /// compute their curves.
    pub fn kernel_kappas(&self) -> Vec<Option<f64>> {
        self.panel
            .iter()
            .filter(|p| p.kind == "dsa_kernel")
            .map(|p| p.kappa)
            .collect()
    }

    /// Draws the entry, with `kernels` the curves of its `dsa_kernel` panels
    /// in order.
    pub fn render(&self, kernels: &[KernelCurve]) -> Result<Rendered, String> {
        if self.panel.is_empty() {
            return Ok(Rendered {
                svg: placeholder_svg(&self.number, &self.original, &self.why),
                caption: format!(
                    "{}. Not regenerated here: {} The original shows {}",
                    self.title, self.why, self.original
                ),
                kind: Kind::Placeholder,
                numbers: Vec::new(),
            });
        }
        let mut kernels = kernels.iter();
        let mut svgs = Vec::new();
        let mut numbers = Vec::new();
        for p in &self.panel {
            let svg = if p.kind == "dsa_kernel" {
                let k = kernels
                    .next()
                    .ok_or_else(|| format!("{}: no curve for its dsa_kernel panel", self.number))?;
                numbers.push(("r3_t".to_string(), k.t.clone()));
                numbers.push(("force_over_fa".to_string(), k.force.clone()));
                kernel_chart(k)
            } else {
                draw(p)
            }
            .map_err(|e| format!("{}: {e}", self.number))?;
            svgs.push((p.title.clone(), svg));
        }
        let svg = if svgs.len() == 1 {
            svgs.remove(0).1
        } else {
            panels::grid(&svgs, 1)?
        };
        Ok(Rendered {
            svg,
            caption: format!(
                "{}. Schematic drawn from the thesis's description: {} Not reproduced: {}",
                self.title, self.drawn, self.why
            ),
            kind: Kind::Schematic,
            numbers,
        })
    }
}

fn draw(p: &PanelSpec) -> Result<String, String> {
    match p.kind.as_str() {
        "blocks" => block_diagram(p)?.to_svg(),
        "spring_wing" => {
            let arr = p
                .arrangements
                .iter()
                .map(|a| match a.as_str() {
                    "parallel" => Ok(Arrangement::Parallel),
                    "series" => Ok(Arrangement::Series),
                    other => Err(format!("unknown arrangement `{other}` (parallel, series)")),
                })
                .collect::<Result<Vec<_>, String>>()?;
            if arr.is_empty() {
                return Err("a spring_wing panel needs arrangements".into());
            }
            Ok(spring_wing_svg(&arr, p.damping.as_deref()))
        }
        "maxwell" => {
            let b: Vec<(&str, &str, &str)> = p
                .branches
                .iter()
                .map(|[k, e, n]| (k.as_str(), e.as_str(), n.as_str()))
                .collect();
            Ok(maxwell_svg(p.parallel.as_deref().unwrap_or("E_{o}"), &b))
        }
        other => Err(format!(
            "unknown panel kind `{other}` (blocks, spring_wing, maxwell, dsa_kernel)"
        )),
    }
}

/// A `blocks` panel's diagram.
fn block_diagram(p: &PanelSpec) -> Result<BlockDiagram, String> {
    let nodes = p
        .nodes
        .iter()
        .map(|n| {
            let shape = match n.shape.as_deref().unwrap_or("block") {
                "block" => Shape::Block,
                "device" => Shape::Device,
                "junction" => Shape::Junction,
                "text" => Shape::Text,
                other => {
                    return Err(format!(
                        "node `{}`: unknown shape `{other}` (block, device, junction, text)",
                        n.id
                    ));
                }
            };
            Ok(Node {
                id: n.id.clone(),
                label: n.label.clone(),
                col: n.col,
                row: n.row,
                shape,
                colour: n.colour,
            })
        })
        .collect::<Result<Vec<_>, String>>()?;
    let edges = p
        .edges
        .iter()
        .map(|e| Edge {
            from: e.from.clone(),
            to: e.to.clone(),
            label: e.label.clone(),
            dashed: e.dashed,
            via: e.via.iter().map(|v| (v[0], v[1])).collect(),
        })
        .collect();
    Ok(BlockDiagram {
        nodes,
        edges,
        note: p.note.clone(),
    })
}

/// Eq D.2's kernel with its peak time marked.
fn kernel_chart(k: &KernelCurve) -> Result<String, String> {
    LineChart {
        x_label: "time after the stretch × r_{3}".into(),
        y_label: "delayed force / F_{a}".into(),
        series: vec![
            Series {
                label: format!("exp(−r₄t) − exp(−r₃t), κ = r₄/r₃ = {}", k.kappa),
                x: k.t.clone(),
                y: k.force.clone(),
                style: SeriesStyle::Line,
                colour: Some(1),
            },
            Series {
                label: format!(
                    "peak F_{{a}} at r_{{3}}·t_{{0}} = ln(1/κ)/(1 − κ) = {:.3}",
                    k.t0
                ),
                x: vec![k.t0, k.t0],
                y: vec![0.0, 1.0],
                style: SeriesStyle::Dashed,
                colour: Some(7),
            },
        ],
        y_range: Some((0.0, 1.1)),
        legend: true,
        ..Default::default()
    }
    .to_svg()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entry(panel: &str) -> Entry {
        let text = format!(
            "[[figure]]\nnumber = \"Figure 9.9\"\nstage = \"x\"\ntitle = \"t\"\noriginal = \"o\"\nwhy = \"w\"\ndrawn = \"d\"\n{panel}"
        );
        let mut c: Catalogue = toml::from_str(&text).unwrap();
        c.figure.remove(0)
    }

    #[test]
    fn an_entry_without_panels_is_a_placeholder_saying_why() {
        let r = entry("").render(&[]).unwrap();
        assert_eq!(r.kind, Kind::Placeholder);
        assert!(r.caption.contains("Not regenerated here: w") && r.svg.contains("<svg"));
    }

    #[test]
    fn bad_panels_are_named() {
        let e = entry("[[figure.panel]]\nkind = \"teapot\"\n");
        let err = e.render(&[]).err().unwrap();
        assert!(
            err.contains("teapot") && err.contains("Figure 9.9"),
            "{err}"
        );
        let e = entry("[[figure.panel]]\nkind = \"dsa_kernel\"\nkappa = 0.6\n");
        assert_eq!(e.kernel_kappas(), [Some(0.6)]);
        assert!(e.render(&[]).err().unwrap().contains("no curve"));
    }

    /// The project's own catalogue.
    fn thesis_catalogue() -> Catalogue {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../data/thesis/placeholders.toml"
        );
        toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
    }

    #[test]
    fn every_drawn_schematic_prints_its_text_readably_without_overlaps() {
        let kernel = |kappa: f64| KernelCurve {
            kappa,
            t: vec![0.0, 1.0, 2.0],
            force: vec![0.0, 1.0, 0.5],
            t0: 1.0,
        };
        let mut drawn = 0;
        for e in thesis_catalogue()
            .figure
            .iter()
            .filter(|e| !e.panel.is_empty())
        {
            let kernels: Vec<KernelCurve> = e
                .kernel_kappas()
                .iter()
                .map(|k| kernel(k.unwrap_or(0.5)))
                .collect();
            let r = e.render(&kernels).unwrap();
            let pt = crate::style::smallest_printed_text(&r.svg).unwrap();
            assert!(
                pt >= crate::style::MIN_TEXT_PT,
                "{} prints text at {pt:.1} pt",
                e.number
            );
            assert!(
                !r.svg.contains("_{"),
                "{}: markup left in the SVG",
                e.number
            );
            for p in e.panel.iter().filter(|p| p.kind == "blocks") {
                let overlaps = block_diagram(p).unwrap().draw().unwrap().overlaps();
                assert!(
                    overlaps.is_empty(),
                    "{} {}: {overlaps:#?}",
                    e.number,
                    p.title
                );
            }
            drawn += 1;
        }
        assert!(drawn >= 8, "only {drawn} schematics in the catalogue");
    }

    #[test]
    fn a_kernel_panel_plots_the_given_curve() {
        let e = entry("[[figure.panel]]\nkind = \"dsa_kernel\"\nkappa = 0.5\n");
        let k = KernelCurve {
            kappa: 0.5,
            t: vec![0.0, 1.0, 2.0],
            force: vec![0.0, 1.0, 0.8],
            t0: 1.0,
        };
        let r = e.render(&[k]).unwrap();
        assert_eq!(r.kind, Kind::Schematic);
        assert_eq!(
            r.numbers[1],
            ("force_over_fa".to_string(), vec![0.0, 1.0, 0.8])
        );
    }
}
