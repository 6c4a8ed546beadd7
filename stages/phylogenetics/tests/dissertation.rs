//! The whole dissertation analysis on the shipped data, checked value by value
//! against references computed independently here: R's phytools (the shipped
//! fixtures, ER only, where reference-notes.md says ape/phytools are right),
//! brute-force enumeration of every assignment of states to the 25 internal
//! nodes, and a separate Felsenstein pruning with closed-form two- and
//! three-state transition matrices (no matrix exponential, no two-pass
//! marginals), maximised by golden-section / coordinate search. The single
//! origin of the stochastic maps is checked against its exact probability
//! (pruning over the number of gains on each branch).
#![allow(clippy::needless_range_loop)]
use serde_json::Value;
use springwing_phylogenetics::compare::ModelSpec;
use springwing_phylogenetics::dissertation::{Analysis, Inputs, analyse};
use springwing_phylogenetics::hidden::HiddenRatesSpec;
use springwing_phylogenetics::mk::ModelKind;
use springwing_phylogenetics::{Tree, parse_newick};

const DATED: &str =
    include_str!("../../../data/phylogeny/misof_2014_fig1_insecta_orders_dated.nwk");
const PRIMARY: &str = include_str!("../../../data/phylogeny/tip_states.csv");
const WINGLESS: &str = include_str!("../../../data/phylogeny/tip_states_wingless.csv");
const N_SIMS: usize = 4000;

// ---------------------------------------------------------------------------
// The independent reference: tree arrays, tip likelihoods, pruning.

/// The tree as plain arrays (ids as the parser numbers them; only topology
/// and branch lengths are taken from it).
struct Arrays {
    parent: Vec<Option<usize>>,
    children: Vec<Vec<usize>>,
    length: Vec<f64>,
    n_tips: usize,
    root: usize,
    /// Children before parents' reverse: every node after all its descendants.
    post: Vec<usize>,
}

fn arrays(t: &Tree) -> Arrays {
    let n = t.nodes.len();
    let parent: Vec<Option<usize>> = t.nodes.iter().map(|x| x.parent).collect();
    let root = (0..n).find(|&v| parent[v].is_none()).expect("root");
    let mut post = Vec::new();
    let mut stack = vec![(root, false)];
    while let Some((v, done)) = stack.pop() {
        if done {
            post.push(v);
        } else {
            stack.push((v, true));
            for &c in &t.nodes[v].children {
                stack.push((c, false));
            }
        }
    }
    Arrays {
        parent,
        children: t.nodes.iter().map(|x| x.children.clone()).collect(),
        length: t.nodes.iter().map(|x| x.length.unwrap_or(0.0)).collect(),
        n_tips: t.n_tips,
        root,
        post,
    }
}

/// Tip likelihoods read straight from a tip-state CSV: `?` is every state,
/// `a|b` is a and b.
fn tip_liks(t: &Tree, csv: &str, states: &[&str]) -> Vec<Vec<f64>> {
    let mut out = vec![vec![0.0; states.len()]; t.n_tips];
    for line in csv.lines().skip(1).filter(|l| !l.trim().is_empty()) {
        let mut f = line.splitn(3, ',');
        let (tip, state) = (f.next().unwrap(), f.next().unwrap());
        let v = t.tip(tip).expect("tip of the tree");
        for (j, s) in states.iter().enumerate() {
            if state == "?" || state.split('|').any(|x| x == *s) {
                out[v][j] = 1.0;
            }
        }
    }
    assert!(
        out.iter().all(|r| r.iter().sum::<f64>() > 0.0),
        "every tip coded"
    );
    out
}

/// P(t) of an equal-rates model with k states and rate q between any two.
fn p_er(k: usize, q: f64, t: f64) -> Vec<Vec<f64>> {
    let e = (-(k as f64) * q * t).exp();
    let kf = k as f64;
    (0..k)
        .map(|i| {
            (0..k)
                .map(|j| {
                    if i == j {
                        1.0 / kf + (kf - 1.0) / kf * e
                    } else {
                        (1.0 - e) / kf
                    }
                })
                .collect()
        })
        .collect()
}

/// P(t) of the two-state model with rates a (0→1) and b (1→0).
fn p_ard2(a: f64, b: f64, t: f64) -> Vec<Vec<f64>> {
    let s = a + b;
    let e = (-s * t).exp();
    let (p0, p1) = (b / s, a / s);
    vec![
        vec![p0 + p1 * e, p1 * (1.0 - e)],
        vec![p0 * (1.0 - e), p1 + p0 * e],
    ]
}

/// Likelihood (flat root prior 1/k) with some internal nodes fixed to states.
fn likelihood(
    tr: &Arrays,
    liks: &[Vec<f64>],
    pm: &dyn Fn(f64) -> Vec<Vec<f64>>,
    fixed: &[(usize, usize)],
) -> f64 {
    let k = liks[0].len();
    let mut part: Vec<Vec<f64>> = vec![vec![1.0; k]; tr.parent.len()];
    for &v in &tr.post {
        if v < tr.n_tips {
            part[v] = liks[v].clone();
        } else {
            for &c in &tr.children[v] {
                let p = pm(tr.length[c]);
                for a in 0..k {
                    part[v][a] *= (0..k).map(|b| p[a][b] * part[c][b]).sum::<f64>();
                }
            }
        }
        for &(u, s) in fixed {
            if u == v {
                for a in 0..k {
                    if a != s {
                        part[v][a] = 0.0;
                    }
                }
            }
        }
    }
    part[tr.root].iter().sum::<f64>() / k as f64
}

/// P(node v in state s | data, fixed nodes) by conditioning: L(v = s) / L.
fn conditional(
    tr: &Arrays,
    liks: &[Vec<f64>],
    pm: &dyn Fn(f64) -> Vec<Vec<f64>>,
    fixed: &[(usize, usize)],
    v: usize,
    s: usize,
) -> f64 {
    let mut with = fixed.to_vec();
    with.push((v, s));
    likelihood(tr, liks, pm, &with) / likelihood(tr, liks, pm, fixed)
}

/// Golden-section search for the maximum of f on [lo, hi].
fn golden_max(f: &dyn Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let (mut x1, mut x2) = (hi - g * (hi - lo), lo + g * (hi - lo));
    let (mut f1, mut f2) = (f(x1), f(x2));
    for _ in 0..200 {
        if f1 < f2 {
            lo = x1;
            (x1, f1) = (x2, f2);
            x2 = lo + g * (hi - lo);
            f2 = f(x2);
        } else {
            hi = x2;
            (x2, f2) = (x1, f1);
            x1 = hi - g * (hi - lo);
            f1 = f(x1);
        }
    }
    0.5 * (lo + hi)
}

/// The crate's rate bounds (a convention, not a computation): 1e-10 and
/// 1e4 × edges over the total branch length.
fn log_bounds(tr: &Arrays) -> (f64, f64) {
    let total: f64 = tr.length.iter().sum();
    let edges = (tr.parent.len() - 1) as f64;
    ((1e-10 / total).ln(), (1e4 * edges / total).ln())
}

/// ML rate of the k-state ER model with `fixed` nodes: (rate, log L).
fn fit_er(tr: &Arrays, liks: &[Vec<f64>], fixed: &[(usize, usize)]) -> (f64, f64) {
    let k = liks[0].len();
    let ll = |lq: f64| likelihood(tr, liks, &|t| p_er(k, lq.exp(), t), fixed).ln();
    let (lo, hi) = log_bounds(tr);
    // a coarse scan picks the basin, golden section refines it
    let grid: Vec<f64> = (0..=400)
        .map(|i| lo + (hi - lo) * i as f64 / 400.0)
        .collect();
    let i = (0..grid.len())
        .max_by(|&a, &b| ll(grid[a]).total_cmp(&ll(grid[b])))
        .unwrap();
    let lq = golden_max(&ll, grid[i.saturating_sub(1)], grid[(i + 1).min(400)]);
    (lq.exp(), ll(lq))
}

/// ML rates (a, b) of the two-state ARD model: coordinate-wise golden
/// sections from the best point of a coarse grid, until nothing moves.
fn fit_ard(tr: &Arrays, liks: &[Vec<f64>]) -> ((f64, f64), f64) {
    let ll = |la: f64, lb: f64| likelihood(tr, liks, &|t| p_ard2(la.exp(), lb.exp(), t), &[]).ln();
    let (lo, hi) = log_bounds(tr);
    let n = 60;
    let at = |i: usize| lo + (hi - lo) * i as f64 / n as f64;
    let (mut la, mut lb) = (at(0), at(0));
    for i in 0..=n {
        for j in 0..=n {
            if ll(at(i), at(j)) > ll(la, lb) {
                (la, lb) = (at(i), at(j));
            }
        }
    }
    let step = (hi - lo) / n as f64;
    for _ in 0..100 {
        let (pa, pb) = (la, lb);
        la = golden_max(&|x| ll(x, lb), (la - step).max(lo), (la + step).min(hi));
        lb = golden_max(&|x| ll(la, x), (lb - step).max(lo), (lb + step).min(hi));
        if (la - pa).abs() < 1e-12 && (lb - pb).abs() < 1e-12 {
            break;
        }
    }
    ((la.exp(), lb.exp()), ll(la, lb))
}

/// Brute force over all 2^25 assignments of two states to the internal nodes
/// at rate q (ER): (L, Σ over assignments with `v` in `s`, Σ with every node
/// of `path` in `s`), each with the flat root prior.
fn enumerate(
    tr: &Arrays,
    liks: &[Vec<f64>],
    q: f64,
    v: usize,
    path: &[usize],
    s: usize,
) -> [f64; 3] {
    let internal: Vec<usize> = (tr.n_tips..tr.parent.len()).collect();
    let bit = |u: usize| internal.iter().position(|&x| x == u).unwrap();
    // edges between internal nodes, and each internal node's tip factor
    let mut edges = Vec::new();
    let mut tip_factor = vec![[1.0f64; 2]; internal.len()];
    for u in 0..tr.parent.len() {
        let Some(p) = tr.parent[u] else { continue };
        let pm = p_er(2, q, tr.length[u]);
        if u < tr.n_tips {
            for a in 0..2 {
                tip_factor[bit(p)][a] *= pm[a][0] * liks[u][0] + pm[a][1] * liks[u][1];
            }
        } else {
            edges.push((bit(p), bit(u), pm));
        }
    }
    let vb = bit(v);
    let path_mask: u32 = path.iter().map(|&u| 1u32 << bit(u)).sum();
    let want = if s == 1 { path_mask } else { 0 };
    let mut sums = [0.0; 3];
    for mask in 0u32..(1 << internal.len()) {
        let st = |b: usize| ((mask >> b) & 1) as usize;
        let mut w = 0.5;
        for (b, f) in tip_factor.iter().enumerate() {
            w *= f[st(b)];
        }
        for (pb, cb, pm) in &edges {
            w *= pm[st(*pb)][st(*cb)];
        }
        sums[0] += w;
        if st(vb) == s {
            sums[1] += w;
        }
        if mask & path_mask == want {
            sums[2] += w;
        }
    }
    sums
}

/// exp(A) of a small dense matrix: scaling and squaring of a Taylor series.
fn expm(a: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let n = a.len();
    let norm = a
        .iter()
        .map(|r| r.iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let squarings = (norm / 0.25).log2().ceil().max(0.0) as i32;
    let scale = 0.5f64.powi(squarings);
    let mul = |x: &[Vec<f64>], y: &[Vec<f64>]| -> Vec<Vec<f64>> {
        (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| (0..n).map(|k| x[i][k] * y[k][j]).sum())
                    .collect()
            })
            .collect()
    };
    let s: Vec<Vec<f64>> = a
        .iter()
        .map(|r| r.iter().map(|x| x * scale).collect())
        .collect();
    let mut out: Vec<Vec<f64>> = (0..n)
        .map(|i| (0..n).map(|j| f64::from(i == j)).collect())
        .collect();
    let mut term = out.clone();
    for m in 1..30 {
        term = mul(&term, &s)
            .into_iter()
            .map(|r| r.into_iter().map(|x| x / m as f64).collect())
            .collect();
        for i in 0..n {
            for j in 0..n {
                out[i][j] += term[i][j];
            }
        }
    }
    for _ in 0..squarings {
        out = mul(&out, &out);
    }
    out
}

/// Exact (P(root sync and exactly one sync→async change), P(exactly one such
/// change)) for the two-state model with rates a (sync→async) and b: pruning
/// over (state, number of gains capped at 2), the branch transition of each
/// (state, count) pair from the exponential of the augmented generator.
fn exact_single_origin(tr: &Arrays, liks: &[Vec<f64>], a: f64, b: f64) -> (f64, f64) {
    const G: usize = 3; // gains 0, 1, ≥ 2
    let idx = |s: usize, g: usize| s * G + g;
    let mut generator = vec![vec![0.0; 2 * G]; 2 * G];
    for g in 0..G {
        generator[idx(0, g)][idx(1, (g + 1).min(G - 1))] += a;
        generator[idx(0, g)][idx(0, g)] -= a;
        generator[idx(1, g)][idx(0, g)] += b;
        generator[idx(1, g)][idx(1, g)] -= b;
    }
    let mut part = vec![vec![[0.0f64; G]; 2]; tr.parent.len()];
    for &v in &tr.post {
        if v < tr.n_tips {
            for s in 0..2 {
                part[v][s][0] = liks[v][s];
            }
            continue;
        }
        let mut acc = [[1.0, 0.0, 0.0]; 2];
        for &c in &tr.children[v] {
            let t = tr.length[c];
            let m = expm(
                &generator
                    .iter()
                    .map(|r| r.iter().map(|x| x * t).collect())
                    .collect::<Vec<_>>(),
            );
            for s in 0..2 {
                // message: gains on the branch above c and below it
                let mut msg = [0.0; G];
                for e in 0..2 {
                    for g1 in 0..G {
                        for g2 in 0..G {
                            msg[(g1 + g2).min(G - 1)] += m[idx(s, 0)][idx(e, g1)] * part[c][e][g2];
                        }
                    }
                }
                let mut next = [0.0; G];
                for g1 in 0..G {
                    for g2 in 0..G {
                        next[(g1 + g2).min(G - 1)] += acc[s][g1] * msg[g2];
                    }
                }
                acc[s] = next;
            }
        }
        part[v] = acc.to_vec();
    }
    let r = &part[tr.root];
    let total: f64 = r.iter().flat_map(|x| x.iter()).sum();
    (r[0][1] / total, (r[0][1] + r[1][1]) / total)
}

// ---------------------------------------------------------------------------
// The analysis and its checks.

fn run_analysis() -> Analysis {
    let codings = vec![
        ("primary".to_string(), PRIMARY),
        (
            "mixed_ambiguous".to_string(),
            include_str!("../../../data/phylogeny/tip_states_mixed_ambiguous.csv"),
        ),
        ("wingless".to_string(), WINGLESS),
        (
            "wingless_mixed_ambiguous".to_string(),
            include_str!("../../../data/phylogeny/tip_states_wingless_mixed_ambiguous.csv"),
        ),
    ];
    let mut inp = Inputs::new(DATED, codings);
    inp.n_sims = N_SIMS;
    // the 13-parameter hidden-rates fits of the standard set are slow; one
    // hidden-rates model keeps the comparison's shape
    inp.models = vec![
        ModelSpec::Mk(ModelKind::ER),
        ModelSpec::Mk(ModelKind::ARD),
        ModelSpec::Hidden(HiddenRatesSpec {
            n_classes: 2,
            within: ModelKind::ER,
            switching: ModelKind::ER,
        }),
    ];
    analyse(&inp).expect("analysis")
}

fn close(what: &str, ours: f64, reference: f64, tol: f64) {
    eprintln!("{what}: {ours} (reference {reference})");
    assert!(
        (ours - reference).abs() <= tol,
        "{what}: {ours} vs reference {reference} (tolerance {tol})"
    );
}

/// The R fixture for the primary coding (phytools fitMk + rerootingMethod).
fn check_against_phytools(a: &Analysis, origin_tips: &[String]) {
    let f: Value =
        serde_json::from_str(include_str!("../fixtures/r_fixtures.json")).expect("fixtures");
    let case = f["cases"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == "misof2014_tip_states")
        .expect("primary-coding fixture");
    let rt = parse_newick(case["newick"].as_str().unwrap()).unwrap();
    let er = case["models"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["model"] == "ER")
        .unwrap();
    close(
        "log L (ER) vs phytools fitMk",
        a.main_fit.log_likelihood,
        er["fitmk_loglik"].as_f64().unwrap(),
        1e-6,
    );
    // the origin in the fixture tree's own (ape) numbering
    let origin = rt.mrca(origin_tips).unwrap();
    let col = case["states"]
        .as_array()
        .unwrap()
        .iter()
        .position(|s| s == "async")
        .unwrap();
    let row = &er["rerooting_marginals"][origin - rt.n_tips];
    close(
        "P(async) at the origin vs phytools rerootingMethod",
        a.headline.origin_p_async,
        row[col].as_f64().unwrap(),
        1e-6,
    );
}

/// Internal nodes from `origin` down to the parent of `tip`.
fn path_down(tr: &Arrays, origin: usize, tip: usize) -> Vec<usize> {
    let mut up = Vec::new();
    let mut v = tr.parent[tip];
    while let Some(u) = v {
        up.push(u);
        if u == origin {
            break;
        }
        v = tr.parent[u];
    }
    assert_eq!(
        up.last(),
        Some(&origin),
        "origin is an ancestor of the target"
    );
    up.reverse();
    up
}

fn depth(tr: &Arrays, mut v: usize) -> f64 {
    let mut d = 0.0;
    while let Some(p) = tr.parent[v] {
        d += tr.length[v];
        v = p;
    }
    d
}

#[test]
fn dissertation_analysis_matches_independent_references() {
    let a = run_analysis();
    let tree = parse_newick(DATED).unwrap();
    let tr = arrays(&tree);
    let (sync, async_) = (0, 1);
    assert_eq!(a.states, ["sync", "async"]);
    let liks = tip_liks(&tree, PRIMARY, &["sync", "async"]);
    let origin = a.origin_node - 1;
    assert_eq!(
        a.origin_tips.len(),
        12,
        "Thysanoptera + Hemiptera + Psocodea + Holometabola"
    );
    check_against_phytools(&a, &a.origin_tips);

    // ER fit and marginal at the origin: own ML rate, then brute force
    let (q, ll) = fit_er(&tr, &liks, &[]);
    close("ER rate", a.main_fit.rates[0], q, 1e-5 * q);
    close("ER log L", a.main_fit.log_likelihood, ll, 1e-8);
    let target = tree.tip("Lepidoptera").unwrap();
    let path = path_down(&tr, origin, target);
    // marginals at the crate's rate (its agreement with ours is checked above)
    let qc = a.main_fit.rates[0];
    let [total, origin_sync, path_sync] = enumerate(&tr, &liks, qc, origin, &path, sync);
    close(
        "pruning vs enumeration (L)",
        likelihood(&tr, &liks, &|t| p_er(2, qc, t), &[]) / total,
        1.0,
        1e-9, // 2^25 terms summed in order: rounding of ~1e-10
    );
    close(
        "P(async) at the origin (enumeration)",
        a.headline.origin_p_async,
        1.0 - origin_sync / total,
        1e-9,
    );
    close(
        "P(whole path synchronous) at the ML rate (enumeration)",
        a.headline.lepidoptera_sync_joint_fixed_rates,
        path_sync / total,
        1e-9,
    );
    let height = (0..tr.n_tips).map(|v| depth(&tr, v)).fold(0.0, f64::max);
    close(
        "age of the origin (Myr)",
        a.headline.origin_age,
        height - depth(&tr, origin),
        1e-9,
    );

    // §D.1.1: constrain each node in turn (cumulatively), refit, record P(sync) at the next
    assert_eq!(a.lineage.steps.len(), path.len());
    let mut product = 1.0;
    for (i, &v) in path.iter().enumerate() {
        let fixed: Vec<(usize, usize)> = path[..i].iter().map(|&u| (u, sync)).collect();
        let (qi, _) = fit_er(&tr, &liks, &fixed);
        let p = conditional(&tr, &liks, &|t| p_er(2, qi, t), &fixed, v, sync);
        assert_eq!(a.lineage.steps[i].node, v + 1);
        close(
            &format!("lineage step {i} (node {})", v + 1),
            a.lineage.steps[i].probability,
            p,
            1e-6,
        );
        product *= p;
    }
    close(
        "Lepidoptera synchronous-ancestry product",
        a.headline.lepidoptera_sync_product,
        product,
        1e-6,
    );

    // ARD (the text's best-fit model) on the primary coding
    let ((ra, rb), ll_ard) = fit_ard(&tr, &liks);
    let ard = a
        .sensitivity
        .iter()
        .find(|s| s.coding == "primary" && s.model == "ARD")
        .expect("ARD row");
    close("ARD log L", ard.log_likelihood, ll_ard, 1e-6);
    let p_ard = conditional(&tr, &liks, &|t| p_ard2(ra, rb, t), &[], origin, async_);
    close(
        "ARD P(async) at the origin",
        ard.origin_p_async,
        p_ard,
        1e-5,
    );

    // three-state ER on the wingless coding
    let liks3 = tip_liks(&tree, WINGLESS, &["sync", "async", "wingless"]);
    let (q3, ll3) = fit_er(&tr, &liks3, &[]);
    let er3 = a
        .sensitivity
        .iter()
        .find(|s| s.coding == "wingless" && s.model == "ER")
        .expect("wingless ER row");
    assert_eq!(er3.states, ["sync", "async", "wingless"]);
    close("three-state ER log L", er3.log_likelihood, ll3, 1e-8);
    for s in 0..3 {
        let p = conditional(&tr, &liks3, &|t| p_er(3, q3, t), &[], origin, s);
        close(
            &format!("three-state P({}) at the origin", er3.states[s]),
            er3.origin_probs[s],
            p,
            1e-6,
        );
    }

    // stochastic maps: Monte Carlo against the exact probabilities
    let (single, one_gain) = exact_single_origin(&tr, &liks, q, q);
    for (what, mc, exact) in [
        ("single origin", a.headline.p_single_origin, single),
        ("exactly one gain", a.headline.p_exactly_one_gain, one_gain),
    ] {
        let se = (exact * (1.0 - exact) / N_SIMS as f64).sqrt();
        close(
            &format!("stochastic maps: {what} ({N_SIMS} maps, 4 SE)"),
            mc,
            exact,
            4.0 * se,
        );
    }
    assert_eq!(a.comparison.len(), 4 * 3);
    assert_eq!(a.sensitivity.len(), 2 * 2 + 2 * 3);
}

#[test]
fn exact_single_origin_has_the_closed_form_of_a_cherry() {
    // Two synchronous tips on branches of length t from the root, equal rates q.
    // From sync, ending sync after exactly one gain needs a gain then a loss:
    // q² t²/2 e^{−qt}; no gain at all: e^{−qt}. From async, ending sync with no
    // gain is one loss: q t e^{−qt}; with one gain, loss–gain–loss: q³ t³/6 e^{−qt}.
    let (q, t): (f64, f64) = (0.3, 1.7);
    let tree = parse_newick(&format!("(a:{t},b:{t});")).unwrap();
    let tr = arrays(&tree);
    let liks = vec![vec![1.0, 0.0], vec![1.0, 0.0]];
    let e = (-q * t).exp();
    let (none_s, one_s) = (e, q * q * t * t / 2.0 * e);
    let (none_a, one_a) = (q * t * e, q.powi(3) * t.powi(3) / 6.0 * e);
    let p00 = 0.5 + 0.5 * (-2.0 * q * t).exp();
    let p10 = 0.5 - 0.5 * (-2.0 * q * t).exp();
    let total = p00 * p00 + p10 * p10;
    let single = 2.0 * one_s * none_s / total;
    let one_gain = single + 2.0 * one_a * none_a / total;
    let (s, o) = exact_single_origin(&tr, &liks, q, q);
    assert!((s - single).abs() < 1e-12, "{s} vs {single}");
    assert!((o - one_gain).abs() < 1e-12, "{o} vs {one_gain}");
    // and the pruning reference gives the same likelihood as the closed form
    let l = likelihood(&tr, &liks, &|x| p_er(2, q, x), &[]);
    assert!((l - total / 2.0).abs() < 1e-15);
}
