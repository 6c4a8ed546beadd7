//! Run the full dissertation analysis on the shipped data and print the headline
//! numbers, the lineage steps, the sensitivity and model-comparison tables.
//! `cargo run --release -p springwing-phylogenetics --example dissertation [N_SIMS]`
use springwing_phylogenetics::dissertation::{Inputs, analyse};

fn main() {
    let n_sims = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1000);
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
    let mut inp = Inputs::new(
        include_str!("../../../data/phylogeny/misof_2014_fig1_insecta_orders_dated.nwk"),
        codings,
    );
    inp.n_sims = n_sims;
    let t0 = std::time::Instant::now();
    let a = analyse(&inp).expect("analysis");
    println!("analysis: {:.1} s", t0.elapsed().as_secs_f64());
    println!(
        "{}",
        serde_json::to_string_pretty(&a.headline).expect("json")
    );
    println!("ER fit: {:?}", a.main_fit);
    for s in &a.lineage.steps {
        println!(
            "lineage node {} ({:?}) age {:.1}: P(sync) {:.4}",
            s.node, s.label, s.age, s.probability
        );
    }
    for c in &a.simmap.counts {
        println!(
            "simmap {}->{}: mean {:.3} (analytic {:.3})",
            c.from, c.to, c.mean, c.expected_analytic
        );
    }
    for o in a.simmap.origin_branches.iter().take(5) {
        println!(
            "single origin above node {} {:?}: {:.4}, age {:.1}",
            o.node, o.tips, o.fraction, o.mean_age
        );
    }
    println!("ARD fit: {:?}", a.ard_fit.q);
    for c in &a.simmap_ard.counts {
        println!(
            "simmap ARD {}->{}: mean {:.3} (analytic {:.3})",
            c.from, c.to, c.mean, c.expected_analytic
        );
    }
    for o in a.simmap_ard.origin_branches.iter().take(5) {
        println!(
            "ARD single origin above node {} {:?}: {:.4}, age {:.1}",
            o.node, o.tips, o.fraction, o.mean_age
        );
    }
    for s in &a.sensitivity {
        println!(
            "sensitivity {} {}: ll {:.4} AIC {:.3} origin {:?} lineage {:.4}",
            s.coding, s.model, s.log_likelihood, s.aic, s.origin_probs, s.lineage_product
        );
    }
    for r in &a.comparison {
        println!(
            "compare {} {}: p={} ll {:.4} AIC {:.3} dAIC {:.3} w {:.3} origin {:?}",
            r.coding,
            r.model,
            r.n_params,
            r.log_likelihood,
            r.aic,
            r.delta_aic,
            r.akaike_weight,
            r.focus_probs
        );
    }
}
