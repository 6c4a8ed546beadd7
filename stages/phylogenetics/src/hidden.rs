//! Hidden-rates (rate-class) Mk models in the style of corHMM (Beaulieu et al.
//! 2013): each observed state `i` is split into `n_classes` hidden states
//! `(i, c)`; within a class, transitions between observed states follow an
//! ER/SYM/ARD model with that class's own rates; between classes, only the
//! observed state is kept and the class changes at rates shared by all observed
//! states (ER: one rate, ARD: one rate per ordered class pair).
//!
//! Hidden state order: `c * k + i` (class-major), labelled `"{state}_R{c+1}"`.
use crate::asr::{NodeMarginal, internal_marginals};
use crate::mk::{MkFit, ModelKind, Problem, RateModel, RootPrior};
use crate::states::CharacterData;
use crate::tree::Tree;
use crate::{PhyloError, Result};
use serde::{Deserialize, Serialize};

/// Specification of a hidden-rates model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Hash)]
pub struct HiddenRatesSpec {
    pub n_classes: usize,
    /// Model among observed states within each class.
    pub within: ModelKind,
    /// Model of class switching (ER or ARD; SYM = ER for this purpose).
    pub switching: ModelKind,
}

impl HiddenRatesSpec {
    pub fn name(&self) -> String {
        format!(
            "HRM{}({}, switch {})",
            self.n_classes,
            self.within.name(),
            self.switching.name()
        )
    }
}

/// The rate model over `k * n_classes` hidden states.
pub fn hidden_rates_model(k: usize, spec: &HiddenRatesSpec) -> Result<RateModel> {
    let r = spec.n_classes;
    if r < 1 {
        return Err(PhyloError::Model("need at least one rate class".into()));
    }
    let kk = k * r;
    let base = RateModel::new(spec.within, k);
    let mut index = vec![None; kk * kk];
    let mut next = 0;
    for c in 0..r {
        for i in 0..k {
            for j in 0..k {
                if let Some(p) = base.index[i * k + j] {
                    index[(c * k + i) * kk + (c * k + j)] = Some(c * base.n_params + p);
                }
            }
        }
        next = (c + 1) * base.n_params;
    }
    if r > 1 {
        for c in 0..r {
            for d in 0..r {
                if c == d {
                    continue;
                }
                let p = match spec.switching {
                    ModelKind::ARD => {
                        // ordered pairs
                        let pair = c * (r - 1) + if d > c { d - 1 } else { d };
                        next + pair
                    }
                    _ => next,
                };
                for i in 0..k {
                    index[(c * k + i) * kk + (d * k + i)] = Some(p);
                }
            }
        }
    }
    RateModel::custom(&spec.name(), kk, index)
}

/// Tip likelihoods over hidden states.
pub fn expand_tip_liks(tip_liks: &[Vec<f64>], n_classes: usize) -> Vec<Vec<f64>> {
    tip_liks
        .iter()
        .map(|v| (0..n_classes).flat_map(|_| v.iter().copied()).collect())
        .collect()
}

/// Result of a hidden-rates fit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HiddenFit {
    pub spec: HiddenRatesSpec,
    /// The fit over hidden states (its `states` are the hidden-state labels).
    pub fit: MkFit,
    /// Observed states.
    pub states: Vec<String>,
    /// Marginals of observed states (summed over classes) per internal node.
    pub nodes: Vec<NodeMarginal>,
    /// Marginals of the hidden states per internal node.
    pub hidden_nodes: Vec<NodeMarginal>,
}

/// Fit a hidden-rates model to coded tip data.
pub fn fit_hidden(
    tree: &Tree,
    data: &CharacterData,
    spec: &HiddenRatesSpec,
    prior: &RootPrior,
) -> Result<HiddenFit> {
    let k = data.k();
    let model = hidden_rates_model(k, spec)?;
    let labels: Vec<String> = (0..spec.n_classes)
        .flat_map(|c| data.states.iter().map(move |s| format!("{s}_R{}", c + 1)))
        .collect();
    let liks = expand_tip_liks(&data.tip_liks, spec.n_classes);
    let problem = Problem::new(tree, labels, &liks, &[])?;
    // start from the single-class fit: both classes at its rates (one slower,
    // one faster) and rare class switching, so the nested model is reachable
    let single = Problem::new(tree, data.states.clone(), &data.tip_liks, &[])?
        .fit(&RateModel::new(spec.within, k), prior)?;
    let nb = single.rates.len();
    let mean = single.rates.iter().sum::<f64>() / nb.max(1) as f64;
    let mut starts = Vec::new();
    for (f1, f2, sw) in [(1.0, 1.0, 0.01), (0.3, 3.0, 0.1), (0.1, 1.0, 1.0)] {
        let mut r = Vec::with_capacity(model.n_params);
        for c in 0..spec.n_classes {
            let f = if c == 0 { f1 } else { f2 };
            r.extend(single.rates.iter().map(|x| x * f));
        }
        while r.len() < model.n_params {
            r.push(mean * sw);
        }
        starts.push(r);
    }
    let fit = problem.fit_with_starts(&model, prior, &starts)?;
    let m = problem.marginals(&fit.q_flat(), prior);
    let hidden_nodes = internal_marginals(tree, &m);
    let nodes = hidden_nodes
        .iter()
        .map(|n| NodeMarginal {
            probs: (0..k)
                .map(|i| (0..spec.n_classes).map(|c| n.probs[c * k + i]).sum())
                .collect(),
            ..n.clone()
        })
        .collect();
    Ok(HiddenFit {
        spec: *spec,
        fit,
        states: data.states.clone(),
        nodes,
        hidden_nodes,
    })
}
