//! The thesis's photo and diagram figures: a drawn schematic where one is
//! feasible (spring-wing models, block diagrams, the Maxwell model, the dSA
//! kernel), otherwise a box saying what the original shows and why it is not
//! regenerated. Every entry lives in `data/thesis/placeholders.toml`; each is
//! its own stage so the report lists it in thesis order.

use anyhow::{Context, Result, bail};
use serde::Deserialize;
use springwing_figures::schematic::{
    Arrangement, BlockDiagram, Edge, Node, Shape, maxwell_svg, placeholder_svg, spring_wing_svg,
};
use springwing_figures::{LineChart, Series, SeriesStyle, panels};

use super::figure::{self, Source};
use crate::stage::{Ctx, NoParams, Stage};
use crate::table::Col;

pub const FILE: &str = "data/thesis/placeholders.toml";

/// Every placeholder stage, in thesis order (each has an entry in [`FILE`]).
pub const STAGES: [&str; 22] = [
    "fig1_1a",
    "fig1_2",
    "fig1_3a",
    "fig1_11",
    "fig2_1a",
    "fig2_1bc",
    "fig2_3",
    "fig2_5a",
    "fig2_7",
    "fig3_1",
    "fig3_2ab",
    "fig3_8",
    "fig3_12ab",
    "fig4_1a",
    "fig4_1b",
    "fig4_2a",
    "fig4_3adg",
    "fig4_4bc",
    "fig_a1",
    "fig_c1",
    "fig_c4",
    "fig_d4",
];

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Catalogue {
    figure: Vec<Entry>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Entry {
    number: String,
    stage: String,
    title: String,
    /// What the original figure shows.
    original: String,
    /// Why (the rest of) it is not regenerated.
    why: String,
    /// For drawn schematics: what we drew (our words, for the caption).
    #[serde(default)]
    drawn: String,
    #[serde(default)]
    panel: Vec<PanelSpec>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PanelSpec {
    /// `blocks`, `spring_wing`, `maxwell` or `dsa_kernel`.
    kind: String,
    #[serde(default)]
    title: String,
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
    kappa: Option<f64>,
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

/// The stage drawing the entry of [`FILE`] whose `stage` is `name`.
pub fn figure(name: &'static str) -> Stage {
    Stage::new(name, file!(), run_figure)
        .path(FILE, &[])
        .outputs(&figure::OUTPUTS)
}

fn load(text: &str) -> Result<Catalogue> {
    toml::from_str(text).map_err(|e| anyhow::anyhow!("{FILE}: {}", e.message()))
}

/// A drawn panel: its SVG and, for plotted curves, the data.
struct Drawn {
    svg: String,
    data: Vec<(String, Vec<f64>)>,
}

fn draw(p: &PanelSpec) -> Result<Drawn> {
    let svg = match p.kind.as_str() {
        "blocks" => {
            let nodes = p
                .nodes
                .iter()
                .map(|n| {
                    let shape = match n.shape.as_deref().unwrap_or("block") {
                        "block" => Shape::Block,
                        "device" => Shape::Device,
                        "junction" => Shape::Junction,
                        "text" => Shape::Text,
                        other => bail!(
                            "node `{}`: unknown shape `{other}` (block, device, junction, text)",
                            n.id
                        ),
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
                .collect::<Result<Vec<_>>>()?;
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
            BlockDiagram {
                nodes,
                edges,
                note: p.note.clone(),
            }
            .to_svg()
            .map_err(anyhow::Error::msg)?
        }
        "spring_wing" => {
            let arr = p
                .arrangements
                .iter()
                .map(|a| match a.as_str() {
                    "parallel" => Ok(Arrangement::Parallel),
                    "series" => Ok(Arrangement::Series),
                    other => bail!("unknown arrangement `{other}` (parallel, series)"),
                })
                .collect::<Result<Vec<_>>>()?;
            if arr.is_empty() {
                bail!("a spring_wing panel needs arrangements");
            }
            spring_wing_svg(&arr, p.damping.as_deref())
        }
        "maxwell" => {
            let b: Vec<(&str, &str, &str)> = p
                .branches
                .iter()
                .map(|[k, e, n]| (k.as_str(), e.as_str(), n.as_str()))
                .collect();
            maxwell_svg(p.parallel.as_deref().unwrap_or("E_o"), &b)
        }
        "dsa_kernel" => return dsa_kernel(p.kappa.context("a dsa_kernel panel needs kappa")?),
        other => bail!("unknown panel kind `{other}` (blocks, spring_wing, maxwell, dsa_kernel)"),
    };
    Ok(Drawn {
        svg,
        data: Vec::new(),
    })
}

/// The reduced dSA kernel g(t) ∝ e^(−r4 t) − e^(−r3 t) (Eq D.2) in units of
/// 1/r3, normalised to its peak, which falls at t0 = ln(1/κ)/(1 − κ) (Eq D.4).
fn dsa_kernel(kappa: f64) -> Result<Drawn> {
    if !(kappa > 0.0 && kappa < 1.0) {
        bail!("kappa = r4/r3 must lie in (0, 1), got {kappa}");
    }
    let g = |t: f64| (-kappa * t).exp() - (-t).exp();
    let t0 = (1.0 / kappa).ln() / (1.0 - kappa);
    let peak = g(t0);
    let ts: Vec<f64> = (0..301).map(|i| 8.0 * i as f64 / 300.0).collect();
    let gs: Vec<f64> = ts.iter().map(|&t| g(t) / peak).collect();
    let chart = LineChart {
        x_label: "time after the stretch × r3".into(),
        y_label: "delayed force / F_a".into(),
        series: vec![
            Series {
                label: format!("exp(−r₄t) − exp(−r₃t), κ = r₄/r₃ = {kappa}"),
                x: ts.clone(),
                y: gs.clone(),
                style: SeriesStyle::Line,
                colour: Some(1),
            },
            Series {
                label: format!("peak F_a at r3·t0 = ln(1/κ)/(1 − κ) = {t0:.3}"),
                x: vec![t0, t0],
                y: vec![0.0, 1.0],
                style: SeriesStyle::Dashed,
                colour: Some(7),
            },
        ],
        y_range: Some((0.0, 1.1)),
        legend: true,
        ..Default::default()
    };
    Ok(Drawn {
        svg: chart.to_svg().map_err(anyhow::Error::msg)?,
        data: vec![("r3_t".into(), ts), ("force_over_fa".into(), gs)],
    })
}

/// The figure of one entry: SVG, caption, source and data.
fn render(e: &Entry) -> Result<(String, String, Source, Vec<Col>)> {
    let mut cols = vec![
        Col::str("number", vec![e.number.clone()]),
        Col::str("title", vec![e.title.clone()]),
        Col::str("original", vec![e.original.clone()]),
        Col::str("not_regenerated", vec![e.why.clone()]),
    ];
    if e.panel.is_empty() {
        let caption = format!(
            "{}. Not regenerated here: {} The original shows {}",
            e.title, e.why, e.original
        );
        return Ok((
            placeholder_svg(&e.number, &e.original, &e.why),
            caption,
            Source::Placeholder {
                original: e.original.clone(),
            },
            cols,
        ));
    }
    let drawn: Vec<Drawn> = e
        .panel
        .iter()
        .map(draw)
        .collect::<Result<_>>()
        .with_context(|| format!("{FILE}: {}", e.number))?;
    let svg = if drawn.len() == 1 {
        drawn[0].svg.clone()
    } else {
        let labelled: Vec<(String, String)> = e
            .panel
            .iter()
            .zip(&drawn)
            .map(|(p, d)| (p.title.clone(), d.svg.clone()))
            .collect();
        panels::grid(&labelled, 1).map_err(anyhow::Error::msg)?
    };
    for d in drawn {
        for (k, v) in d.data {
            cols.push(Col::f64(k, v));
        }
    }
    if cols.iter().any(|c| matches!(c, Col::F64(..))) {
        // Curves and one-row descriptions cannot share a table.
        cols.retain(|c| matches!(c, Col::F64(..)));
    }
    let caption = format!(
        "{}. Schematic drawn from the thesis's description: {} Not reproduced: {}",
        e.title, e.drawn, e.why
    );
    Ok((svg, caption, Source::Schematic, cols))
}

fn run_figure(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let text =
        std::fs::read_to_string(ctx.path(FILE)?).with_context(|| format!("reading {FILE}"))?;
    let cat = load(&text)?;
    let e = cat
        .figure
        .iter()
        .find(|e| e.stage == ctx.stage)
        .with_context(|| format!("{FILE} has no entry with stage = \"{}\"", ctx.stage))?;
    let (svg, caption, source, cols) = render(e)?;
    figure::publish(ctx, &e.number, &e.title, &caption, source, &svg, cols)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn catalogue() -> Catalogue {
        load(include_str!("../../../data/thesis/placeholders.toml")).unwrap()
    }

    #[test]
    fn every_entry_has_a_stage_and_every_stage_an_entry() {
        let cat = catalogue();
        let listed: Vec<&str> = cat.figure.iter().map(|e| e.stage.as_str()).collect();
        assert_eq!(
            listed, STAGES,
            "placeholders.toml and STAGES disagree (order included)"
        );
        for e in &cat.figure {
            assert!(e.number.starts_with("Figure "), "{}", e.number);
            assert!(
                !e.original.is_empty() && !e.why.is_empty(),
                "{} lacks original/why",
                e.number
            );
            assert!(
                e.panel.is_empty() || !e.drawn.is_empty(),
                "{}: a schematic says what was drawn",
                e.number
            );
        }
    }

    #[test]
    fn every_entry_renders() {
        for e in &catalogue().figure {
            let (svg, caption, source, cols) =
                render(e).unwrap_or_else(|err| panic!("{}: {err:#}", e.number));
            assert!(svg.contains("<svg"), "{}", e.number);
            assert!(!cols.is_empty());
            match source {
                Source::Placeholder { original } => {
                    assert_eq!(original, e.original);
                    assert!(caption.contains(&e.why));
                }
                Source::Schematic => assert!(!e.panel.is_empty()),
                other => panic!("{}: unexpected source {other:?}", e.number),
            }
        }
    }

    #[test]
    fn kernel_peaks_at_t0() {
        let d = dsa_kernel(0.62).unwrap();
        let (t, g) = (&d.data[0].1, &d.data[1].1);
        let i = (0..g.len()).max_by(|&a, &b| g[a].total_cmp(&g[b])).unwrap();
        // Eq D.5: t0 = 1.258 / r3 for κ = 0.62.
        assert!((t[i] - 1.258).abs() < 8.0 / 300.0, "{}", t[i]);
        assert!(g.iter().all(|v| *v <= 1.0 + 1e-12));
        assert!(dsa_kernel(1.2).is_err());
    }

    #[test]
    fn bad_entries_are_named() {
        let bad = "[[figure]]\nnumber = \"Figure 9.9\"\nstage = \"x\"\ntitle = \"t\"\noriginal = \"o\"\nwhy = \"w\"\ndrawn = \"d\"\n[[figure.panel]]\nkind = \"teapot\"\n";
        let cat = load(bad).unwrap();
        let err = format!("{:#}", render(&cat.figure[0]).unwrap_err());
        assert!(
            err.contains("teapot") && err.contains("Figure 9.9"),
            "{err}"
        );
        assert!(load("[[figure]]\nnumber = 1\n").is_err());
    }
}
