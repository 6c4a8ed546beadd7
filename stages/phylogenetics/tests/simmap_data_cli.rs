//! Stochastic mapping, the shipped data files, bad input and the CLI entry point.
#![allow(clippy::needless_range_loop, clippy::identity_op, clippy::erasing_op)]
use springwing_phylogenetics::mk::{ModelKind, Problem, RateModel, RootPrior};
use springwing_phylogenetics::run::{AsrOptions, NodeSelector, format_asr, parse_fix, run_asr};
use springwing_phylogenetics::simmap::{
    SimmapOptions, expected_transitions, simulate_histories, stochastic_map,
};
use springwing_phylogenetics::states::{code_tips, read_tip_states};
use springwing_phylogenetics::tree::{parse_newick, random_tree};

const DATED: &str =
    include_str!("../../../data/phylogeny/misof_2014_fig1_insecta_orders_dated.nwk");
const UNDATED: &str = include_str!("../../../data/phylogeny/misof_2014_fig1_insecta_orders.nwk");
const PRIMARY: &str = include_str!("../../../data/phylogeny/tip_states.csv");
const VARIANTS: [&str; 4] = [
    include_str!("../../../data/phylogeny/tip_states.csv"),
    include_str!("../../../data/phylogeny/tip_states_mixed_ambiguous.csv"),
    include_str!("../../../data/phylogeny/tip_states_wingless.csv"),
    include_str!("../../../data/phylogeny/tip_states_wingless_mixed_ambiguous.csv"),
];

fn order2() -> Vec<String> {
    vec!["sync".into(), "async".into()]
}

#[test]
fn simulated_counts_converge_to_analytic_expectation() {
    let tree = parse_newick(DATED).expect("tree");
    let data = code_tips(
        &tree,
        &read_tip_states(PRIMARY).expect("t"),
        Some(&order2()),
    )
    .expect("c");
    let p = Problem::new(&tree, data.states.clone(), &data.tip_liks, &[]).expect("p");
    for kind in [ModelKind::ER, ModelKind::ARD] {
        let fit = p
            .fit(&RateModel::new(kind, 2), &RootPrior::Equal)
            .expect("fit");
        let q = fit.q_flat();
        let s = stochastic_map(
            &p,
            &q,
            &RootPrior::Equal,
            &SimmapOptions {
                n_sims: 4000,
                seed: 42,
                from: 0,
                to: 1,
            },
        )
        .expect("simmap");
        for c in &s.counts {
            let se = c.sd / (s.n_sims as f64).sqrt();
            assert!(
                (c.mean - c.expected_analytic).abs() < 4.0 * se + 1e-3,
                "{kind:?} {}->{}: {} vs {} (se {se})",
                c.from,
                c.to,
                c.mean,
                c.expected_analytic
            );
        }
        // root-state frequencies converge to the root marginal
        let m = p.marginals(&q, &RootPrior::Equal);
        let r = m.probs[tree.root()][0];
        assert!((s.root_state[0] - r).abs() < 4.0 * (r * (1.0 - r) / 4000.0).sqrt() + 1e-3);
        // total dwell time = total tree length
        let tot: f64 = s.mean_dwell.iter().sum();
        assert!((tot - tree.total_length()).abs() < 1e-6 * tot);
        assert!(s.p_single_origin <= s.p_exactly_one_gain);
        let frac: f64 = s.origin_branches.iter().map(|o| o.fraction).sum();
        assert!((frac - s.p_single_origin).abs() < 1e-12);
    }
    // histories are consistent with the tip data and reproducible for a seed
    let q = RateModel::new(ModelKind::ER, 2).q_matrix(&[0.003]);
    let a = simulate_histories(&p, &q, &RootPrior::Equal, 50, 9);
    let b = simulate_histories(&p, &q, &RootPrior::Equal, 50, 9);
    assert_eq!(a, b);
    for h in &a {
        for (i, lik) in data.tip_liks.iter().enumerate() {
            assert!(lik[h.node_states[i]] > 0.0);
        }
        // states along each branch chain correctly from parent to child
        for v in 0..tree.n_nodes() {
            let Some(par) = tree.nodes[v].parent else {
                continue;
            };
            let mut cur = h.node_states[par];
            for t in h.transitions.iter().filter(|t| t.node == v) {
                assert_eq!(t.from, cur);
                cur = t.to;
            }
            assert_eq!(cur, h.node_states[v]);
        }
    }
}

#[test]
fn analytic_expectation_on_one_branch() {
    // one observed tip under a known root: E[N_01] on a branch (0 -> 1 endpoints)
    // for ER k=2 equals (lambda t coth(lambda t) ...) — checked here against a
    // direct simulation of unconditioned paths with rejection.
    let tree = parse_newick("(A:1.3,B:0.0);").expect("t");
    let p = Problem::new(
        &tree,
        vec!["0".into(), "1".into()],
        &[vec![0.0, 1.0], vec![1.0, 0.0]],
        &[],
    )
    .expect("p");
    let q = RateModel::new(ModelKind::ARD, 2).q_matrix(&[0.7, 0.4]);
    let e = expected_transitions(&p, &q, &RootPrior::Equal).expect("e");
    // B has zero length, so the root is 0; the A branch goes 0 -> 1: N01 = N10 + 1
    assert!((e[0][1] - e[1][0] - 1.0).abs() < 1e-10);
    // rejection sampling of CTMC paths 0 -> ? over t, keep those ending in 1
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(3);
    let (mut n01, mut kept) = (0usize, 0usize);
    while kept < 40_000 {
        let (mut s, mut t, mut c) = (0usize, 0.0, 0usize);
        loop {
            let rate = if s == 0 { 0.7 } else { 0.4 };
            t += -(1.0 - rng.random::<f64>()).ln() / rate;
            if t > 1.3 {
                break;
            }
            if s == 0 {
                c += 1;
            }
            s = 1 - s;
        }
        if s == 1 {
            kept += 1;
            n01 += c;
        }
    }
    let mc = n01 as f64 / kept as f64;
    assert!((mc - e[0][1]).abs() < 0.01, "{mc} vs {}", e[0][1]);
}

#[test]
fn shipped_tables_cover_the_tree() {
    let tree = parse_newick(DATED).expect("tree");
    for (i, text) in VARIANTS.iter().enumerate() {
        let t = read_tip_states(text).expect("table");
        assert_eq!(t.rows.len(), 26);
        assert!(t.rows.iter().all(|r| !r.source.is_empty()));
        let d = code_tips(&tree, &t, None).expect("code");
        let expect_states: Vec<&str> = if i < 2 {
            vec!["async", "sync"]
        } else {
            vec!["async", "sync", "wingless"]
        };
        assert_eq!(d.states, expect_states);
        assert!(d.unknown_tips.contains(&"Zoraptera".to_string()) || i >= 2);
        let hem = tree.tip("Hemiptera").expect("h");
        let l = &d.tip_liks[hem];
        if i % 2 == 1 {
            assert_eq!(&l[..2], &[1.0, 1.0], "mixed ambiguous");
        } else {
            assert_eq!(&l[..2], &[1.0, 0.0], "Hemiptera async");
        }
        let lep = tree.tip("Lepidoptera").expect("l");
        assert_eq!(&d.tip_liks[lep][..2], &[0.0, 1.0]);
    }
    // the undated tree names Blattodea differently: a clear error
    let u = parse_newick(UNDATED).expect("u");
    let err = code_tips(&u, &read_tip_states(PRIMARY).expect("t"), None).unwrap_err();
    assert!(err.to_string().contains("Blattodea"), "{err}");
}

#[test]
fn bad_input_is_a_clear_error() {
    let tree = "((A:1,B:1):1,C:2);";
    let ok = "tip,state,source,note\nA,x,,\nB,y,,\n";
    let opts = AsrOptions::new(ModelKind::ER);
    assert!(run_asr(tree, ok, &opts).is_ok());
    // an unterminated quote is named where it opens (it used to swallow the
    // rest of the file and be reported as "need at least two states")
    let e = run_asr(tree, "tip,state\nA,\"x\nB,y\n", &opts).unwrap_err();
    assert!(
        e.to_string()
            .contains("line 2, column 3: a quoted field opens here and is never closed"),
        "{e}"
    );
    assert!(run_asr(tree, "tip,state\n\"A\",\"x\"\"\"\nB,y\n", &opts).is_ok());
    let e = run_asr(tree, "tip,state\nA,x\nZ,y\n", &opts).unwrap_err();
    assert!(
        e.to_string()
            .contains("\"Z\" of the table is not in the tree"),
        "{e}"
    );
    let e = run_asr(tree, "tip,state\nA,x\nA,y\n", &opts).unwrap_err();
    assert!(e.to_string().contains("twice"), "{e}");
    let mut o2 = opts.clone();
    o2.state_order = Some(vec!["x".into(), "y".into()]);
    let e = run_asr(tree, "tip,state\nA,x\nB,w\n", &o2).unwrap_err();
    assert!(e.to_string().contains("unknown state label \"w\""), "{e}");
    let e = run_asr("((A:1,B:-1):1,C:2);", ok, &opts).unwrap_err();
    assert!(e.to_string().contains("line 1, column 9"), "{e}");
    let e = run_asr("((A,B),C);", ok, &opts).unwrap_err();
    assert!(e.to_string().contains("no length"), "{e}");
    let e = run_asr("((A:1,A:1):1,C:2);", ok, &opts).unwrap_err();
    assert!(e.to_string().contains("more than once"), "{e}");
    let e = run_asr(tree, "tip,state\nA,x\n", &opts).unwrap_err();
    assert!(e.to_string().contains("two states"), "{e}");
    let e = run_asr(tree, "name,state\nA,x\n", &opts).unwrap_err();
    assert!(e.to_string().contains("`tip`"), "{e}");
    let mut o3 = opts.clone();
    o3.fixed = vec![parse_fix("A,Q=x").expect("fix")];
    assert!(run_asr(tree, ok, &o3).is_err());
    o3.fixed = vec![parse_fix("99=x").expect("fix")];
    assert!(run_asr(tree, ok, &o3).is_err());
    assert!(parse_fix("A,B").is_err());
    assert!(parse_fix("=x").is_err());
    // questions without an answer are refused, each naming what is wrong
    let e = run_asr("((A:0,B:0):0,C:0);", ok, &opts).unwrap_err();
    assert!(e.to_string().contains("total branch length is zero"), "{e}");
    let e = run_asr("((A:1,B:1):1,C:inf);", ok, &opts).unwrap_err();
    assert!(e.to_string().contains("not finite"), "{e}");
    o3.fixed = vec![parse_fix("A=y").expect("fix")];
    let e = run_asr(tree, ok, &o3).unwrap_err();
    assert!(e.to_string().contains("contradicts tip A"), "{e}");
    o3.fixed = vec![
        parse_fix("A,B=x").expect("fix"),
        parse_fix("5=y").expect("fix"),
    ];
    let e = run_asr(tree, ok, &o3).unwrap_err();
    assert!(e.to_string().contains("already fixed to x"), "{e}");
    // the same fix twice is no contradiction
    o3.fixed = vec![
        parse_fix("A,B=x").expect("fix"),
        parse_fix("A,B=x").expect("fix"),
    ];
    assert!(run_asr(tree, ok, &o3).is_ok());
}

#[test]
fn run_asr_reports_every_internal_node() {
    let mut opts = AsrOptions::new(ModelKind::ER);
    opts.state_order = Some(order2());
    let r = run_asr(DATED, PRIMARY, &opts).expect("run");
    assert_eq!(r.nodes.len(), 25);
    assert_eq!(r.nodes[0].node, 27);
    assert_eq!(r.nodes[0].tips.len(), 26);
    let eumetabola = r
        .nodes
        .iter()
        .find(|n| n.label.as_deref() == Some("105"))
        .expect("105");
    assert_eq!(eumetabola.tips.len(), 12);
    // (on this order-level tree with one tip per order the ER model does not
    // recover the dissertation's 86 % asynchronous crown; see the report)
    assert!((eumetabola.probs.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    assert!((r.fit.aic - (2.0 - 2.0 * r.fit.log_likelihood)).abs() < 1e-12);
    let text = format_asr(&r);
    assert!(text.contains("log-likelihood") && text.contains("Thysanoptera"));
    let json = serde_json::to_string(&r).expect("json");
    assert!(json.contains("\"nodes\""));
    // a fixed node is reported and forced
    opts.fixed = vec![parse_fix("Thysanoptera,Diptera=sync").expect("fix")];
    let f = run_asr(DATED, PRIMARY, &opts).expect("fixed");
    assert_eq!(f.fixed[0].node, eumetabola.node);
    let n = f
        .nodes
        .iter()
        .find(|n| n.node == eumetabola.node)
        .expect("n");
    assert!((n.probs[0] - 1.0).abs() < 1e-12);
    assert!(f.fit.log_likelihood < r.fit.log_likelihood);
    assert_eq!(
        parse_fix(" 30 = async").expect("p").selector,
        NodeSelector::Ape(30)
    );
    // multifurcating random tree with unknown tips works end to end
    let t = random_tree(30, 4)
        .to_newick()
        .replacen("):", ",extra:0.5):", 1);
    let csv = "tip,state\nt1,a\nt2,b\nt3,a\nt4,b\nt5,a\n";
    let r = run_asr(&t, csv, &AsrOptions::new(ModelKind::ARD)).expect("poly");
    assert!(!r.tree_is_binary);
    assert_eq!(r.unknown_tips.len(), 26);
}
