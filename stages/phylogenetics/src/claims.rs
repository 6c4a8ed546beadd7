//! The qualitative claims of §4.2 / Fig 4.1, as tests on this run's results:
//! whether the putative origin of asynchrony was asynchronous, whether the
//! stochastic maps make a single origin there likely, and whether the
//! Lepidoptera lineage is more likely secondarily synchronous than
//! synchronous all along. Each returns whether the claim holds and the
//! numbers it looked at, in words.
use crate::constraints::LineageResult;
use crate::simmap::SimmapSummary;

/// "Node 200 ... asynchronous with 86 % likelihood": the node's marginal
/// probability of the state is above one half.
pub fn node_in_state(p_state: f64, state: &str) -> (bool, String) {
    (
        p_state > 0.5,
        format!("marginal P({state}) at the node = {p_state:.3}"),
    )
}

/// "A likely single origin of asynchronous flight muscle": more than half of
/// the maps have the root in the ancestral state and exactly one gain, and
/// the branch carrying it most often leads to `origin` (ape number).
pub fn single_origin_likely(summary: &SimmapSummary, origin: usize) -> (bool, String) {
    let modal = summary.origin_branches.first();
    let at_origin = modal.is_some_and(|b| b.node == origin);
    let holds = summary.p_single_origin > 0.5 && at_origin;
    let where_ = modal.map_or("no map has a single origin".to_string(), |b| {
        format!(
            "its most frequent branch leads to node {} ({:.1} % of maps; the origin node is {origin})",
            b.node,
            100.0 * b.fraction
        )
    });
    (
        holds,
        format!(
            "{:.1} % of {} maps have a synchronous root and exactly one gain; {where_}",
            100.0 * summary.p_single_origin,
            summary.n_sims
        ),
    )
}

/// "Lepidoptera ... most likely secondarily synchronous": the product of the
/// constrained probabilities (descent in the state all along the path) is
/// below one half, so a return to the state after leaving it is the likelier.
pub fn secondarily_in_state(lineage: &LineageResult) -> (bool, String) {
    let p = lineage.product;
    (
        p < 0.5,
        format!(
            "product of {} constrained P({}) = {p:.3}: descent {} all along has probability {p:.3}, a secondary return {:.3}",
            lineage.steps.len(),
            lineage.state,
            lineage.state,
            1.0 - p
        ),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::constraints::{LineageOptions, LineageStep};
    use crate::simmap::OriginBranch;

    fn lineage(probs: &[f64]) -> LineageResult {
        LineageResult {
            state: "sync".into(),
            origin: 30,
            target: 12,
            options: LineageOptions::default(),
            steps: probs
                .iter()
                .enumerate()
                .map(|(i, &p)| LineageStep {
                    node: 30 + i,
                    label: None,
                    tips: vec![],
                    depth: 0.0,
                    age: 0.0,
                    constrained: vec![],
                    probability: p,
                    log_likelihood: 0.0,
                    rates: vec![],
                })
                .collect(),
            product: probs.iter().product(),
            joint_at_ml_rates: 0.0,
        }
    }

    #[test]
    fn secondary_return_needs_a_product_below_one_half() {
        assert!(secondarily_in_state(&lineage(&[0.4, 0.9])).0);
        let (holds, detail) = secondarily_in_state(&lineage(&[0.55, 1.0]));
        assert!(!holds);
        assert!(detail.contains("0.550"), "{detail}");
    }

    #[test]
    fn node_state_is_a_majority_of_the_marginal() {
        assert!(node_in_state(0.86, "async").0);
        assert!(!node_in_state(0.5, "async").0);
        assert!(!node_in_state(0.2, "async").0);
    }

    fn summary(p: f64, modal: Option<usize>) -> SimmapSummary {
        SimmapSummary {
            states: vec!["sync".into(), "async".into()],
            n_sims: 100,
            seed: 1,
            q: vec![],
            root_state: vec![],
            counts: vec![],
            p_exactly_one_gain: p,
            p_single_origin: p,
            origin_branches: modal
                .map(|node| OriginBranch {
                    node,
                    tips: vec![],
                    fraction: p,
                    mean_depth: 0.0,
                    mean_age: 0.0,
                })
                .into_iter()
                .collect(),
            mean_origin_age: None,
            mean_dwell: vec![],
        }
    }

    #[test]
    fn single_origin_needs_a_majority_on_the_origin_branch() {
        assert!(single_origin_likely(&summary(0.7, Some(33)), 33).0);
        // a majority elsewhere on the tree is not the claimed origin
        assert!(!single_origin_likely(&summary(0.7, Some(40)), 33).0);
        assert!(!single_origin_likely(&summary(0.3, Some(33)), 33).0);
        assert!(!single_origin_likely(&summary(0.0, None), 33).0);
    }
}
