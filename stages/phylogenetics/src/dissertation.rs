//! The dissertation's analysis (§4.2, App. D.1.1) in one call, returning every
//! number the figures (4.1c, 4.1d, D.1–D.3), tables (node posteriors ≈ Table S2,
//! model comparison) and headline metrics need.
//!
//! Defaults follow the text: ER model, flat root, states `sync`/`async`
//! (+ `wingless` in the three-state codings); the origin of asynchrony is the
//! MRCA of Thysanoptera + Hemiptera + Psocodea + Holometabola ("Node 200" of the
//! species tree; the Eumetabola crown, label `105` in the Misof order tree); the
//! lineage procedure runs from there to Lepidoptera.
use crate::asr::{JointReconstruction, Marginals, internal_marginals};
use crate::compare::{ComparisonRow, ModelSpec, compare_models};
use crate::constraints::{LineageOptions, LineageResult, lineage_constraint_product};
use crate::mk::{MkFit, ModelKind, Problem, RateModel, RootPrior};
use crate::simmap::{SimmapOptions, SimmapSummary, stochastic_map};
use crate::states::{CharacterData, TipStateTable, code_tips, read_tip_states};
use crate::tree::{Tree, parse_newick};
use crate::{PhyloError, Result};
use serde::Serialize;

/// Tips whose MRCA is the origin of asynchrony in the text.
pub const ORIGIN_TIPS: [&str; 5] = [
    "Thysanoptera",
    "Hemiptera",
    "Psocodea",
    "Hymenoptera",
    "Diptera",
];
/// Tips of the Lepidoptera clade (one tip in the order-level tree).
pub const TARGET_TIPS: [&str; 1] = ["Lepidoptera"];

/// Inputs: the tree and named codings (tip-state CSV texts); the first coding is
/// the primary one.
#[derive(Debug, Clone)]
pub struct Inputs<'a> {
    pub tree_text: &'a str,
    pub codings: Vec<(String, &'a str)>,
    pub origin_tips: Vec<String>,
    pub target_tips: Vec<String>,
    pub n_sims: usize,
    pub seed: u64,
    /// Models of the comparison table (default [`ModelSpec::standard_set`]).
    pub models: Vec<ModelSpec>,
}

impl<'a> Inputs<'a> {
    pub fn new(tree_text: &'a str, codings: Vec<(String, &'a str)>) -> Inputs<'a> {
        Inputs {
            tree_text,
            codings,
            origin_tips: ORIGIN_TIPS.iter().map(|s| s.to_string()).collect(),
            target_tips: TARGET_TIPS.iter().map(|s| s.to_string()).collect(),
            n_sims: 1000,
            seed: 20231213,
            models: ModelSpec::standard_set(),
        }
    }
}

/// One node (tip or internal) for drawing and for the posterior table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NodeRow {
    /// ape number.
    pub node: usize,
    pub parent: Option<usize>,
    pub is_tip: bool,
    pub label: Option<String>,
    pub tips: Vec<String>,
    pub branch_length: f64,
    pub depth: f64,
    /// Height minus depth (Myr before present for the dated tree).
    pub age: f64,
    /// Tip-state cell as coded (tips only).
    pub coded_state: Option<String>,
    /// Marginal probabilities (primary coding, ER), in `states` order.
    pub probs: Vec<f64>,
    /// Joint (Pupko) reconstruction.
    pub joint_state: String,
}

/// Results for one coding under one model, for the sensitivity table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sensitivity {
    pub coding: String,
    pub model: String,
    pub states: Vec<String>,
    pub log_likelihood: f64,
    pub aic: f64,
    /// Marginals at the origin node.
    pub origin_probs: Vec<f64>,
    /// P(async) at the origin node.
    pub origin_p_async: f64,
    /// The §D.1.1 lineage product (refit, cumulative constraints).
    pub lineage_product: f64,
    pub internal_nodes: Vec<crate::asr::NodeMarginal>,
}

/// Headline numbers for the scorecard.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Headline {
    /// Stochastic mapping (ER, primary): P(root sync and exactly one sync→async change).
    pub p_single_origin: f64,
    /// P(exactly one sync→async change, whatever the root state), ER.
    pub p_exactly_one_gain: f64,
    /// Root-state frequency of `sync` in the ER and ARD mappings.
    pub p_root_sync: f64,
    pub p_root_sync_ard: f64,
    /// Mean age of that single origin (Myr).
    pub single_origin_mean_age: Option<f64>,
    /// The branch most often carrying it (ape number of its lower node) and its share.
    pub single_origin_modal_node: Option<usize>,
    pub single_origin_modal_fraction: f64,
    /// The same single-origin probability under the ARD model (primary coding),
    /// the text's best-fit model ("100 % single asynchronous origin").
    pub p_single_origin_ard: f64,
    pub single_origin_ard_modal_node: Option<usize>,
    pub single_origin_ard_mean_age: Option<f64>,
    /// ER marginal P(async) at the origin node (Eumetabola crown) — cf. the text's 86 %.
    pub origin_p_async: f64,
    pub origin_node: usize,
    pub origin_age: f64,
    /// §D.1.1 product: probability that Lepidoptera descend from synchronous
    /// ancestors all along the path (refit after each constraint, cumulative).
    pub lepidoptera_sync_product: f64,
    /// The same at fixed ML rates (= exact joint posterior of the path).
    pub lepidoptera_sync_joint_fixed_rates: f64,
    /// Best model by AIC within the primary coding.
    pub best_model_primary: String,
}

/// Everything produced.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Analysis {
    pub tree_newick: String,
    pub n_tips: usize,
    pub states: Vec<String>,
    pub primary_coding: String,
    pub nodes: Vec<NodeRow>,
    pub main_fit: MkFit,
    pub origin_node: usize,
    pub origin_tips: Vec<String>,
    pub lineage: LineageResult,
    pub lineage_fixed_rates: LineageResult,
    pub comparison: Vec<ComparisonRow>,
    pub sensitivity: Vec<Sensitivity>,
    pub simmap: SimmapSummary,
    /// Stochastic mapping under the ARD fit of the primary coding.
    pub simmap_ard: SimmapSummary,
    pub ard_fit: MkFit,
    pub headline: Headline,
    pub notes: Vec<String>,
}

/// State order for a coding: `sync`, `async`, then any others sorted.
pub fn state_order(tree: &Tree, csv: &str) -> Result<Vec<String>> {
    let table = read_tip_states(csv)?;
    let all = code_tips(tree, &table, None)?.states;
    let mut out = vec!["sync".to_string(), "async".to_string()];
    if !all.iter().any(|s| s == "sync") || !all.iter().any(|s| s == "async") {
        return Err(PhyloError::States(
            "the dissertation analysis needs states `sync` and `async`".into(),
        ));
    }
    out.extend(all.into_iter().filter(|s| s != "sync" && s != "async"));
    Ok(out)
}

fn coded(tree: &Tree, csv: &str) -> Result<CharacterData> {
    let order = state_order(tree, csv)?;
    code_tips(tree, &read_tip_states(csv)?, Some(&order))
}

/// Run the whole analysis.
pub fn analyse(inp: &Inputs) -> Result<Analysis> {
    let tree = parse_newick(inp.tree_text)?;
    if inp.codings.is_empty() {
        return Err(PhyloError::States("no coding given".into()));
    }
    let origin = tree.mrca(&inp.origin_tips)?;
    let target = if inp.target_tips.len() == 1 {
        tree.tip(&inp.target_tips[0])?
    } else {
        tree.mrca(&inp.target_tips)?
    };
    let prior = RootPrior::Equal;
    let codings: Vec<(String, CharacterData)> = inp
        .codings
        .iter()
        .map(|(n, c)| Ok((n.clone(), coded(&tree, c)?)))
        .collect::<Result<_>>()?;
    let (pname, pdata) = &codings[0];
    let table = read_tip_states(inp.codings[0].1)?;
    let problem = Problem::new(&tree, pdata.states.clone(), &pdata.tip_liks, &[])?;
    let er = RateModel::new(ModelKind::ER, pdata.k());
    let main_fit = problem.fit(&er, &prior)?;
    let q = main_fit.q_flat();
    let marg = problem.marginals(&q, &prior);
    let joint: JointReconstruction = problem.joint(&q, &prior);
    let nodes = node_rows(&tree, &table, &marg, &joint);
    let lineage = lineage_constraint_product(
        &problem,
        &er,
        &prior,
        origin,
        target,
        0,
        LineageOptions::default(),
    )?;
    let lineage_fixed_rates = lineage_constraint_product(
        &problem,
        &er,
        &prior,
        origin,
        target,
        0,
        LineageOptions {
            refit: false,
            accumulate: true,
        },
    )?;
    let comparison = compare_models(&tree, &codings, &inp.models, &prior, Some(origin))?;
    let sensitivity = sensitivity(&tree, &codings, &prior, origin, target)?;
    let simmap = stochastic_map(&problem, &q, &prior, &simmap_options(inp))?;
    let ard = RateModel::new(ModelKind::ARD, pdata.k());
    let ard_fit = problem.fit(&ard, &prior)?;
    let simmap_ard = stochastic_map(&problem, &ard_fit.q_flat(), &prior, &simmap_options(inp))?;
    let best_model_primary = comparison
        .iter()
        .filter(|r| &r.coding == pname)
        .min_by(|a, b| a.aic.total_cmp(&b.aic))
        .map(|r| r.model.clone())
        .unwrap_or_default();
    let (depths, height) = (tree.depths(), tree.height());
    let modal = simmap.origin_branches.first();
    let headline = Headline {
        p_single_origin: simmap.p_single_origin,
        p_exactly_one_gain: simmap.p_exactly_one_gain,
        p_root_sync: simmap.root_state[0],
        p_root_sync_ard: simmap_ard.root_state[0],
        single_origin_mean_age: simmap.mean_origin_age,
        single_origin_modal_node: modal.map(|o| o.node),
        single_origin_modal_fraction: modal.map_or(0.0, |o| o.fraction),
        p_single_origin_ard: simmap_ard.p_single_origin,
        single_origin_ard_modal_node: simmap_ard.origin_branches.first().map(|o| o.node),
        single_origin_ard_mean_age: simmap_ard.mean_origin_age,
        origin_p_async: marg.probs[origin][1],
        origin_node: origin + 1,
        origin_age: height - depths[origin],
        lepidoptera_sync_product: lineage.product,
        lepidoptera_sync_joint_fixed_rates: lineage_fixed_rates.joint_at_ml_rates,
        best_model_primary,
    };
    Ok(Analysis {
        tree_newick: tree.to_newick(),
        n_tips: tree.n_tips,
        states: pdata.states.clone(),
        primary_coding: pname.clone(),
        nodes,
        main_fit,
        origin_node: origin + 1,
        origin_tips: tree.tips_below(origin),
        lineage,
        lineage_fixed_rates,
        comparison,
        sensitivity,
        simmap,
        simmap_ard,
        ard_fit,
        headline,
        notes: notes(),
    })
}

/// One row per node in preorder: its place in the tree, the state coded at
/// a tip, the marginal probabilities and the joint reconstruction.
fn node_rows(
    tree: &Tree,
    table: &TipStateTable,
    marg: &Marginals,
    joint: &JointReconstruction,
) -> Vec<NodeRow> {
    let depths = tree.depths();
    let height = tree.height();
    let mut clades = tree.clades();
    tree.preorder()
        .into_iter()
        .map(|v| NodeRow {
            node: v + 1,
            parent: tree.nodes[v].parent.map(|p| p + 1),
            is_tip: tree.is_tip(v),
            label: tree.nodes[v].label.clone(),
            tips: std::mem::take(&mut clades[v]),
            branch_length: tree.nodes[v].length.unwrap_or(0.0),
            depth: depths[v],
            age: height - depths[v],
            coded_state: tree.is_tip(v).then(|| {
                let l = tree.nodes[v].label.clone().unwrap_or_default();
                table
                    .rows
                    .iter()
                    .find(|r| r.tip == l)
                    .map(|r| r.state.clone())
                    .unwrap_or_else(|| "?".into())
            }),
            probs: marg.probs[v].clone(),
            joint_state: joint.state_labels[v].clone(),
        })
        .collect()
}

/// The reconstruction's sensitivity: every coding under ER, SYM (when it
/// differs from ER) and ARD, with the origin's marginals and the lineage
/// product of each.
fn sensitivity(
    tree: &Tree,
    codings: &[(String, CharacterData)],
    prior: &RootPrior,
    origin: usize,
    target: usize,
) -> Result<Vec<Sensitivity>> {
    let mut sensitivity = Vec::new();
    for (name, data) in codings {
        let p = Problem::new(tree, data.states.clone(), &data.tip_liks, &[])?;
        for kind in [ModelKind::ER, ModelKind::SYM, ModelKind::ARD] {
            if kind == ModelKind::SYM && data.k() == 2 {
                continue;
            }
            let model = RateModel::new(kind, data.k());
            let fit = p.fit(&model, prior)?;
            let m = p.marginals(&fit.q_flat(), prior);
            let lin = lineage_constraint_product(
                &p,
                &model,
                prior,
                origin,
                target,
                0,
                LineageOptions::default(),
            )?;
            sensitivity.push(Sensitivity {
                coding: name.clone(),
                model: kind.name().into(),
                states: data.states.clone(),
                log_likelihood: fit.log_likelihood,
                aic: fit.aic,
                origin_probs: m.probs[origin].clone(),
                origin_p_async: m.probs[origin][1],
                lineage_product: lin.product,
                internal_nodes: internal_marginals(tree, &m),
            });
        }
    }
    Ok(sensitivity)
}

/// Stochastic maps of sync → async changes, with the analysis's count and seed.
fn simmap_options(inp: &Inputs) -> SimmapOptions {
    SimmapOptions {
        n_sims: inp.n_sims,
        seed: inp.seed,
        from: 0,
        to: 1,
    }
}

/// What a reader of the reconstruction needs to know about its inputs.
fn notes() -> Vec<String> {
    vec![
        "Tree: order-level Misof et al. (2014) tree with median ages, not the species-level \
         Tong et al. (2015) recalibration of the dissertation; its node numbers (200, 218, 255) \
         do not apply. Node numbers here are ape numbers of this tree."
            .into(),
        "Log-likelihoods: flat root (phytools fitMk convention); ape's ace adds ln k.".into(),
        "AIC rows of different codings are different data sets; ΔAIC and weights are within a coding."
            .into(),
        "Lepidoptera is a single tip here: the lineage path ends at its parent (Trichoptera + Lepidoptera)."
            .into(),
    ]
}
