//! Agreement with ape 5.7 / phytools 1.5-1 (fixtures made by
//! `fixtures/make_fixtures.R`) for ER and SYM models.
#![allow(clippy::needless_range_loop, clippy::identity_op, clippy::erasing_op)]
use serde_json::Value;
use springwing_phylogenetics::mk::{ModelKind, Problem, RateModel, RootPrior};
use springwing_phylogenetics::parse_newick;

fn fixtures() -> Value {
    let text = include_str!("../fixtures/r_fixtures.json");
    serde_json::from_str(text).expect("fixture json")
}

fn num(v: &Value) -> Option<f64> {
    v.as_f64()
}

fn matrix(v: &Value) -> Vec<Vec<Option<f64>>> {
    v.as_array()
        .expect("matrix")
        .iter()
        .map(|r| r.as_array().expect("row").iter().map(num).collect())
        .collect()
}

/// Row-major Q from R's off-diagonal entries (the diagonal is recomputed).
fn q_from(v: &Value) -> Vec<f64> {
    let m = matrix(v);
    let k = m.len();
    let mut q = vec![0.0; k * k];
    for i in 0..k {
        let mut s = 0.0;
        for j in 0..k {
            if i != j {
                let x = m[i][j].unwrap_or(0.0);
                q[i * k + j] = x;
                s += x;
            }
        }
        q[i * k + i] = -s;
    }
    q
}

struct Case {
    name: String,
    tree: springwing_phylogenetics::Tree,
    states: Vec<String>,
    liks: Vec<Vec<f64>>,
    models: Vec<Value>,
}

fn cases() -> Vec<Case> {
    let f = fixtures();
    f["cases"]
        .as_array()
        .expect("cases")
        .iter()
        .map(|c| {
            let tree = parse_newick(c["newick"].as_str().expect("newick")).expect("parse");
            let labels: Vec<String> = c["tip_labels"]
                .as_array()
                .expect("labels")
                .iter()
                .map(|x| x.as_str().expect("label").to_string())
                .collect();
            assert_eq!(tree.tip_labels(), labels, "ape tip order");
            assert_eq!(
                tree.n_internal() as u64,
                c["n_internal"].as_u64().expect("n")
            );
            Case {
                name: c["name"].as_str().expect("name").to_string(),
                tree,
                states: c["states"]
                    .as_array()
                    .expect("states")
                    .iter()
                    .map(|x| x.as_str().expect("s").to_string())
                    .collect(),
                liks: matrix(&c["tip_liks"])
                    .into_iter()
                    .map(|r| r.into_iter().map(|x| x.expect("lik")).collect())
                    .collect(),
                models: c["models"].as_array().expect("models").clone(),
            }
        })
        .collect()
}

#[test]
fn fixture_set_is_complete() {
    let cs = cases();
    assert!(cs.len() >= 9);
    assert!(cs.iter().any(|c| c.name.starts_with("misof2014")));
    let with_unknown = cs
        .iter()
        .filter(|c| c.liks.iter().any(|r| r.iter().sum::<f64>() > 1.0))
        .count();
    assert!(with_unknown >= 4);
}

#[test]
fn loglik_at_r_rates_matches_fitmk_and_ace() {
    for c in cases() {
        let p = Problem::new(&c.tree, c.states.clone(), &c.liks, &[]).expect("problem");
        let k = c.states.len() as f64;
        for m in &c.models {
            let q = q_from(&m["fitmk_q"]);
            let ll = p.log_likelihood(&q, &RootPrior::Equal);
            let r = m["fitmk_loglik"].as_f64().expect("ll");
            assert!(
                (ll - r).abs() < 1e-6,
                "{} {}: {ll} vs fitMk {r}",
                c.name,
                m["model"]
            );
            let qf = q_from(&m["fitzjohn_q"]);
            let llf = p.log_likelihood(&qf, &RootPrior::FitzJohn);
            let rf = m["fitzjohn_loglik"].as_f64().expect("llf");
            assert!(
                (llf - rf).abs() < 1e-6,
                "{} FitzJohn: {llf} vs {rf}",
                c.name
            );
            if let Some(a) = m.get("ace_loglik").and_then(|x| x.as_f64()) {
                let qa = q_from(&m["ace_q"]);
                let lla = p.log_likelihood(&qa, &RootPrior::Equal) + k.ln();
                assert!((lla - a).abs() < 1e-6, "{}: ape {lla} vs {a}", c.name);
            }
        }
    }
}

#[test]
fn marginals_at_r_rates_match_rerooting_and_ace() {
    for c in cases() {
        let p = Problem::new(&c.tree, c.states.clone(), &c.liks, &[]).expect("problem");
        for m in &c.models {
            let q = q_from(&m["rerooting_q"]);
            let marg = p.marginals(&q, &RootPrior::Equal);
            let r = matrix(&m["rerooting_marginals"]);
            assert_eq!(r.len(), c.tree.n_internal());
            for (i, row) in r.iter().enumerate() {
                let v = c.tree.n_tips + i;
                for (j, x) in row.iter().enumerate() {
                    let d = (marg.probs[v][j] - x.expect("p")).abs();
                    assert!(d < 1e-6, "{} {} node {}: {d}", c.name, m["model"], v + 1);
                }
            }
            if let Some(am) = m.get("ace_marginals") {
                let q = q_from(&m["ace_q"]);
                let marg = p.marginals(&q, &RootPrior::Equal);
                for (i, row) in matrix(am).iter().enumerate() {
                    let v = c.tree.n_tips + i;
                    for (j, x) in row.iter().enumerate() {
                        let d = (marg.probs[v][j] - x.expect("p")).abs();
                        assert!(d < 1e-6, "{} ace node {}: {d}", c.name, v + 1);
                    }
                }
            }
        }
    }
}

#[test]
fn ml_fit_matches_r() {
    for c in cases() {
        let p = Problem::new(&c.tree, c.states.clone(), &c.liks, &[]).expect("problem");
        let k = c.states.len();
        for m in &c.models {
            let kind = ModelKind::parse(m["model"].as_str().expect("model")).expect("kind");
            let fit = p
                .fit(&RateModel::new(kind, k), &RootPrior::Equal)
                .expect("fit");
            let r = m["fitmk_loglik"].as_f64().expect("ll");
            // our optimum is never worse than R's, and agrees to 1e-6
            assert!(
                fit.log_likelihood > r - 1e-6,
                "{} {kind:?}: {} < {r}",
                c.name,
                fit.log_likelihood
            );
            assert!(
                (fit.log_likelihood - r).abs() < 1e-6,
                "{} {kind:?}: {} vs {r}",
                c.name,
                fit.log_likelihood
            );
            // rates: relative 1e-3 where R's rate is clearly non-zero
            let rq = q_from(&m["fitmk_q"]);
            let scale = rq.iter().cloned().fold(0.0, f64::max);
            let q = fit.q_flat();
            for i in 0..k {
                for j in 0..k {
                    if i != j {
                        let (a, b) = (q[i * k + j], rq[i * k + j]);
                        assert!(
                            (a - b).abs() <= 1e-3 * b.abs() + 1e-4 * scale,
                            "{} {kind:?} q[{i}][{j}] {a} vs {b}",
                            c.name
                        );
                    }
                }
            }
            // marginals at our own ML rates vs R's (rate differences are tiny)
            let marg = p.marginals(&q, &RootPrior::Equal);
            let rm = matrix(&m["rerooting_marginals"]);
            for (i, row) in rm.iter().enumerate() {
                for (j, x) in row.iter().enumerate() {
                    let d = (marg.probs[c.tree.n_tips + i][j] - x.expect("p")).abs();
                    assert!(
                        d < 1e-6,
                        "{} {kind:?} node {}: {d}",
                        c.name,
                        c.tree.n_tips + i + 1
                    );
                }
            }
            // FitzJohn root
            let fz = p
                .fit(&RateModel::new(kind, k), &RootPrior::FitzJohn)
                .expect("fitz");
            let rf = m["fitzjohn_loglik"].as_f64().expect("llf");
            assert!(
                (fz.log_likelihood - rf).abs() < 1e-6 || fz.log_likelihood > rf,
                "{} FitzJohn {} vs {rf}",
                c.name,
                fz.log_likelihood
            );
        }
    }
}
