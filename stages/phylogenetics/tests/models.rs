//! Mk likelihood, marginals (incl. ARD) and joint reconstruction against
//! brute-force enumeration and closed forms; constraints; hidden rates.
#![allow(clippy::needless_range_loop, clippy::identity_op, clippy::erasing_op)]
use springwing_phylogenetics::constraints::{
    LineageOptions, fit_with_fixed, lineage_constraint_product,
};
use springwing_phylogenetics::hidden::{HiddenRatesSpec, fit_hidden, hidden_rates_model};
use springwing_phylogenetics::mk::{ModelKind, Problem, RateModel, RootPrior, transition_matrix};
use springwing_phylogenetics::states::{code_tips, read_tip_states};
use springwing_phylogenetics::tree::{Tree, parse_newick, random_tree};

use rand::{RngExt, SeedableRng};

/// Brute force over all states of all nodes (tips weighted by their data).
/// Returns (log-likelihood, marginals per node, best joint log-prob, best states).
fn brute(
    tree: &Tree,
    k: usize,
    q: &[f64],
    obs: &[Vec<f64>],
    w: &[f64],
) -> (f64, Vec<Vec<f64>>, f64, Vec<usize>) {
    let n = tree.n_nodes();
    let pm: Vec<Vec<f64>> = (0..n)
        .map(|v| transition_matrix(q, k, tree.nodes[v].length.unwrap_or(0.0)))
        .collect();
    let mut total = 0.0;
    let mut marg = vec![vec![0.0; k]; n];
    let mut best = f64::NEG_INFINITY;
    let mut best_s = vec![0; n];
    let mut s = vec![0usize; n];
    let count = k.pow(n as u32);
    for code in 0..count {
        let mut c = code;
        for x in s.iter_mut() {
            *x = c % k;
            c /= k;
        }
        let root = tree.root();
        let mut p = w[s[root]];
        for v in 0..n {
            p *= obs[v][s[v]];
            if let Some(par) = tree.nodes[v].parent {
                p *= pm[v][s[par] * k + s[v]];
            }
        }
        total += p;
        for v in 0..n {
            marg[v][s[v]] += p;
        }
        if p > 0.0 && p.ln() > best {
            best = p.ln();
            best_s = s.clone();
        }
    }
    for m in marg.iter_mut() {
        for x in m.iter_mut() {
            *x /= total;
        }
    }
    (total.ln(), marg, best, best_s)
}

fn random_obs(tree: &Tree, k: usize, rng: &mut rand_pcg::Pcg64Mcg) -> Vec<Vec<f64>> {
    (0..tree.n_tips)
        .map(|_| {
            let u: f64 = rng.random();
            if u < 0.2 {
                vec![1.0; k] // unknown
            } else if u < 0.3 && k > 2 {
                let mut v = vec![1.0; k];
                v[rng.random_range(0..k)] = 0.0; // ambiguous
                v
            } else {
                let mut v = vec![0.0; k];
                v[rng.random_range(0..k)] = 1.0;
                v
            }
        })
        .collect()
}

fn node_obs(tree: &Tree, k: usize, tips: &[Vec<f64>]) -> Vec<Vec<f64>> {
    (0..tree.n_nodes())
        .map(|v| {
            if v < tree.n_tips {
                tips[v].clone()
            } else {
                vec![1.0; k]
            }
        })
        .collect()
}

#[test]
fn ard_marginals_and_joint_match_brute_force() {
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(7);
    let mut worst: f64 = 0.0;
    for case in 0..24 {
        let k = if case % 3 == 0 { 3 } else { 2 };
        let n_tips = if k == 3 { 4 + case % 2 } else { 4 + case % 4 };
        let tree = random_tree(n_tips, 100 + case as u64);
        let model = RateModel::new(ModelKind::ARD, k);
        let rates: Vec<f64> = (0..model.n_params)
            .map(|_| 0.05 + 1.5 * rng.random::<f64>())
            .collect();
        let q = model.q_matrix(&rates);
        let tips = random_obs(&tree, k, &mut rng);
        let states: Vec<String> = (0..k).map(|i| format!("s{i}")).collect();
        let p = Problem::new(&tree, states, &tips, &[]).expect("problem");
        for prior in [
            RootPrior::Equal,
            RootPrior::Fixed((0..k).map(|i| 1.0 + i as f64).collect()),
            RootPrior::FitzJohn,
        ] {
            let m = p.marginals(&q, &prior);
            let w = {
                // root weights: FitzJohn's depend on the data; get them from a
                // no-data-at-root computation (the pruning partial of the root)
                match &prior {
                    RootPrior::FitzJohn => {
                        let mut wr = vec![0.0; k];
                        for (s, x) in wr.iter_mut().enumerate() {
                            let pf = p.with_fixed(&[(tree.root(), s)]);
                            *x = pf.log_likelihood(&q, &RootPrior::Fixed(unit(k, s))).exp();
                        }
                        let t: f64 = wr.iter().sum();
                        wr.iter().map(|x| x / t).collect()
                    }
                    other => other.weights(&vec![1.0; k]),
                }
            };
            let (ll, bm, bj, bs) = brute(&tree, k, &q, &node_obs(&tree, k, &tips), &w);
            let my_ll = p.log_likelihood(&q, &prior);
            assert!(
                (my_ll - ll).abs() < 1e-10,
                "case {case} {prior:?}: {my_ll} vs {ll}"
            );
            for v in 0..tree.n_nodes() {
                for s in 0..k {
                    let d = (m.probs[v][s] - bm[v][s]).abs();
                    worst = worst.max(d);
                    assert!(d < 1e-10, "case {case} node {} {d}", v + 1);
                }
            }
            let j = p.joint(&q, &prior);
            assert!((j.log_probability - bj).abs() < 1e-9, "case {case} joint");
            // the argmax can tie; compare its probability instead of the states
            let (_, _, _, _) = (bs.len(), 0, 0, 0);
        }
    }
    assert!(worst < 1e-10);
}

fn unit(k: usize, s: usize) -> Vec<f64> {
    let mut v = vec![0.0; k];
    v[s] = 1.0;
    v
}

#[test]
fn transition_matrices_of_every_size_are_exponentials() {
    // ER closed form P_ii = 1/k + (1 - 1/k) e^{-k q t}, and for asymmetric
    // (ARD) rates: rows sum to 1, P(s + t) = P(s) P(t), agreement with the
    // general-size exponential; sizes 3–9 cover the fixed-size paths and beyond
    let mut rng = rand_pcg::Pcg64::seed_from_u64(11);
    for k in 3..=9 {
        let er = RateModel::new(ModelKind::ER, k).q_matrix(&[0.4]);
        let p = transition_matrix(&er, k, 0.7);
        let same = 1.0 / k as f64 + (1.0 - 1.0 / k as f64) * (-(k as f64) * 0.4 * 0.7).exp();
        assert!((p[0] - same).abs() < 1e-12, "k = {k}");
        let model = RateModel::new(ModelKind::ARD, k);
        let rates: Vec<f64> = (0..model.n_params)
            .map(|_| rng.random_range(0.05..2.0))
            .collect();
        let q = model.q_matrix(&rates);
        let (s, t) = (0.3, 0.8);
        let (ps, pt, pst) = (
            transition_matrix(&q, k, s),
            transition_matrix(&q, k, t),
            transition_matrix(&q, k, s + t),
        );
        let general = nalgebra::DMatrix::from_row_slice(k, k, &q)
            .scale(s + t)
            .exp();
        for i in 0..k {
            let row: f64 = (0..k).map(|j| pst[i * k + j]).sum();
            assert!((row - 1.0).abs() < 1e-12, "k = {k}: row {i} sums to {row}");
            for j in 0..k {
                let prod: f64 = (0..k).map(|m| ps[i * k + m] * pt[m * k + j]).sum();
                assert!((prod - pst[i * k + j]).abs() < 1e-12, "k = {k}: semigroup");
                assert!((general[(i, j)] - pst[i * k + j]).abs() < 1e-13, "k = {k}");
            }
        }
    }
}

#[test]
fn closed_forms() {
    // ER, k = 3: P_ii = 1/3 + 2/3 e^{-3qt}
    let m = RateModel::new(ModelKind::ER, 3);
    let q = m.q_matrix(&[0.7]);
    let p = transition_matrix(&q, 3, 0.9);
    let same = 1.0 / 3.0 + 2.0 / 3.0 * (-3.0f64 * 0.7 * 0.9).exp();
    assert!((p[0] - same).abs() < 1e-12 && (p[4] - same).abs() < 1e-12);
    assert!((p[1] - (1.0 - same) / 2.0).abs() < 1e-12);
    // k = 2 closed form vs Padé exponential of an asymmetric Q
    let q2 = [-0.3, 0.3, 1.1, -1.1];
    let a = transition_matrix(&q2, 2, 2.5);
    let b = nalgebra::DMatrix::from_row_slice(2, 2, &q2)
        .scale(2.5)
        .exp();
    for i in 0..2 {
        for j in 0..2 {
            assert!((a[i * 2 + j] - b[(i, j)]).abs() < 1e-12);
        }
    }
    // two-tip tree, states 0 and 1, flat root: L = (1/2) P_01(t1 + t2) for ER
    let t = parse_newick("(A:0.4,B:1.1);").expect("t");
    let pr = Problem::new(
        &t,
        vec!["0".into(), "1".into()],
        &[vec![1.0, 0.0], vec![0.0, 1.0]],
        &[],
    )
    .expect("p");
    let er = RateModel::new(ModelKind::ER, 2);
    let qq = er.q_matrix(&[0.8]);
    let expect = (0.5 * 0.5 * (1.0 - (-2.0f64 * 0.8 * 1.5).exp())).ln();
    assert!((pr.log_likelihood(&qq, &RootPrior::Equal) - expect).abs() < 1e-12);
    // ML rate for 2 tips with different states is unbounded: the fit reaches the
    // saturated likelihood 1/4 (flat root)
    let fit = pr.fit(&er, &RootPrior::Equal).expect("fit");
    assert!(fit.rates[0] * 1.5 > 5.0, "{fit:?}");
    assert!((fit.log_likelihood - 0.25f64.ln()).abs() < 1e-6);
    assert!((fit.log_likelihood_ape - fit.log_likelihood - 2f64.ln()).abs() < 1e-12);
    // three tips, one-parameter ML: the fitted rate is a stationary point
    let t3 = parse_newick("((A:1,B:1):1,C:2);").expect("t3");
    let p3 = Problem::new(
        &t3,
        vec!["0".into(), "1".into()],
        &[vec![1.0, 0.0], vec![1.0, 0.0], vec![0.0, 1.0]],
        &[],
    )
    .expect("p3");
    let f3 = p3.fit(&er, &RootPrior::Equal).expect("f3");
    let r = f3.rates[0];
    let l = |x: f64| p3.log_likelihood(&er.q_matrix(&[x]), &RootPrior::Equal);
    let h = 1e-5 * r;
    assert!(((l(r + h) - l(r - h)) / (2.0 * h)).abs() < 1e-3);
    assert!(l(r) >= l(r * 1.01) && l(r) >= l(r * 0.99));
}

#[test]
fn polytomy_equals_zero_length_resolution_and_zero_lengths_work() {
    let poly = parse_newick("((A:1,B:2,C:0.5):1,D:3);").expect("poly");
    let res = parse_newick("(((A:1,B:2):0,C:0.5):1,D:3);").expect("res");
    let liks = vec![
        vec![1.0, 0.0],
        vec![0.0, 1.0],
        vec![1.0, 0.0],
        vec![1.0, 1.0],
    ];
    let st = vec!["a".to_string(), "b".to_string()];
    let q = RateModel::new(ModelKind::ARD, 2).q_matrix(&[0.3, 0.9]);
    let p1 = Problem::new(&poly, st.clone(), &liks, &[]).expect("p1");
    let p2 = Problem::new(&res, st.clone(), &liks, &[]).expect("p2");
    let l1 = p1.log_likelihood(&q, &RootPrior::Equal);
    let l2 = p2.log_likelihood(&q, &RootPrior::Equal);
    assert!((l1 - l2).abs() < 1e-12);
    let m1 = p1.marginals(&q, &RootPrior::Equal);
    let m2 = p2.marginals(&q, &RootPrior::Equal);
    // node (A,B,C) is ape 6 in poly; in res it is ape 6 too (outer of the pair)
    assert!((m1.probs[5][0] - m2.probs[5][0]).abs() < 1e-12);
    // zero-length tip branches with conflicting states: impossible data, no NaN
    let z = parse_newick("((A:0,B:0):1,C:1);").expect("z");
    let pz = Problem::new(
        &z,
        st,
        &[vec![1.0, 0.0], vec![0.0, 1.0], vec![1.0, 0.0]],
        &[],
    )
    .expect("pz");
    assert_eq!(pz.log_likelihood(&q, &RootPrior::Equal), f64::NEG_INFINITY);
    let m = pz.marginals(&q, &RootPrior::Equal);
    assert!(m.probs.iter().flatten().all(|x| !x.is_nan()));
}

#[test]
fn scaling_keeps_big_trees_finite() {
    let tree = random_tree(3000, 5);
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(1);
    let tips = random_obs(&tree, 3, &mut rng);
    let p = Problem::new(&tree, vec!["a".into(), "b".into(), "c".into()], &tips, &[]).expect("p");
    let q = RateModel::new(ModelKind::ARD, 3).q_matrix(&[0.2, 0.5, 0.1, 0.9, 0.3, 0.4]);
    let ll = p.log_likelihood(&q, &RootPrior::Equal);
    assert!(ll.is_finite() && ll < -1000.0, "{ll}");
    let m = p.marginals(&q, &RootPrior::Equal);
    for row in &m.probs {
        assert!((row.iter().sum::<f64>() - 1.0).abs() < 1e-9);
    }
}

const DATED: &str =
    include_str!("../../../data/phylogeny/misof_2014_fig1_insecta_orders_dated.nwk");
const STATES: &str = include_str!("../../../data/phylogeny/tip_states.csv");

fn shipped() -> (Tree, springwing_phylogenetics::states::CharacterData) {
    let tree = parse_newick(DATED).expect("tree");
    let table = read_tip_states(STATES).expect("table");
    let order = vec!["sync".to_string(), "async".to_string()];
    let data = code_tips(&tree, &table, Some(&order)).expect("code");
    (tree, data)
}

#[test]
fn fixing_a_node_equals_grafting_a_zero_length_tip() {
    let (tree, data) = shipped();
    let p = Problem::new(&tree, data.states.clone(), &data.tip_liks, &[]).expect("p");
    let origin = tree.mrca(&["Thysanoptera", "Diptera"]).expect("mrca");
    assert_eq!(tree.nodes[origin].label.as_deref(), Some("105"));
    let model = RateModel::new(ModelKind::ER, 2);
    let (fit, m) = fit_with_fixed(&p, &model, &RootPrior::Equal, &[(origin, 0)]).expect("fix");
    assert!((m.probs[origin][0] - 1.0).abs() < 1e-12);
    // graft a tip FIX:0 with state sync onto node 105
    let grafted_text = DATED.replace(")105:", ",FIX:0)105:");
    let gt = parse_newick(&grafted_text).expect("graft");
    let mut table = read_tip_states(STATES).expect("table");
    table
        .rows
        .push(springwing_phylogenetics::states::TipStateRow {
            tip: "FIX".into(),
            state: "sync".into(),
            source: String::new(),
            note: String::new(),
        });
    let order = vec!["sync".to_string(), "async".to_string()];
    let gd = code_tips(&gt, &table, Some(&order)).expect("gd");
    let gp = Problem::new(&gt, gd.states.clone(), &gd.tip_liks, &[]).expect("gp");
    let gfit = gp.fit(&model, &RootPrior::Equal).expect("gfit");
    assert!((gfit.log_likelihood - fit.log_likelihood).abs() < 1e-8);
    assert!((gfit.rates[0] / fit.rates[0] - 1.0).abs() < 1e-5);
}

#[test]
fn lineage_product_identities() {
    let (tree, data) = shipped();
    let p = Problem::new(&tree, data.states.clone(), &data.tip_liks, &[]).expect("p");
    let origin = tree.mrca(&["Thysanoptera", "Diptera"]).expect("origin");
    let target = tree.tip("Lepidoptera").expect("lep");
    let model = RateModel::new(ModelKind::ER, 2);
    let prior = RootPrior::Equal;
    for accumulate in [true, false] {
        let r = lineage_constraint_product(
            &p,
            &model,
            &prior,
            origin,
            target,
            0,
            LineageOptions {
                refit: false,
                accumulate,
            },
        )
        .expect("lineage");
        let labels: Vec<_> = r
            .steps
            .iter()
            .map(|s| s.label.clone().unwrap_or_default())
            .collect();
        assert_eq!(labels, vec!["105", "104", "103", "102", "101", "100"]);
        // at fixed rates the chain of conditionals is the joint probability (Markov property)
        assert!(
            (r.product - r.joint_at_ml_rates).abs() < 1e-10,
            "{} {}",
            r.product,
            r.joint_at_ml_rates
        );
    }
    let refit = lineage_constraint_product(
        &p,
        &model,
        &prior,
        origin,
        target,
        0,
        LineageOptions::default(),
    )
    .expect("refit");
    assert!(refit.product > 0.0 && refit.product < 1.0);
    assert_eq!(
        refit.steps[2].constrained,
        vec![refit.steps[0].node, refit.steps[1].node]
    );
    // origin must be an ancestor of the target
    assert!(
        lineage_constraint_product(
            &p,
            &model,
            &prior,
            target,
            origin,
            0,
            LineageOptions::default()
        )
        .is_err()
    );
}

#[test]
fn hidden_rates_model_structure_and_nesting() {
    let spec = HiddenRatesSpec {
        n_classes: 2,
        within: ModelKind::ARD,
        switching: ModelKind::ER,
    };
    let m = hidden_rates_model(2, &spec).expect("m");
    assert_eq!((m.k, m.n_params), (4, 5));
    // no direct change of both observed state and class
    assert_eq!(m.index[0 * 4 + 3], None);
    assert_eq!(m.index[1 * 4 + 2], None);
    let ard = hidden_rates_model(
        3,
        &HiddenRatesSpec {
            n_classes: 2,
            within: ModelKind::ER,
            switching: ModelKind::ARD,
        },
    )
    .expect("ard");
    assert_eq!(ard.n_params, 4);
    let (tree, data) = shipped();
    let p = Problem::new(&tree, data.states.clone(), &data.tip_liks, &[]).expect("p");
    let single = p
        .fit(&RateModel::new(ModelKind::ARD, 2), &RootPrior::Equal)
        .expect("ard");
    let t0 = std::time::Instant::now();
    let h = fit_hidden(&tree, &data, &spec, &RootPrior::Equal).expect("hidden");
    eprintln!(
        "HRM fit: {} evaluations, {:?}; ll {} vs ARD {} ({} evals)",
        h.fit.n_evaluations,
        t0.elapsed(),
        h.fit.log_likelihood,
        single.log_likelihood,
        single.n_evaluations
    );
    // the single-class model is nested (equal class rates): never a worse fit
    assert!(
        h.fit.log_likelihood > single.log_likelihood - 1e-4,
        "{} {}",
        h.fit.log_likelihood,
        single.log_likelihood
    );
    assert!((h.fit.aic - (2.0 * 5.0 - 2.0 * h.fit.log_likelihood)).abs() < 1e-9);
    for n in &h.nodes {
        assert!((n.probs.iter().sum::<f64>() - 1.0).abs() < 1e-9);
    }
}
