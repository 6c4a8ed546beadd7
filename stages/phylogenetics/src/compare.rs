//! Model comparison by AIC across rate models and tip codings.
//!
//! Caveat reported with every table: AIC compares models fitted to the *same*
//! data; rows of different codings (2 vs 3 states, ambiguous tips) are different
//! data sets, so ΔAIC and Akaike weights are computed within each coding only.
use crate::Result;
use crate::hidden::{HiddenRatesSpec, fit_hidden};
use crate::mk::{ModelKind, Problem, RateModel, RootPrior};
use crate::states::CharacterData;
use crate::tree::{NodeId, Tree};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// A model to compare.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Hash)]
pub enum ModelSpec {
    Mk(ModelKind),
    Hidden(HiddenRatesSpec),
}

impl ModelSpec {
    pub fn name(&self) -> String {
        match self {
            ModelSpec::Mk(k) => k.name().to_string(),
            ModelSpec::Hidden(h) => h.name(),
        }
    }

    /// ER, SYM, ARD and the hidden-rates models with 2 classes (ER and ARD within,
    /// ER switching).
    pub fn standard_set() -> Vec<ModelSpec> {
        vec![
            ModelSpec::Mk(ModelKind::ER),
            ModelSpec::Mk(ModelKind::SYM),
            ModelSpec::Mk(ModelKind::ARD),
            ModelSpec::Hidden(HiddenRatesSpec {
                n_classes: 2,
                within: ModelKind::ER,
                switching: ModelKind::ER,
            }),
            ModelSpec::Hidden(HiddenRatesSpec {
                n_classes: 2,
                within: ModelKind::ARD,
                switching: ModelKind::ER,
            }),
        ]
    }
}

/// One row of the comparison table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ComparisonRow {
    pub coding: String,
    pub model: String,
    pub states: Vec<String>,
    pub n_params: usize,
    pub log_likelihood: f64,
    pub aic: f64,
    pub aicc: Option<f64>,
    /// AIC minus the best AIC of the same coding.
    pub delta_aic: f64,
    /// Akaike weight within the coding.
    pub akaike_weight: f64,
    pub rates: Vec<f64>,
    pub q: Vec<Vec<f64>>,
    pub rate_at_bound: bool,
    /// Marginal probabilities of the observed states at the focus node, if given.
    pub focus_probs: Option<Vec<f64>>,
}

/// Fit every model to every coding.
pub fn compare_models(
    tree: &Tree,
    codings: &[(String, CharacterData)],
    models: &[ModelSpec],
    prior: &RootPrior,
    focus: Option<NodeId>,
) -> Result<Vec<ComparisonRow>> {
    // Every (coding, model) fit is independent: fit them in parallel, keep
    // the table's order.
    let jobs: Vec<(&String, &CharacterData, &ModelSpec)> = codings
        .iter()
        .flat_map(|(name, data)| models.iter().map(move |spec| (name, data, spec)))
        .collect();
    let mut rows = jobs
        .par_iter()
        .map(|&(name, data, spec)| fit_row(tree, name, data, spec, prior, focus))
        .collect::<Result<Vec<ComparisonRow>>>()?;
    for group in rows.chunks_mut(models.len().max(1)) {
        let best = group.iter().map(|r| r.aic).fold(f64::INFINITY, f64::min);
        let tot: f64 = group.iter().map(|r| (-(r.aic - best) / 2.0).exp()).sum();
        for r in group.iter_mut() {
            r.delta_aic = r.aic - best;
            r.akaike_weight = (-(r.aic - best) / 2.0).exp() / tot;
        }
    }
    Ok(rows)
}

/// One model fitted to one coding, with the focus node's marginal probabilities.
fn fit_row(
    tree: &Tree,
    name: &str,
    data: &CharacterData,
    spec: &ModelSpec,
    prior: &RootPrior,
    focus: Option<NodeId>,
) -> Result<ComparisonRow> {
    let (fit, focus_probs) = match spec {
        ModelSpec::Mk(kind) => {
            let problem = Problem::new(tree, data.states.clone(), &data.tip_liks, &[])?;
            let model = RateModel::new(*kind, data.k());
            let fit = problem.fit(&model, prior)?;
            let fp = focus.map(|v| problem.marginals(&fit.q_flat(), prior).probs[v].clone());
            (fit, fp)
        }
        ModelSpec::Hidden(h) => {
            let hf = fit_hidden(tree, data, h, prior)?;
            let fp = focus.and_then(|v| {
                hf.nodes
                    .iter()
                    .find(|n| n.node == v + 1)
                    .map(|n| n.probs.clone())
            });
            (hf.fit, fp)
        }
    };
    Ok(ComparisonRow {
        coding: name.to_string(),
        model: spec.name(),
        states: data.states.clone(),
        n_params: fit.n_params,
        log_likelihood: fit.log_likelihood,
        aic: fit.aic,
        aicc: fit.aicc,
        delta_aic: 0.0,
        akaike_weight: 0.0,
        rates: fit.rates.clone(),
        q: fit.q.clone(),
        rate_at_bound: fit.rate_at_bound,
        focus_probs,
    })
}
