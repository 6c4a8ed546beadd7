//! Chapter 4 / App. D.1.1: ancestral-state reconstruction of flight-muscle
//! type on the insect-order phylogeny, its sensitivity to model and coding,
//! stochastic character maps, and the constrained-lineage probability for
//! Lepidoptera.

use std::collections::HashMap;

use anyhow::{Context, Result, anyhow};
use serde::{Deserialize, Serialize};
use serde_json::json;
use springwing_figures::{LineChart, Series, SeriesStyle, TreeChart, TreeNode};
use springwing_phylogenetics::claims::{node_in_state, secondarily_in_state, single_origin_likely};
use springwing_phylogenetics::compare::{ModelSpec, compare_models};
use springwing_phylogenetics::constraints::{LineageOptions, lineage_constraint_product};
use springwing_phylogenetics::mk::{ModelKind, Problem, RateModel, RootPrior};
use springwing_phylogenetics::nexus::annotated_nexus;
use springwing_phylogenetics::run::{AsrOptions, run_asr};
use springwing_phylogenetics::simmap::{SimmapOptions, stochastic_map};
use springwing_phylogenetics::states::{CharacterData, code_tips, read_tip_states};
use springwing_phylogenetics::{Tree, parse_newick};

use super::evidence::{self, Finding};
use super::figure::{self, Caption, Source, TableBody};
use crate::rules::{Rule, at_least, at_most, one_of};
use crate::stage::{Ctx, Params, Stage};
use crate::table::Col;

const DATA: &str = "data/phylogeny";
const CITATION: &str = "tree: Misof et al. 2014, order level; tip states: §D.1.1";

/// Where a figure of our reconstruction comes from: the method is ours, only
/// the tree and the tip states are literature.
fn reconstruction(method: String) -> Source {
    Source::Reconstruction {
        method,
        data: "Misof et al. 2014's order-level tree with the tip states of §D.1.1".into(),
    }
}

/// The ER/SYM/ARD marginal reconstruction of `model`.
fn marginal_method(model: &str) -> String {
    format!("{model} Mk model, maximum-likelihood rates, marginal ancestral states")
}
/// Coding variants of data/phylogeny/README.md, for the sensitivity analysis.
const CODINGS: [(&str, &str); 4] = [
    ("two states", "tip_states.csv"),
    (
        "two states, mixed orders ambiguous",
        "tip_states_mixed_ambiguous.csv",
    ),
    ("three states (wingless)", "tip_states_wingless.csv"),
    (
        "three states, mixed orders ambiguous",
        "tip_states_wingless_mixed_ambiguous.csv",
    ),
];

/// The tree, coding and model of the reconstruction (shared by every stage here).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Reconstruction {
    /// Newick file in data/phylogeny/ (the thesis's species-level tree is not available).
    pub tree: String,
    /// Tip-state table in data/phylogeny/ (the primary two-state coding).
    pub states: String,
    /// ER (the thesis's model), SYM or ARD.
    pub model: String,
    /// `equal` (flat root, phytools' default) or `fitzjohn`.
    pub root_prior: String,
    /// Two tips whose MRCA is the putative origin of asynchrony: Thysanoptera +
    /// Hemiptera + Psocodea + Holometabola (§4.2.1).
    pub origin_clade: Vec<String>,
    /// The order whose ancestry the constrained-lineage procedure follows.
    pub lineage_target: String,
    /// Stochastic character maps to simulate.
    pub n_maps: usize,
    /// Include the two-rate-class hidden-rates models in the comparison (slow).
    pub hidden_rates: bool,
}

impl Reconstruction {
    /// Which tree a finding was tested on: the thesis's species-level tree
    /// (Tong et al. 2015) is not available, and a finding on the order-level
    /// stand-in must say so.
    /// Why a finding of the thesis's reconstruction cannot be tested on
    /// this run's tree: the order-level stand-in has neither the thesis's
    /// nodes nor its per-species coding of the mixed orders.
    fn substitute(&self) -> Option<String> {
        (self.tree == Self::default().tree).then(|| {
            "needs the thesis's species-level tree (Tong et al. 2015) and its per-species coding of Hemiptera, Psocodea and Hymenoptera; tested here on the order-level stand-in".into()
        })
    }

    /// What a caption says of the tree: the stand-in's note, or its file.
    fn tree_vars(&self) -> serde_json::Value {
        json!({ "stand_in": self.substitute().is_some(), "file": self.tree })
    }

    fn on_tree(&self) -> String {
        if self.tree == Self::default().tree {
            "order-level Misof et al. 2014 tree, not the thesis's species-level tree".into()
        } else {
            format!("tree {}", self.tree)
        }
    }
}

impl Default for Reconstruction {
    fn default() -> Self {
        Self {
            tree: "misof_2014_fig1_insecta_orders_dated.nwk".into(),
            states: "tip_states.csv".into(),
            model: "ER".into(),
            root_prior: "equal".into(),
            origin_clade: vec!["Thysanoptera".into(), "Lepidoptera".into()],
            lineage_target: "Lepidoptera".into(),
            n_maps: 10_000,
            hidden_rates: true,
        }
    }
}

impl Params for Reconstruction {
    fn check(&self) -> Rule {
        one_of("model", &self.model, &["ER", "SYM", "ARD"])?;
        one_of("root_prior", &self.root_prior, &["equal", "fitzjohn"])?;
        at_least("origin_clade", self.origin_clade.len(), 2)?;
        at_most("n_maps", self.n_maps, 1_000_000)
    }
}

/// The inputs read and parsed once per stage.
struct Inputs {
    tree_text: String,
    tree: Tree,
    states_csv: String,
    data: CharacterData,
    prior: RootPrior,
    model: ModelKind,
}

impl Reconstruction {
    fn load(&self, ctx: &Ctx) -> Result<Inputs> {
        let dir = ctx.path(DATA)?;
        let read = |f: &str| {
            std::fs::read_to_string(dir.join(f)).with_context(|| format!("reading {DATA}/{f}"))
        };
        let tree_text = read(&self.tree)?;
        let tree = parse_newick(&tree_text).with_context(|| format!("{DATA}/{}", self.tree))?;
        let states_csv = read(&self.states)?;
        let data = code_tips(&tree, &read_tip_states(&states_csv)?, None)
            .with_context(|| format!("{DATA}/{}", self.states))?;
        let prior = match self.root_prior.as_str() {
            "equal" => RootPrior::Equal,
            "fitzjohn" => RootPrior::FitzJohn,
            other => {
                return Err(anyhow!(
                    "root_prior `{other}`: expected `equal` or `fitzjohn`"
                ));
            }
        };
        Ok(Inputs {
            tree_text,
            tree,
            states_csv,
            data,
            prior,
            model: ModelKind::parse(&self.model)?,
        })
    }
}

fn state_index(data: &CharacterData, label: &str) -> Result<usize> {
    Ok(data.state_index(label)?)
}

fn phylo_stage(name: &str, run: fn(&Ctx, &Reconstruction) -> Result<()>) -> Stage {
    Stage::new(name, file!(), run)
        .section("asr")
        .path(DATA, &[".nwk", ".csv"])
}

// ---------------------------------------------------------------------------
// The main reconstruction and its tree figures.

pub fn asr() -> Stage {
    phylo_stage("asr", run_asr_stage)
        .outputs(&["asr.json", "asr.nex"])
        // for FigTree, treeio/ggtree and ape's read.nexus
        .export("asr.nex", "asr.nex")
}

fn run_asr_stage(ctx: &Ctx, p: &Reconstruction) -> Result<()> {
    let inp = p.load(ctx)?;
    let mut opts = AsrOptions::new(inp.model);
    opts.root_prior = inp.prior.clone();
    let result = run_asr(&inp.tree_text, &inp.states_csv, &opts)?;
    let origin = inp.tree.mrca(&p.origin_clade)? + 1;
    let ai = state_index(&inp.data, "async")?;
    let node = result
        .nodes
        .iter()
        .find(|n| n.node == origin)
        .ok_or_else(|| anyhow!("origin node {origin} missing"))?;
    ctx.metric("p_async_origin_crown", node.probs[ai])?;
    // §4.2.1: "407 million years ago" on the thesis's tree (median ages here).
    let depth = inp.tree.depths()[origin - 1];
    ctx.metric("origin_age_myr", inp.tree.height() - depth)?;
    ctx.metric("log_likelihood", result.fit.log_likelihood)?;
    ctx.metric("aic", result.fit.aic)?;
    std::fs::write(
        ctx.output("asr.json")?,
        serde_json::to_string_pretty(&result)?,
    )?;
    std::fs::write(
        ctx.output("asr.nex")?,
        annotated_nexus(&inp.tree, &result, &inp.data),
    )?;
    Ok(())
}

/// Node probabilities read back from `asr.json`, by ape number.
fn node_probs(ctx: &Ctx) -> Result<HashMap<usize, Vec<f64>>> {
    #[derive(Deserialize)]
    struct View {
        nodes: Vec<NodeView>,
    }
    #[derive(Deserialize)]
    struct NodeView {
        node: usize,
        probs: Vec<f64>,
    }
    let v: View = serde_json::from_slice(&std::fs::read(ctx.input("asr", "asr.json")?)?)?;
    Ok(v.nodes.into_iter().map(|n| (n.node, n.probs)).collect())
}

fn state_name(s: &str) -> String {
    match s {
        "sync" => "synchronous".into(),
        "async" => "asynchronous".into(),
        other => other.into(),
    }
}

#[derive(Clone, Copy)]
struct TreeStyle {
    pies: bool,
    node_numbers: bool,
    mark_origin: bool,
}

fn tree_figure(
    ctx: &Ctx,
    p: &Reconstruction,
    number: &str,
    title: &str,
    caption: Caption,
    style: TreeStyle,
) -> Result<()> {
    let inp = p.load(ctx)?;
    let probs = node_probs(ctx)?;
    let tree = &inp.tree;
    let nodes: Vec<TreeNode> = (0..tree.nodes.len())
        .map(|v| {
            let n = &tree.nodes[v];
            let pie = if tree.is_tip(v) {
                let l = &inp.data.tip_liks[v];
                let s: f64 = l.iter().sum();
                Some(l.iter().map(|x| x / s).collect())
            } else if style.pies {
                probs.get(&(v + 1)).cloned()
            } else {
                None
            };
            let label = match (tree.is_tip(v), style.node_numbers) {
                (true, _) => n.label.clone().unwrap_or_default(),
                (false, true) => (v + 1).to_string(),
                (false, false) => String::new(),
            };
            TreeNode {
                parent: n.parent,
                length: n.length.unwrap_or(0.0),
                label,
                probs: pie,
            }
        })
        .collect();
    let origin = tree.mrca(&p.origin_clade)?;
    let chart = TreeChart {
        nodes,
        state_labels: inp.data.states.iter().map(|s| state_name(s)).collect(),
        x_label: "million years before present".into(),
        show_internal_labels: style.node_numbers,
        marked: if style.mark_origin {
            vec![(origin, "origin of asynchrony".into())]
        } else {
            vec![]
        },
    };
    let svg = chart.to_svg().map_err(anyhow::Error::msg)?;
    let ai = state_index(&inp.data, "async")?;
    let internal = tree.internal_nodes();
    figure::publish(
        ctx,
        number,
        title,
        caption,
        if style.pies {
            reconstruction(marginal_method(&p.model))
        } else {
            Source::Literature {
                citation: CITATION.into(),
            }
        },
        &svg,
        vec![
            Col::i64("ape_node", internal.iter().map(|&v| v as i64 + 1).collect()),
            Col::str(
                "tips",
                internal
                    .iter()
                    .map(|&v| tree.tips_below(v).join(" "))
                    .collect(),
            ),
            Col::f64(
                "p_async",
                internal
                    .iter()
                    .map(|&v| probs.get(&(v + 1)).map_or(f64::NAN, |p| p[ai]))
                    .collect(),
            ),
        ],
    )
}

pub fn fig4_1c() -> Stage {
    phylo_stage("fig4_1c", run_fig4_1c)
        .input("asr", "asr.json")
        .outputs(&[figure::OUTPUTS.as_slice(), &[evidence::FINDINGS]].concat())
}

fn run_fig4_1c(ctx: &Ctx, p: &Reconstruction) -> Result<()> {
    let inp = p.load(ctx)?;
    let origin = inp.tree.mrca(&p.origin_clade)? + 1;
    let p_async = node_probs(ctx)?
        .get(&origin)
        .ok_or_else(|| anyhow!("origin node {origin} missing from asr.json"))?
        [state_index(&inp.data, "async")?];
    let (holds, detail) = node_in_state(p_async, "async");
    let finding = Finding::new(
            "Figure 4.1c",
            "The ancestor of Thysanoptera, Hemiptera, Psocodea and the holometabolous insects (Node 200) had asynchronous flight muscle (86 % likelihood)",
            "§4.2.1",
            holds,
            format!(
                "{detail} (node {origin} of this tree, {} model; {})",
                p.model,
                p.on_tree()
            ),
        ).untestable(p.substitute());
    evidence::write_findings(ctx, std::slice::from_ref(&finding))?;
    tree_figure(
        ctx,
        p,
        "Figure 4.1c",
        "Ancestral states of flight-muscle type",
        Caption::template(json!({
            "model": p.model, "p_async": p_async, "finding": finding, "tree": p.tree_vars(),
        })),
        TreeStyle {
            pies: true,
            node_numbers: false,
            mark_origin: true,
        },
    )
}

pub fn fig_d1() -> Stage {
    phylo_stage("figD_1", |ctx, p| {
        tree_figure(
            ctx,
            p,
            "Figure D.1",
            "The insect-wide phylogeny",
            Caption::template(json!({ "tree": p.tree_vars() })),
            TreeStyle {
                pies: false,
                node_numbers: false,
                mark_origin: false,
            },
        )
    })
    .input("asr", "asr.json")
    .outputs(&figure::OUTPUTS)
}

pub fn fig_d2() -> Stage {
    phylo_stage("figD_2", |ctx, p| {
        tree_figure(
            ctx,
            p,
            "Figure D.2",
            "The phylogeny with node numbers",
            Caption::template(json!({ "tree": p.tree_vars() })),
            TreeStyle {
                pies: false,
                node_numbers: true,
                mark_origin: false,
            },
        )
    })
    .input("asr", "asr.json")
    .outputs(&figure::OUTPUTS)
}

pub fn fig_d3() -> Stage {
    phylo_stage("figD_3", |ctx, p| {
        tree_figure(
            ctx,
            p,
            "Figure D.3",
            "Posterior probability of muscle type at each ancestral node",
            Caption::template(json!({ "tree": p.tree_vars() })),
            TreeStyle {
                pies: true,
                node_numbers: true,
                mark_origin: false,
            },
        )
    })
    .input("asr", "asr.json")
    .outputs(&figure::OUTPUTS)
}

/// Supplementary Table S2: node posteriors.
pub fn table_s2() -> Stage {
    phylo_stage("tableS2", |ctx, p| {
        let inp = p.load(ctx)?;
        let probs = node_probs(ctx)?;
        let internal = inp.tree.internal_nodes();
        let mut header = vec!["node".to_string(), "tips below".to_string()];
        header.extend(inp.data.states.iter().map(|s| format!("P({s})")));
        let rows = internal
            .iter()
            .map(|&v| {
                let mut row = vec![(v + 1).to_string(), inp.tree.tips_below(v).join(", ")];
                row.extend(probs[&(v + 1)].iter().map(|x| format!("{x:.4}")));
                row
            })
            .collect();
        let mut cols = vec![
            Col::i64("ape_node", internal.iter().map(|&v| v as i64 + 1).collect()),
            Col::str(
                "tips",
                internal
                    .iter()
                    .map(|&v| inp.tree.tips_below(v).join(" "))
                    .collect(),
            ),
        ];
        for (i, s) in inp.data.states.iter().enumerate() {
            cols.push(Col::f64(
                format!("p_{s}"),
                internal.iter().map(|&v| probs[&(v + 1)][i]).collect(),
            ));
        }
        figure::publish_table(
            ctx,
            "Table S2",
            "Ancestral-state posterior probabilities per node",
            Caption::template(json!({ "model": p.model, "tree": p.tree_vars() })),
            reconstruction(marginal_method(&p.model)),
            &TableBody { header, rows },
            cols,
        )
    })
    .input("asr", "asr.json")
    .outputs(&figure::TABLE_OUTPUTS)
}

// ---------------------------------------------------------------------------
// Sensitivity: models × codings, compared by AIC.

pub fn asr_models() -> Stage {
    phylo_stage("asr_models", run_models).outputs(&figure::TABLE_OUTPUTS)
}

fn run_models(ctx: &Ctx, p: &Reconstruction) -> Result<()> {
    let inp = p.load(ctx)?;
    let dir = ctx.path(DATA)?;
    let mut codings = Vec::new();
    for (name, file) in CODINGS {
        let csv = std::fs::read_to_string(dir.join(file))
            .with_context(|| format!("reading {DATA}/{file}"))?;
        codings.push((
            name.to_string(),
            code_tips(&inp.tree, &read_tip_states(&csv)?, None)?,
        ));
    }
    let origin = inp.tree.mrca(&p.origin_clade)?;
    let models: Vec<ModelSpec> = ModelSpec::standard_set()
        .into_iter()
        .filter(|m| p.hidden_rates || matches!(m, ModelSpec::Mk(_)))
        .collect();
    let rows = compare_models(&inp.tree, &codings, &models, &inp.prior, Some(origin))?;
    let header = [
        "coding",
        "model",
        "parameters",
        "log L",
        "AIC",
        "ΔAIC",
        "Akaike weight",
        "P(async) at origin",
    ]
    .map(String::from)
    .to_vec();
    let p_async = |r: &springwing_phylogenetics::compare::ComparisonRow| {
        let i = r.states.iter().position(|s| s == "async");
        match (i, &r.focus_probs) {
            (Some(i), Some(fp)) if i < fp.len() => fp[i],
            _ => f64::NAN,
        }
    };
    for r in rows.iter().filter(|r| r.delta_aic == 0.0) {
        ctx.metric(&format!("best model ({})", r.coding), r.model.clone())?;
    }
    // §4.2.2: the best-fit model (all rates different, wingless ambiguous) "gives 100 %".
    for r in &rows {
        ctx.metric(
            &format!("p_async_origin {} ({})", r.model, r.coding),
            p_async(r),
        )?;
    }
    let body = TableBody {
        header,
        rows: rows
            .iter()
            .map(|r| {
                vec![
                    r.coding.clone(),
                    r.model.clone(),
                    r.n_params.to_string(),
                    format!("{:.3}", r.log_likelihood),
                    format!("{:.2}", r.aic),
                    format!("{:.2}", r.delta_aic),
                    format!("{:.3}", r.akaike_weight),
                    format!("{:.3}", p_async(r)),
                ]
            })
            .collect(),
    };
    figure::publish_table(
        ctx,
        "Table S-IIA",
        "Model comparison of the ancestral-state reconstruction",
        Caption::template(json!({})),
        reconstruction(
            "Mk and hidden-rates models fitted by maximum likelihood, compared by AIC".into(),
        ),
        &body,
        vec![
            Col::str("coding", rows.iter().map(|r| r.coding.clone()).collect()),
            Col::str("model", rows.iter().map(|r| r.model.clone()).collect()),
            Col::i64("n_params", rows.iter().map(|r| r.n_params as i64).collect()),
            Col::f64(
                "log_likelihood",
                rows.iter().map(|r| r.log_likelihood).collect(),
            ),
            Col::f64("aic", rows.iter().map(|r| r.aic).collect()),
            Col::f64("delta_aic", rows.iter().map(|r| r.delta_aic).collect()),
            Col::f64("p_async_origin", rows.iter().map(p_async).collect()),
        ],
    )
}

// ---------------------------------------------------------------------------
// Stochastic character maps: how many origins of asynchrony?

pub fn asr_stochastic_map() -> Stage {
    phylo_stage("asr_stochastic_map", run_simmap)
        .seeded()
        .outputs(&[figure::OUTPUTS.as_slice(), &[evidence::FINDINGS]].concat())
}

fn run_simmap(ctx: &Ctx, p: &Reconstruction) -> Result<()> {
    let inp = p.load(ctx)?;
    let problem = Problem::new(&inp.tree, inp.data.states.clone(), &inp.data.tip_liks, &[])?;
    let model = RateModel::new(inp.model, inp.data.k());
    let fit = problem.fit(&model, &inp.prior)?;
    let opts = SimmapOptions {
        n_sims: p.n_maps,
        seed: ctx.seed()?,
        from: state_index(&inp.data, "sync")?,
        to: state_index(&inp.data, "async")?,
    };
    let summary = stochastic_map(&problem, &fit.q_flat(), &inp.prior, &opts)?;
    ctx.metric("p_single_origin", summary.p_single_origin)?;
    if let Some(age) = summary.mean_origin_age {
        ctx.metric("mean_origin_age_myr", age)?;
    }
    let gains = summary
        .counts
        .iter()
        .find(|c| c.from == "sync" && c.to == "async")
        .ok_or_else(|| anyhow!("no sync→async counts"))?;
    let losses = summary
        .counts
        .iter()
        .find(|c| c.from == "async" && c.to == "sync")
        .ok_or_else(|| anyhow!("no async→sync counts"))?;
    ctx.metric("mean_gains", gains.mean)?;
    ctx.metric("mean_losses", losses.mean)?;
    let series =
        |label: &str, c: &springwing_phylogenetics::simmap::CountDistribution, colour| Series {
            label: label.into(),
            x: c.histogram.iter().map(|h| h.0 as f64).collect(),
            y: c.histogram.iter().map(|h| h.1).collect(),
            style: SeriesStyle::Points,
            colour: Some(colour),
        };
    let chart = LineChart {
        x_label: "number of transitions on the tree".into(),
        y_label: "fraction of stochastic maps".into(),
        series: vec![
            series("synchronous → asynchronous", gains, 1),
            series("asynchronous → synchronous", losses, 0),
        ],
        legend: true,
        ..Default::default()
    };
    let svg = chart.to_svg().map_err(anyhow::Error::msg)?;
    let origin = inp.tree.mrca(&p.origin_clade)? + 1;
    let (holds, detail) = single_origin_likely(&summary, origin);
    let finding = Finding::new(
        "Figure 4.1c",
        "Phylogenetic comparative analysis of insect wingbeat actuation reveals a likely single origin of asynchronous flight muscle",
        "§4.2.1, Fig 4.1",
        holds,
        format!("{detail} ({} model; {})", p.model, p.on_tree()),
    )
    .untestable(p.substitute());
    evidence::write_findings(ctx, std::slice::from_ref(&finding))?;
    let branch = summary.origin_branches.first();
    figure::publish(
        ctx,
        "Figure 4.1c (maps)",
        "Stochastic character maps: number of origins of asynchrony",
        Caption::template(json!({
            "n_maps": p.n_maps, "model": p.model, "p_single_origin": summary.p_single_origin,
            "branch_tips": branch.map(|b| b.tips.join(", ")),
            "branch_fraction": branch.map(|b| b.fraction),
            "finding": finding,
        })),
        reconstruction(format!(
            "stochastic character maps on the {} Mk model's ML rates",
            p.model
        )),
        &svg,
        vec![
            Col::f64(
                "gains",
                gains.histogram.iter().map(|h| h.0 as f64).collect(),
            ),
            Col::f64("fraction", gains.histogram.iter().map(|h| h.1).collect()),
        ],
    )
}

// ---------------------------------------------------------------------------
// The constrained lineage towards Lepidoptera (Fig 4.1d).

pub fn fig4_1d() -> Stage {
    phylo_stage("fig4_1d", run_lineage)
        .outputs(&[figure::OUTPUTS.as_slice(), &[evidence::FINDINGS]].concat())
}

fn run_lineage(ctx: &Ctx, p: &Reconstruction) -> Result<()> {
    let inp = p.load(ctx)?;
    let problem = Problem::new(&inp.tree, inp.data.states.clone(), &inp.data.tip_liks, &[])?;
    let model = RateModel::new(inp.model, inp.data.k());
    let origin = inp.tree.mrca(&p.origin_clade)?;
    let target = inp.tree.tip(&p.lineage_target)?;
    let sync = state_index(&inp.data, "sync")?;
    let result = lineage_constraint_product(
        &problem,
        &model,
        &inp.prior,
        origin,
        target,
        sync,
        LineageOptions::default(),
    )?;
    ctx.metric("p_lepidoptera_synchronous_ancestry", result.product)?;
    let (secondary, detail) = secondarily_in_state(&result);
    let finding = Finding::new(
        "Figure 4.1d",
        "Lepidoptera (including M. sexta) are most likely secondarily synchronous",
        "§4.2.1, Fig 4.1d",
        secondary,
        format!(
            "{detail} ({} model; the thesis does not print its product; {})",
            p.model,
            p.on_tree()
        ),
    )
    .untestable(p.substitute());
    evidence::write_findings(ctx, std::slice::from_ref(&finding))?;
    let ages: Vec<f64> = result.steps.iter().map(|s| s.age).collect();
    let probs: Vec<f64> = result.steps.iter().map(|s| s.probability).collect();
    let chart = LineChart {
        x_label: "node age (million years before present)".into(),
        y_label: "P(synchronous | earlier nodes constrained)".into(),
        series: vec![Series {
            label: "node on the path".into(),
            x: ages.iter().map(|a| -a).collect(),
            y: probs.clone(),
            style: SeriesStyle::Points,
            colour: Some(0),
        }],
        y_range: Some((0.0, 1.0)),
        ..Default::default()
    };
    let svg = chart.to_svg().map_err(anyhow::Error::msg)?;
    figure::publish(
        ctx,
        "Figure 4.1d",
        "Probability that Lepidoptera descend from synchronous ancestors only",
        Caption::template(json!({
            "target": p.lineage_target, "steps": probs.len(), "product": result.product,
            "secondary": secondary, "finding": finding, "tree": p.tree_vars(),
        })),
        reconstruction(format!(
            "§D.1.1 constrained-lineage procedure on the {} Mk model",
            p.model
        )),
        &svg,
        vec![
            Col::i64(
                "ape_node",
                result.steps.iter().map(|s| s.node as i64).collect(),
            ),
            Col::f64("age_myr", ages),
            Col::f64("p_sync", probs),
        ],
    )
}
