//! Benchmark: marginal ancestral-state reconstruction on a 10,000-tip random tree.
//!
//! `cargo bench -p springwing-phylogenetics --bench marginal_10k`
//! Prints the median of several runs of (a) the ER ML fit plus marginals of
//! every node (what `ape::ace` does), (b) marginals alone at a fixed Q, for
//! k = 2 (closed-form P(t)) and k = 3 (Padé exponential). Target: (a) ≤ 0.5 s.
use springwing_phylogenetics::mk::{ModelKind, Problem, RateModel, RootPrior};
use springwing_phylogenetics::simmap::simulate_histories;
use springwing_phylogenetics::tree::random_tree;
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let n = 10_000;
    let tree = random_tree(n, 2024);
    for k in [2usize, 3] {
        let states: Vec<String> = (0..k).map(|i| format!("s{i}")).collect();
        // simulate tip states under ER with about 0.3 changes per unit length
        let unknown = vec![vec![1.0; k]; n];
        let p0 = Problem::new(&tree, states.clone(), &unknown, &[]).expect("problem");
        let er = RateModel::new(ModelKind::ER, k);
        let q = er.q_matrix(&[0.3 / (k as f64 - 1.0)]);
        let h = &simulate_histories(&p0, &q, &RootPrior::Equal, 1, 7)[0];
        let tips: Vec<Vec<f64>> = (0..n)
            .map(|i| {
                let mut v = vec![0.0; k];
                v[h.node_states[i]] = 1.0;
                v
            })
            .collect();
        let p = Problem::new(&tree, states, &tips, &[]).expect("problem");
        let mut fit_times = Vec::new();
        let mut marg_times = Vec::new();
        let mut evals = 0;
        for _ in 0..5 {
            let t0 = Instant::now();
            let fit = p.fit(&er, &RootPrior::Equal).expect("fit");
            let m = p.marginals(&fit.q_flat(), &RootPrior::Equal);
            fit_times.push(t0.elapsed().as_secs_f64());
            std::hint::black_box(&m);
            evals = fit.n_evaluations;
            let t1 = Instant::now();
            let m = p.marginals(&fit.q_flat(), &RootPrior::Equal);
            marg_times.push(t1.elapsed().as_secs_f64());
            std::hint::black_box(&m);
        }
        println!(
            "k={k} n_tips={n}: ER fit + marginals median {:.3} s ({evals} likelihood evaluations); marginals at fixed Q median {:.4} s",
            median(fit_times),
            median(marg_times)
        );
    }
}
