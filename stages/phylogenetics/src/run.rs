//! One-call entry point for `springwing asr TREE.nwk STATES.csv --model M
//! [--fix TIPSET=STATE] [--json]`, and its plain-text formatter.
use crate::asr::{JointReconstruction, NodeMarginal, internal_marginals};
use crate::mk::{MkFit, ModelKind, Problem, RateModel, RootPrior};
use crate::states::{code_tips, read_tip_states};
use crate::tree::{NodeId, Tree, parse_newick};
use crate::{PhyloError, Result};
use serde::{Deserialize, Serialize};
use std::fmt::Write;

/// Which node a constraint applies to.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum NodeSelector {
    /// The MRCA of these tips.
    Tips(Vec<String>),
    /// An ape node number.
    Ape(usize),
}

impl NodeSelector {
    pub fn resolve(&self, tree: &Tree) -> Result<NodeId> {
        match self {
            NodeSelector::Tips(t) => Ok(tree.mrca(t)?),
            NodeSelector::Ape(n) => Ok(tree.node_from_ape(*n)?),
        }
    }
}

/// A node constraint: `selector` fixed to state `state`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FixSpec {
    pub selector: NodeSelector,
    pub state: String,
}

impl FixSpec {
    /// The node as the user named it.
    fn selector_text(&self) -> String {
        match &self.selector {
            NodeSelector::Tips(t) => t.join(","),
            NodeSelector::Ape(n) => n.to_string(),
        }
    }
}

/// Parse `--fix` text: `TIP1,TIP2,...=STATE` (MRCA of the tips) or `NODE=STATE`
/// (an ape node number). Split at the last `=`.
pub fn parse_fix(spec: &str) -> Result<FixSpec> {
    let (lhs, rhs) = spec.rsplit_once('=').ok_or_else(|| {
        PhyloError::Model(format!(
            "--fix {spec:?}: expected TIPSET=STATE or NODE=STATE"
        ))
    })?;
    let state = rhs.trim().to_string();
    if state.is_empty() {
        return Err(PhyloError::Model(format!("--fix {spec:?}: empty state")));
    }
    let lhs = lhs.trim();
    let selector = if let Ok(n) = lhs.parse::<usize>() {
        NodeSelector::Ape(n)
    } else {
        let tips: Vec<String> = lhs
            .split(',')
            .map(|s| s.trim().to_string())
            .filter(|s| !s.is_empty())
            .collect();
        if tips.is_empty() {
            return Err(PhyloError::Model(format!("--fix {spec:?}: no tips")));
        }
        NodeSelector::Tips(tips)
    };
    Ok(FixSpec { selector, state })
}

/// Options of [`run_asr`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AsrOptions {
    pub model: ModelKind,
    pub root_prior: RootPrior,
    /// State order; default: sorted labels of the table (ape's factor order).
    pub state_order: Option<Vec<String>>,
    pub fixed: Vec<FixSpec>,
}

impl AsrOptions {
    pub fn new(model: ModelKind) -> AsrOptions {
        AsrOptions {
            model,
            root_prior: RootPrior::Equal,
            state_order: None,
            fixed: Vec::new(),
        }
    }
}

/// A resolved constraint.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FixedNode {
    pub node: usize,
    pub tips: Vec<String>,
    pub state: String,
}

/// Everything `springwing asr` prints.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AsrResult {
    pub n_tips: usize,
    pub n_internal: usize,
    pub tree_is_binary: bool,
    pub states: Vec<String>,
    pub unknown_tips: Vec<String>,
    pub ambiguous_tips: Vec<String>,
    pub fixed: Vec<FixedNode>,
    pub fit: MkFit,
    /// Convention of `fit.log_likelihood`.
    pub log_likelihood_convention: String,
    /// Every internal node in ape order.
    pub nodes: Vec<NodeMarginal>,
    /// Joint (Pupko) reconstruction, indexed like `nodes` (internal nodes only).
    pub joint_states: Vec<String>,
    pub joint_log_probability: f64,
}

/// Run a model on tree text and a tip-state CSV.
pub fn run_asr(tree_text: &str, states_csv: &str, opts: &AsrOptions) -> Result<AsrResult> {
    let tree = parse_newick(tree_text)?;
    let table = read_tip_states(states_csv)?;
    let data = code_tips(&tree, &table, opts.state_order.as_deref())?;
    // rates are per unit of branch length: a tree without length has no answer
    tree.require_lengths()?;
    if tree.total_length() <= 0.0 {
        return Err(PhyloError::Model(
            "the tree's total branch length is zero, so transition rates have no scale".into(),
        ));
    }
    let mut fixed: Vec<(usize, usize)> = Vec::new();
    let mut fixed_info = Vec::new();
    for f in &opts.fixed {
        let v = f.selector.resolve(&tree)?;
        let s = data.state_index(&f.state)?;
        if let Some(&(_, other)) = fixed.iter().find(|&&(w, t)| w == v && t != s) {
            return Err(PhyloError::Model(format!(
                "--fix {}={}: node {} is already fixed to {}",
                f.selector_text(),
                f.state,
                v + 1,
                data.states[other]
            )));
        }
        if tree.is_tip(v) && data.tip_liks[v][s] == 0.0 {
            return Err(PhyloError::Model(format!(
                "--fix {}={}: contradicts tip {}'s observed state",
                f.selector_text(),
                f.state,
                tree.nodes[v].label.as_deref().unwrap_or("?")
            )));
        }
        fixed.push((v, s));
        fixed_info.push(FixedNode {
            node: v + 1,
            tips: tree.tips_below(v),
            state: f.state.clone(),
        });
    }
    let problem = Problem::new(&tree, data.states.clone(), &data.tip_liks, &[])?.with_fixed(&fixed);
    let model = RateModel::new(opts.model, data.k());
    let fit = problem.fit(&model, &opts.root_prior)?;
    let q = fit.q_flat();
    let m = problem.marginals(&q, &opts.root_prior);
    let joint: JointReconstruction = problem.joint(&q, &opts.root_prior);
    Ok(AsrResult {
        n_tips: tree.n_tips,
        n_internal: tree.n_internal(),
        tree_is_binary: tree.is_binary(),
        states: data.states.clone(),
        unknown_tips: data.unknown_tips.clone(),
        ambiguous_tips: data.ambiguous_tips.clone(),
        fixed: fixed_info,
        log_likelihood_convention: convention(&opts.root_prior),
        nodes: internal_marginals(&tree, &m),
        joint_states: tree
            .internal_nodes()
            .into_iter()
            .map(|v| joint.state_labels[v].clone())
            .collect(),
        joint_log_probability: joint.log_probability,
        fit,
    })
}

fn convention(prior: &RootPrior) -> String {
    match prior {
        RootPrior::Equal => "flat root (each root state weighted 1/k, as phytools fitMk); \
                             ape ace reports log_likelihood + ln k"
            .into(),
        p => format!("root prior {}", p.describe()),
    }
}

/// Plain-text report of an [`AsrResult`].
pub fn format_asr(r: &AsrResult) -> String {
    let mut s = String::new();
    let f = &r.fit;
    let _ = writeln!(
        s,
        "Mk model {} on {} tips, {} internal nodes{}",
        f.model,
        r.n_tips,
        r.n_internal,
        if r.tree_is_binary {
            ""
        } else {
            " (multifurcating)"
        }
    );
    let _ = writeln!(s, "states: {}", r.states.join(", "));
    if !r.unknown_tips.is_empty() {
        let _ = writeln!(s, "unknown tips: {}", r.unknown_tips.join(", "));
    }
    if !r.ambiguous_tips.is_empty() {
        let _ = writeln!(s, "ambiguous tips: {}", r.ambiguous_tips.join(", "));
    }
    for x in &r.fixed {
        let _ = writeln!(
            s,
            "fixed: node {} ({}) = {}",
            x.node,
            x.tips.join(","),
            x.state
        );
    }
    let _ = writeln!(
        s,
        "log-likelihood: {:.6}  ({})",
        f.log_likelihood, r.log_likelihood_convention
    );
    let _ = writeln!(
        s,
        "log-likelihood (ape convention): {:.6}",
        f.log_likelihood_ape
    );
    let _ = writeln!(s, "parameters: {}  AIC: {:.4}", f.n_params, f.aic);
    if f.rate_at_bound {
        let _ = writeln!(
            s,
            "note: a rate is at the optimizer bound (ML rate 0 or unbounded)"
        );
    }
    let _ = writeln!(s, "rate matrix Q (row = from, column = to):");
    let w = r.states.iter().map(|x| x.len()).max().unwrap_or(1).max(12);
    let _ = write!(s, "{:w$}", "");
    for st in &r.states {
        let _ = write!(s, " {st:>w$}");
    }
    s.push('\n');
    for (i, row) in f.q.iter().enumerate() {
        let _ = write!(s, "{:w$}", r.states[i]);
        for x in row {
            let _ = write!(s, " {x:>w$.6e}");
        }
        s.push('\n');
    }
    let _ = writeln!(s, "marginal ancestral-state probabilities:");
    let _ = write!(s, "{:>6}", "node");
    for st in &r.states {
        let _ = write!(s, " {st:>10}");
    }
    let _ = writeln!(s, " {:>10}  tips", "joint");
    for (n, j) in r.nodes.iter().zip(&r.joint_states) {
        let _ = write!(s, "{:>6}", n.node);
        for p in &n.probs {
            let _ = write!(s, " {p:>10.6}");
        }
        let _ = writeln!(s, " {j:>10}  {}", n.tips.join(","));
    }
    s
}
