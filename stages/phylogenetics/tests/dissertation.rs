//! The whole dissertation analysis on the shipped data.
#![allow(clippy::needless_range_loop, clippy::identity_op, clippy::erasing_op)]
use springwing_phylogenetics::dissertation::{Inputs, analyse};

const DATED: &str =
    include_str!("../../../data/phylogeny/misof_2014_fig1_insecta_orders_dated.nwk");

#[test]
fn dissertation_analysis_runs_and_is_consistent() {
    let codings = vec![
        (
            "primary".to_string(),
            include_str!("../../../data/phylogeny/tip_states.csv"),
        ),
        (
            "mixed_ambiguous".to_string(),
            include_str!("../../../data/phylogeny/tip_states_mixed_ambiguous.csv"),
        ),
        (
            "wingless".to_string(),
            include_str!("../../../data/phylogeny/tip_states_wingless.csv"),
        ),
        (
            "wingless_mixed_ambiguous".to_string(),
            include_str!("../../../data/phylogeny/tip_states_wingless_mixed_ambiguous.csv"),
        ),
    ];
    let mut inp = Inputs::new(DATED, codings);
    inp.n_sims = 300;
    // the full standard set (with 13-parameter hidden-rates fits) takes ~2 min;
    // a lighter set keeps the test quick
    use springwing_phylogenetics::compare::ModelSpec;
    use springwing_phylogenetics::hidden::HiddenRatesSpec;
    use springwing_phylogenetics::mk::ModelKind;
    inp.models = vec![
        ModelSpec::Mk(ModelKind::ER),
        ModelSpec::Mk(ModelKind::ARD),
        ModelSpec::Hidden(HiddenRatesSpec {
            n_classes: 2,
            within: ModelKind::ER,
            switching: ModelKind::ER,
        }),
    ];
    let t0 = std::time::Instant::now();
    let a = analyse(&inp).expect("analysis");
    eprintln!("analysis took {:?}", t0.elapsed());
    assert_eq!(a.nodes.len(), 51);
    assert_eq!(a.origin_tips.len(), 12);
    let h = &a.headline;
    eprintln!("{}", serde_json::to_string_pretty(h).expect("json"));
    eprintln!(
        "lineage: {:?}",
        a.lineage
            .steps
            .iter()
            .map(|s| (s.node, s.probability))
            .collect::<Vec<_>>()
    );
    for s in &a.sensitivity {
        eprintln!(
            "{} {} ll {:.4} aic {:.3} origin {:?} lep {:.4}",
            s.coding, s.model, s.log_likelihood, s.aic, s.origin_probs, s.lineage_product
        );
    }
    for r in &a.comparison {
        eprintln!(
            "{} {} k={} ll {:.4} aic {:.3} d {:.3} focus {:?}",
            r.coding, r.model, r.n_params, r.log_likelihood, r.aic, r.delta_aic, r.focus_probs
        );
    }
    assert!((h.origin_age - 407.0).abs() < 60.0);
    assert!(h.p_single_origin >= 0.0 && h.p_single_origin <= 1.0);
    assert!(h.lepidoptera_sync_product > 0.0 && h.lepidoptera_sync_product < 1.0);
    assert_eq!(a.comparison.len(), 4 * 3);
    assert_eq!(a.sensitivity.len(), 2 * 2 + 2 * 3);
    let json = serde_json::to_string(&a).expect("serialize");
    assert!(json.len() > 1000);
}
