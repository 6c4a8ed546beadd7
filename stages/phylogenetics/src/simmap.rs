//! Stochastic character mapping (Nielsen 2002; Huelsenbeck et al. 2003), as
//! phytools' `make.simmap(Q = "empirical")`: with the rate matrix fixed (usually
//! at its ML value), node states are drawn from their joint posterior (root from
//! its marginal, then each child given its parent), and the history along each
//! branch is drawn conditional on its end states by uniformization (exact).
//! Seeded with a PCG stream (`rand_pcg::Pcg64Mcg`), so results are reproducible.
//!
//! Also the analytic expected number of each kind of transition (Minin &
//! Suchard 2008 via the Van Loan block-matrix exponential), to check the
//! simulations and to report without Monte-Carlo error.
use crate::mk::{Problem, RootPrior, transition_matrix};
use crate::tree::NodeId;
use crate::{PhyloError, Result};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;
use serde::Serialize;
use std::collections::BTreeMap;

/// One change of state on a branch.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Transition {
    /// Node id (ape number − 1) at the lower end of the branch.
    pub node: NodeId,
    pub from: usize,
    pub to: usize,
    /// Distance from the root.
    pub depth: f64,
}

/// One simulated history.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct History {
    /// State of every node (ape number − 1).
    pub node_states: Vec<usize>,
    pub transitions: Vec<Transition>,
}

/// Draw one history conditional on the data.
pub(crate) struct Sampler<'p, 'a> {
    problem: &'p Problem<'a>,
    k: usize,
    pm: Vec<f64>,
    partial: Vec<f64>,
    root_post: Vec<f64>,
    mu: f64,
    r: Vec<f64>,
    depths: Vec<f64>,
}

impl<'p, 'a> Sampler<'p, 'a> {
    pub(crate) fn new(problem: &'p Problem<'a>, q: &[f64], prior: &RootPrior) -> Self {
        let k = problem.k;
        let tp = problem.two_pass(q, prior);
        let root = problem.tree.root();
        let mut root_post: Vec<f64> = (0..k)
            .map(|j| tp.root_w[j] * tp.pr.partial[root * k + j])
            .collect();
        crate::asr::normalize(&mut root_post);
        let mu = (0..k).map(|i| -q[i * k + i]).fold(0.0, f64::max);
        let mut r = vec![0.0; k * k];
        for i in 0..k {
            for j in 0..k {
                r[i * k + j] = if mu > 0.0 {
                    q[i * k + j] / mu + if i == j { 1.0 } else { 0.0 }
                } else if i == j {
                    1.0
                } else {
                    0.0
                };
            }
        }
        Sampler {
            problem,
            k,
            pm: tp.pm,
            partial: tp.pr.partial,
            root_post,
            mu,
            r,
            depths: problem.tree.depths(),
        }
    }

    fn draw(rng: &mut Pcg64Mcg, w: &[f64]) -> usize {
        let s: f64 = w.iter().sum();
        let mut u = rng.random::<f64>() * s;
        for (i, &x) in w.iter().enumerate() {
            if u < x {
                return i;
            }
            u -= x;
        }
        w.iter().rposition(|&x| x > 0.0).unwrap_or(0)
    }

    pub(crate) fn sample(&self, rng: &mut Pcg64Mcg) -> History {
        let k = self.k;
        let tree = self.problem.tree;
        let n = tree.n_nodes();
        let mut st = vec![0usize; n];
        let root = tree.root();
        st[root] = Self::draw(rng, &self.root_post);
        let mut transitions = Vec::new();
        let mut w = vec![0.0; k];
        for &v in &self.problem.pre {
            let Some(p) = tree.nodes[v].parent else {
                continue;
            };
            let a = st[p];
            let pmv = &self.pm[v * k * k..(v + 1) * k * k];
            for j in 0..k {
                w[j] = pmv[a * k + j] * self.partial[v * k + j];
            }
            let b = Self::draw(rng, &w);
            st[v] = b;
            self.branch(rng, v, a, b, pmv[a * k + b], &mut transitions);
        }
        History {
            node_states: st,
            transitions,
        }
    }

    /// Uniformization sampling of a path on the branch above `v` from a to b.
    fn branch(
        &self,
        rng: &mut Pcg64Mcg,
        v: NodeId,
        a: usize,
        b: usize,
        pab: f64,
        out: &mut Vec<Transition>,
    ) {
        let k = self.k;
        let t = self.problem.lengths[v];
        if t == 0.0 || self.mu == 0.0 || pab <= 0.0 {
            return;
        }
        let mt = self.mu * t;
        // row vector e_a R^n, and P(N = n | a, b)
        let u = rng.random::<f64>() * pab;
        let mut row = vec![0.0; k];
        row[a] = 1.0;
        let mut pois = (-mt).exp();
        let mut cum = 0.0;
        let mut nj = 0usize;
        let mut rows: Vec<Vec<f64>> = vec![row.clone()];
        loop {
            cum += pois * rows[nj][b];
            if cum >= u || nj >= 100_000 {
                break;
            }
            let prev = &rows[nj];
            let mut next = vec![0.0; k];
            for i in 0..k {
                if prev[i] != 0.0 {
                    for j in 0..k {
                        next[j] += prev[i] * self.r[i * k + j];
                    }
                }
            }
            rows.push(next);
            nj += 1;
            pois *= mt / nj as f64;
            if pois == 0.0 && nj as f64 > mt {
                break;
            }
        }
        if nj == 0 {
            return;
        }
        // columns R^m e_b for m = 0..nj
        let mut cols: Vec<Vec<f64>> = Vec::with_capacity(nj + 1);
        let mut c = vec![0.0; k];
        c[b] = 1.0;
        cols.push(c);
        for m in 1..=nj {
            let prev = &cols[m - 1];
            let mut next = vec![0.0; k];
            for i in 0..k {
                for j in 0..k {
                    next[i] += self.r[i * k + j] * prev[j];
                }
            }
            cols.push(next);
        }
        let mut times: Vec<f64> = (0..nj).map(|_| rng.random::<f64>() * t).collect();
        times.sort_by(f64::total_cmp);
        let d0 = self.depths[v] - t;
        let mut x = a;
        let mut w = vec![0.0; k];
        for (m, &tm) in times.iter().enumerate() {
            let rem = nj - m - 1;
            for y in 0..k {
                w[y] = self.r[x * k + y] * cols[rem][y];
            }
            let y = Self::draw(rng, &w);
            if y != x {
                out.push(Transition {
                    node: v,
                    from: x,
                    to: y,
                    depth: d0 + tm,
                });
            }
            x = y;
        }
    }
}

/// Simulate `n` histories with a seed.
pub fn simulate_histories(
    problem: &Problem,
    q: &[f64],
    prior: &RootPrior,
    n: usize,
    seed: u64,
) -> Vec<History> {
    let s = Sampler::new(problem, q, prior);
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    (0..n).map(|_| s.sample(&mut rng)).collect()
}

/// Options for [`stochastic_map`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SimmapOptions {
    pub n_sims: usize,
    pub seed: u64,
    /// The ancestral state (e.g. sync) ...
    pub from: usize,
    /// ... and the derived one (e.g. async) whose origins are counted.
    pub to: usize,
}

/// Distribution of a count over simulations.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CountDistribution {
    pub from: String,
    pub to: String,
    pub mean: f64,
    pub sd: f64,
    /// (count, fraction of simulations).
    pub histogram: Vec<(usize, f64)>,
    /// Analytic expectation (no Monte-Carlo error).
    pub expected_analytic: f64,
}

/// Where the single origin lies, among simulations with exactly one from→to change.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OriginBranch {
    /// ape number of the node below the branch.
    pub node: usize,
    pub tips: Vec<String>,
    /// Fraction of all simulations with their single origin on this branch.
    pub fraction: f64,
    pub mean_depth: f64,
    /// Tree height minus depth (age before present on an ultrametric tree).
    pub mean_age: f64,
}

/// Summary of a stochastic mapping run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SimmapSummary {
    pub states: Vec<String>,
    pub n_sims: usize,
    pub seed: u64,
    pub q: Vec<Vec<f64>>,
    /// Fraction of simulations with each root state.
    pub root_state: Vec<f64>,
    /// One entry per ordered pair of distinct states.
    pub counts: Vec<CountDistribution>,
    /// P(exactly one from→to change anywhere).
    pub p_exactly_one_gain: f64,
    /// P(root in `from` and exactly one from→to change): a single origin.
    pub p_single_origin: f64,
    /// Branches carrying the single origin (simulations with root = from and one gain).
    pub origin_branches: Vec<OriginBranch>,
    /// Mean age of the single origin over those simulations.
    pub mean_origin_age: Option<f64>,
    /// Mean time spent in each state, summed over the tree.
    pub mean_dwell: Vec<f64>,
}

/// Run stochastic mapping and summarise it.
pub fn stochastic_map(
    problem: &Problem,
    q: &[f64],
    prior: &RootPrior,
    opts: &SimmapOptions,
) -> Result<SimmapSummary> {
    let k = problem.k;
    if opts.from >= k || opts.to >= k || opts.from == opts.to || opts.n_sims == 0 {
        return Err(PhyloError::Model("bad stochastic-mapping options".into()));
    }
    let tree = problem.tree;
    let hist = simulate_histories(problem, q, prior, opts.n_sims, opts.seed);
    let ns = opts.n_sims as f64;
    let height = tree.height();
    let root = tree.root();
    let mut root_state = vec![0.0; k];
    let mut counts: BTreeMap<(usize, usize), Vec<usize>> = BTreeMap::new();
    let mut origin: BTreeMap<NodeId, (usize, f64)> = BTreeMap::new();
    let mut n_one = 0usize;
    let mut n_single = 0usize;
    let mut age_sum = 0.0;
    let mut dwell = vec![0.0; k];
    let depths = tree.depths();
    for h in &hist {
        root_state[h.node_states[root]] += 1.0 / ns;
        let mut c = vec![0usize; k * k];
        for t in &h.transitions {
            c[t.from * k + t.to] += 1;
        }
        for i in 0..k {
            for j in 0..k {
                if i != j {
                    counts.entry((i, j)).or_default().push(c[i * k + j]);
                }
            }
        }
        let gains = c[opts.from * k + opts.to];
        if gains == 1 {
            n_one += 1;
            if h.node_states[root] == opts.from {
                n_single += 1;
                let t = h
                    .transitions
                    .iter()
                    .find(|t| t.from == opts.from && t.to == opts.to)
                    .expect("one gain");
                let e = origin.entry(t.node).or_insert((0, 0.0));
                e.0 += 1;
                e.1 += t.depth;
                age_sum += height - t.depth;
            }
        }
        // dwell times
        for v in 0..tree.n_nodes() {
            let Some(p) = tree.nodes[v].parent else {
                continue;
            };
            let len = problem.lengths[v];
            let start = depths[v] - len;
            let mut cur = h.node_states[p];
            let mut last = start;
            for t in h.transitions.iter().filter(|t| t.node == v) {
                dwell[cur] += t.depth - last;
                last = t.depth;
                cur = t.to;
            }
            dwell[cur] += start + len - last;
        }
    }
    let expected = expected_transitions(problem, q, prior)?;
    let counts = counts
        .into_iter()
        .map(|((i, j), v)| {
            let mean = v.iter().sum::<usize>() as f64 / ns;
            let var = v.iter().map(|&x| (x as f64 - mean).powi(2)).sum::<f64>() / ns;
            let mut hmap: BTreeMap<usize, usize> = BTreeMap::new();
            for &x in &v {
                *hmap.entry(x).or_default() += 1;
            }
            CountDistribution {
                from: problem.states[i].clone(),
                to: problem.states[j].clone(),
                mean,
                sd: var.sqrt(),
                histogram: hmap.into_iter().map(|(c, n)| (c, n as f64 / ns)).collect(),
                expected_analytic: expected[i][j],
            }
        })
        .collect();
    let mut origin_branches: Vec<OriginBranch> = origin
        .into_iter()
        .map(|(v, (n, dsum))| OriginBranch {
            node: v + 1,
            tips: tree.tips_below(v),
            fraction: n as f64 / ns,
            mean_depth: dsum / n as f64,
            mean_age: height - dsum / n as f64,
        })
        .collect();
    origin_branches.sort_by(|a, b| b.fraction.total_cmp(&a.fraction));
    Ok(SimmapSummary {
        states: problem.states.clone(),
        n_sims: opts.n_sims,
        seed: opts.seed,
        q: (0..k).map(|i| q[i * k..(i + 1) * k].to_vec()).collect(),
        root_state,
        counts,
        p_exactly_one_gain: n_one as f64 / ns,
        p_single_origin: n_single as f64 / ns,
        origin_branches,
        mean_origin_age: (n_single > 0).then(|| age_sum / n_single as f64),
        mean_dwell: dwell.into_iter().map(|d| d / ns).collect(),
    })
}

/// Analytic posterior expectation of the number of i→j changes over the whole
/// tree, `e[i][j]`, given the data and Q.
pub fn expected_transitions(
    problem: &Problem,
    q: &[f64],
    prior: &RootPrior,
) -> Result<Vec<Vec<f64>>> {
    let k = problem.k;
    let tp = problem.two_pass(q, prior);
    let tree = problem.tree;
    let mut e = vec![vec![0.0; k]; k];
    for v in 0..tree.n_nodes() {
        if tree.nodes[v].parent.is_none() {
            continue;
        }
        let t = problem.lengths[v];
        if t == 0.0 {
            continue;
        }
        let p = transition_matrix(q, k, t);
        let above = &tp.above[v * k..(v + 1) * k];
        let below = &tp.pr.partial[v * k..(v + 1) * k];
        let mut denom = 0.0;
        for a in 0..k {
            for b in 0..k {
                denom += above[a] * p[a * k + b] * below[b];
            }
        }
        if denom <= 0.0 {
            continue;
        }
        for i in 0..k {
            for j in 0..k {
                if i == j || q[i * k + j] == 0.0 {
                    continue;
                }
                // Van Loan: exp([[Q, E],[0, Q]] t), E = q_ij e_i e_j^T
                let mut big = nalgebra::DMatrix::<f64>::zeros(2 * k, 2 * k);
                for a in 0..k {
                    for b in 0..k {
                        big[(a, b)] = q[a * k + b] * t;
                        big[(k + a, k + b)] = q[a * k + b] * t;
                    }
                }
                big[(i, k + j)] = q[i * k + j] * t;
                let ex = big.exp();
                let mut num = 0.0;
                for a in 0..k {
                    for b in 0..k {
                        num += above[a] * ex[(a, k + b)] * below[b];
                    }
                }
                e[i][j] += num / denom;
            }
        }
    }
    Ok(e)
}
