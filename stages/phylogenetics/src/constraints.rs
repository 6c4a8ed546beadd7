//! Node constraints: fix an internal node's state, refit, report; and the
//! iterative lineage procedure of §D.1.1 (probability that a clade descends
//! from an ancestor in a given state along the whole path from an origin node).
//!
//! A constraint multiplies the node's conditional likelihood by the indicator of
//! the fixed state, which is what grafting a zero-length tip with that state onto
//! the node does in R (the usual ape/phytools trick), without changing the tree.
use crate::asr::{Marginals, NodeMarginal, internal_marginals};
use crate::mk::{MkFit, Problem, RateModel, RootPrior};
use crate::tree::NodeId;
use crate::{PhyloError, Result};
use serde::Serialize;

/// Fit with some internal nodes fixed to states, then compute marginals.
pub fn fit_with_fixed(
    problem: &Problem,
    model: &RateModel,
    prior: &RootPrior,
    fixed: &[(NodeId, usize)],
) -> Result<(MkFit, Marginals)> {
    for &(v, s) in fixed {
        if v >= problem.tree.n_nodes() || s >= problem.k {
            return Err(PhyloError::Model(format!(
                "bad constraint: node {} state {s}",
                v + 1
            )));
        }
    }
    let p = problem.with_fixed(fixed);
    let fit = p.fit(model, prior)?;
    let m = p.marginals(&fit.q_flat(), prior);
    Ok((fit, m))
}

/// Options of the lineage procedure.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LineageOptions {
    /// Refit the rates after each new constraint (as re-running the ML
    /// reconstruction in R would); otherwise keep the unconstrained ML rates.
    pub refit: bool,
    /// Keep every earlier constraint (origin .. previous node) or only the previous node.
    pub accumulate: bool,
}

impl Default for LineageOptions {
    fn default() -> Self {
        LineageOptions {
            refit: true,
            accumulate: true,
        }
    }
}

/// One step along the path.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LineageStep {
    /// ape number of the node whose probability is recorded.
    pub node: usize,
    pub label: Option<String>,
    pub tips: Vec<String>,
    /// Distance from the root.
    pub depth: f64,
    /// Height of the tree minus depth (age before present on an ultrametric tree).
    pub age: f64,
    /// ape numbers of the nodes constrained when this probability was recorded.
    pub constrained: Vec<usize>,
    /// P(node in the state | data, constraints).
    pub probability: f64,
    pub log_likelihood: f64,
    pub rates: Vec<f64>,
}

/// Result of [`lineage_constraint_product`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LineageResult {
    pub state: String,
    pub origin: usize,
    pub target: usize,
    pub options: LineageOptions,
    pub steps: Vec<LineageStep>,
    /// Product of the step probabilities (the §D.1.1 number).
    pub product: f64,
    /// Exact posterior probability, at the unconstrained ML rates, that every
    /// node of the path is in the state: L(all fixed) / L(none fixed).
    pub joint_at_ml_rates: f64,
}

/// Internal nodes from `origin` down to `target` (both included when internal;
/// a tip target ends the path at its parent, its state being observed).
pub fn path_between(problem: &Problem, origin: NodeId, target: NodeId) -> Result<Vec<NodeId>> {
    let tree = problem.tree;
    let mut up = tree.path_to_root(target);
    let Some(pos) = up.iter().position(|&v| v == origin) else {
        return Err(PhyloError::Model(format!(
            "node {} is not an ancestor of node {}",
            origin + 1,
            target + 1
        )));
    };
    up.truncate(pos + 1);
    up.reverse();
    up.retain(|&v| !tree.is_tip(v));
    Ok(up)
}

/// The §D.1.1 procedure: record P(state) at `origin`; constrain it to `state`
/// and record P(state) at the next node towards `target`; iterate to the last
/// internal node; multiply the recorded probabilities.
pub fn lineage_constraint_product(
    problem: &Problem,
    model: &RateModel,
    prior: &RootPrior,
    origin: NodeId,
    target: NodeId,
    state: usize,
    opts: LineageOptions,
) -> Result<LineageResult> {
    let tree = problem.tree;
    let path = path_between(problem, origin, target)?;
    let depths = tree.depths();
    let height = tree.height();
    let base = problem.fit(model, prior)?;
    let mut steps = Vec::new();
    for (i, &v) in path.iter().enumerate() {
        let fixed: Vec<(NodeId, usize)> = if i == 0 {
            vec![]
        } else if opts.accumulate {
            path[..i].iter().map(|&u| (u, state)).collect()
        } else {
            vec![(path[i - 1], state)]
        };
        let p = problem.with_fixed(&fixed);
        let fit = if opts.refit && !fixed.is_empty() {
            p.fit(model, prior)?
        } else {
            p.make_fit(model, prior, base.rates.clone(), 0)
        };
        let m = p.marginals(&fit.q_flat(), prior);
        steps.push(LineageStep {
            node: v + 1,
            label: tree.nodes[v].label.clone(),
            tips: tree.tips_below(v),
            depth: depths[v],
            age: height - depths[v],
            constrained: fixed.iter().map(|&(u, _)| u + 1).collect(),
            probability: m.probs[v][state],
            log_likelihood: fit.log_likelihood,
            rates: fit.rates.clone(),
        });
    }
    let product = steps.iter().map(|s| s.probability).product();
    let all: Vec<(NodeId, usize)> = path.iter().map(|&u| (u, state)).collect();
    let q = base.q_flat();
    let joint = (problem.with_fixed(&all).log_likelihood(&q, prior) - base.log_likelihood).exp();
    Ok(LineageResult {
        state: problem.states[state].clone(),
        origin: origin + 1,
        target: target + 1,
        options: opts,
        steps,
        product,
        joint_at_ml_rates: joint,
    })
}

/// Result of fixing nodes: the refit and the marginals of every internal node.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FixedFit {
    pub fixed: Vec<(usize, String)>,
    pub fit: MkFit,
    pub nodes: Vec<NodeMarginal>,
}

/// Convenience: [`fit_with_fixed`] packaged with node rows.
pub fn fixed_fit(
    problem: &Problem,
    model: &RateModel,
    prior: &RootPrior,
    fixed: &[(NodeId, usize)],
) -> Result<FixedFit> {
    let (fit, m) = fit_with_fixed(problem, model, prior, fixed)?;
    Ok(FixedFit {
        fixed: fixed
            .iter()
            .map(|&(v, s)| (v + 1, problem.states[s].clone()))
            .collect(),
        fit,
        nodes: internal_marginals(problem.tree, &m),
    })
}
