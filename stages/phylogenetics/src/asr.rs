//! Ancestral-state reconstruction: marginal probabilities by the two-pass
//! (re-rooting) algorithm, valid for asymmetric Q (the downward pass applies
//! `P(t)` as `F^T P`, i.e. from parent state to child state), and the joint
//! most-likely reconstruction of Pupko et al. (2000).
use crate::mk::{Problem, Pruned, RootPrior};
use crate::tree::NodeId;
use serde::Serialize;

/// Marginal probabilities of every node (tips included), `probs[v][i]`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Marginals {
    pub states: Vec<String>,
    /// Indexed by node id (ape number − 1).
    pub probs: Vec<Vec<f64>>,
    pub log_likelihood: f64,
}

/// Internal state of the downward pass, reused by stochastic mapping.
pub(crate) struct TwoPass {
    pub pm: Vec<f64>,
    pub pr: Pruned,
    /// For each non-root node v: the vector over the *parent's* states of
    /// everything outside v's subtree (scaled), `F_v(i)`.
    pub above: Vec<f64>,
    /// Outside vectors: `out[v][j]` ∝ P(data outside subtree(v), state j at v).
    pub out: Vec<f64>,
    /// Root weights used.
    pub root_w: Vec<f64>,
}

impl<'a> Problem<'a> {
    pub(crate) fn two_pass(&self, q: &[f64], prior: &RootPrior) -> TwoPass {
        let k = self.k;
        let n = self.tree.n_nodes();
        let pm = self.pmats(q);
        let pr = self.prune(&pm);
        let root = self.tree.root();
        let root_w = prior.weights(&pr.partial[root * k..(root + 1) * k]);
        // out[v][j]: probability of data outside subtree(v) jointly with state j at v (scaled)
        let mut out = vec![0.0; n * k];
        let mut above = vec![0.0; n * k];
        out[root * k..(root + 1) * k].copy_from_slice(&root_w);
        let mut f = vec![0.0; k];
        for &v in &self.pre {
            let ch = &self.tree.nodes[v].children;
            for &c in ch {
                for i in 0..k {
                    let mut x = out[v * k + i] * self.obs[v * k + i];
                    for &s in ch {
                        if s != c {
                            x *= pr.msg[s * k + i];
                        }
                    }
                    f[i] = x;
                }
                normalize(&mut f);
                above[c * k..(c + 1) * k].copy_from_slice(&f);
                let p = &pm[c * k * k..(c + 1) * k * k];
                for j in 0..k {
                    let mut s = 0.0;
                    for i in 0..k {
                        s += f[i] * p[i * k + j];
                    }
                    out[c * k + j] = s;
                }
                normalize(&mut out[c * k..(c + 1) * k]);
            }
        }
        TwoPass {
            pm,
            pr,
            above,
            out,
            root_w,
        }
    }

    /// Marginal ancestral-state probabilities of every node for a rate matrix.
    pub fn marginals(&self, q: &[f64], prior: &RootPrior) -> Marginals {
        let k = self.k;
        let n = self.tree.n_nodes();
        let tp = self.two_pass(q, prior);
        let ll = self.root_loglik(&tp.pr, prior);
        let out = &tp.out;
        let probs = (0..n)
            .map(|v| {
                let mut m: Vec<f64> = (0..k)
                    .map(|j| out[v * k + j] * tp.pr.partial[v * k + j])
                    .collect();
                normalize(&mut m);
                m
            })
            .collect();
        Marginals {
            states: self.states.clone(),
            probs,
            log_likelihood: ll,
        }
    }

    /// Posterior joint probabilities of (parent state a, child state b) for the
    /// branch above each non-root node: `out[v][a*k+b]` (root entry all zero).
    pub fn branch_joint_posteriors(&self, q: &[f64], prior: &RootPrior) -> Vec<Vec<f64>> {
        let k = self.k;
        let n = self.tree.n_nodes();
        let tp = self.two_pass(q, prior);
        (0..n)
            .map(|v| {
                let mut m = vec![0.0; k * k];
                if self.tree.nodes[v].parent.is_none() {
                    return m;
                }
                let p = &tp.pm[v * k * k..(v + 1) * k * k];
                for a in 0..k {
                    for b in 0..k {
                        m[a * k + b] =
                            tp.above[v * k + a] * p[a * k + b] * tp.pr.partial[v * k + b];
                    }
                }
                normalize(&mut m);
                m
            })
            .collect()
    }

    /// Joint most-likely reconstruction (Pupko et al. 2000), states of every
    /// node (tips with uncertain data resolved too), with its log probability
    /// (joint with the data, using the root prior's weights).
    pub fn joint(&self, q: &[f64], prior: &RootPrior) -> JointReconstruction {
        let k = self.k;
        let n = self.tree.n_nodes();
        let pm = self.pmats(q);
        let root = self.tree.root();
        let w = {
            let pr = self.prune(&pm);
            prior.weights(&pr.partial[root * k..(root + 1) * k])
        };
        let ln = |x: f64| if x > 0.0 { x.ln() } else { f64::NEG_INFINITY };
        // s[v][j]: best log-lik of subtree(v) given state j at v
        let mut s = vec![0.0; n * k];
        // c[v][i]: best over child state given parent state i; arg[v][i]
        let mut c = vec![0.0; n * k];
        let mut arg = vec![0usize; n * k];
        for &v in &self.post {
            for j in 0..k {
                let mut x = ln(self.obs[v * k + j]);
                for &ch in &self.tree.nodes[v].children {
                    x += c[ch * k + j];
                }
                s[v * k + j] = x;
            }
            if self.tree.nodes[v].parent.is_some() {
                let p = &pm[v * k * k..(v + 1) * k * k];
                for i in 0..k {
                    let mut best = f64::NEG_INFINITY;
                    let mut bj = 0;
                    for j in 0..k {
                        let x = ln(p[i * k + j]) + s[v * k + j];
                        if x > best {
                            best = x;
                            bj = j;
                        }
                    }
                    c[v * k + i] = best;
                    arg[v * k + i] = bj;
                }
            }
        }
        let mut states = vec![0usize; n];
        let mut best = f64::NEG_INFINITY;
        for j in 0..k {
            let x = ln(w[j]) + s[root * k + j];
            if x > best {
                best = x;
                states[root] = j;
            }
        }
        for &v in &self.pre {
            if let Some(p) = self.tree.nodes[v].parent {
                states[v] = arg[v * k + states[p]];
            }
        }
        JointReconstruction {
            state_labels: states.iter().map(|&i| self.states[i].clone()).collect(),
            states,
            log_probability: best,
        }
    }
}

/// Joint reconstruction result; indexed by node id (ape number − 1).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JointReconstruction {
    pub states: Vec<usize>,
    pub state_labels: Vec<String>,
    pub log_probability: f64,
}

pub(crate) fn normalize(v: &mut [f64]) {
    let s: f64 = v.iter().sum();
    if s > 0.0 && s.is_finite() {
        for x in v.iter_mut() {
            *x /= s;
        }
    }
}

/// One internal node's marginal probabilities, identified for users.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NodeMarginal {
    /// ape node number.
    pub node: usize,
    /// Internal label from the Newick text, if any.
    pub label: Option<String>,
    /// Sorted tip labels below the node.
    pub tips: Vec<String>,
    /// Probability per state (same order as the fit's `states`).
    pub probs: Vec<f64>,
}

/// Marginals of internal nodes as [`NodeMarginal`] rows, in ape order.
pub fn internal_marginals(tree: &crate::Tree, m: &Marginals) -> Vec<NodeMarginal> {
    let mut clades = tree.clades();
    tree.internal_nodes()
        .into_iter()
        .map(|v: NodeId| NodeMarginal {
            node: v + 1,
            label: tree.nodes[v].label.clone(),
            tips: std::mem::take(&mut clades[v]),
            probs: m.probs[v].clone(),
        })
        .collect()
}
