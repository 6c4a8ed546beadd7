//! Mk models for a discrete character: rate matrices (ER, SYM, ARD or any rate
//! index matrix), transition probabilities, Felsenstein pruning with scaling and
//! maximum-likelihood rates.
//!
//! Rate parameterization for the optimizer: log rates, bounded to
//! `[1e-10, 1e4 * n_edges] / total_tree_length`. One-parameter models: a grid in
//! log rate then Brent's method; more parameters: the best single-rate solution,
//! then Nelder–Mead restarted until the log-likelihood stops improving, plus
//! several deterministic extra starts (a robust multi-start scheme).
use crate::tree::{NodeId, Tree};
use crate::{PhyloError, Result};
use argmin::core::{CostFunction, Error as ArgminError, Executor, State};
use argmin::solver::brent::BrentOpt;
use argmin::solver::neldermead::NelderMead;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The standard rate-matrix families.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Hash)]
pub enum ModelKind {
    /// Equal rates: one rate for every transition.
    ER,
    /// Symmetric: `q_ij = q_ji`, k(k-1)/2 rates.
    SYM,
    /// All rates different: k(k-1) rates.
    ARD,
}

impl ModelKind {
    pub fn parse(s: &str) -> Result<ModelKind> {
        match s.trim().to_ascii_uppercase().as_str() {
            "ER" => Ok(ModelKind::ER),
            "SYM" => Ok(ModelKind::SYM),
            "ARD" => Ok(ModelKind::ARD),
            o => Err(PhyloError::Model(format!(
                "unknown model {o:?} (expected ER, SYM or ARD)"
            ))),
        }
    }
    pub fn name(&self) -> &'static str {
        match self {
            ModelKind::ER => "ER",
            ModelKind::SYM => "SYM",
            ModelKind::ARD => "ARD",
        }
    }
}

/// A rate model: which free parameter each off-diagonal cell of Q takes
/// (`None` = rate fixed at 0). `index` is row-major `k*k`; the diagonal is ignored.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RateModel {
    pub name: String,
    pub k: usize,
    pub index: Vec<Option<usize>>,
    pub n_params: usize,
}

impl RateModel {
    pub fn new(kind: ModelKind, k: usize) -> RateModel {
        let mut index = vec![None; k * k];
        let mut n = 0;
        for i in 0..k {
            for j in 0..k {
                if i == j {
                    continue;
                }
                index[i * k + j] = Some(match kind {
                    ModelKind::ER => 0,
                    ModelKind::ARD => {
                        n += 1;
                        n - 1
                    }
                    ModelKind::SYM => {
                        if j > i {
                            n += 1;
                            n - 1
                        } else {
                            index[j * k + i].expect("upper set first")
                        }
                    }
                });
            }
        }
        if kind == ModelKind::ER {
            n = 1;
        }
        RateModel {
            name: kind.name().to_string(),
            k,
            index,
            n_params: n,
        }
    }

    /// A model from an index matrix; parameters must be numbered 0..n without gaps.
    pub fn custom(name: &str, k: usize, index: Vec<Option<usize>>) -> Result<RateModel> {
        if index.len() != k * k {
            return Err(PhyloError::Model("index matrix must be k*k".into()));
        }
        let n = index
            .iter()
            .enumerate()
            .filter(|(c, _)| c / k != c % k)
            .filter_map(|(_, x)| *x)
            .max()
            .map_or(0, |m| m + 1);
        for p in 0..n {
            if !index.contains(&Some(p)) {
                return Err(PhyloError::Model(format!("parameter {p} is unused")));
            }
        }
        Ok(RateModel {
            name: name.to_string(),
            k,
            index,
            n_params: n,
        })
    }

    /// Q (row-major, rows sum to zero) for the given rates.
    pub fn q_matrix(&self, rates: &[f64]) -> Vec<f64> {
        let k = self.k;
        let mut q = vec![0.0; k * k];
        for i in 0..k {
            let mut s = 0.0;
            for j in 0..k {
                if i != j
                    && let Some(p) = self.index[i * k + j]
                {
                    q[i * k + j] = rates[p];
                    s += rates[p];
                }
            }
            q[i * k + i] = -s;
        }
        q
    }
}

/// Prior on the root state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum RootPrior {
    /// 1/k each (flat root; phytools `fitMk` default).
    Equal,
    /// FitzJohn et al. (2009): weights proportional to the root's conditional likelihoods.
    FitzJohn,
    /// Given probabilities (normalized internally).
    Fixed(Vec<f64>),
}

impl RootPrior {
    pub fn describe(&self) -> String {
        match self {
            RootPrior::Equal => "equal".into(),
            RootPrior::FitzJohn => "FitzJohn".into(),
            RootPrior::Fixed(v) => format!("fixed {v:?}"),
        }
    }

    /// Root weights given the (scaled) conditional likelihoods at the root.
    pub fn weights(&self, root_partial: &[f64]) -> Vec<f64> {
        let k = root_partial.len();
        match self {
            RootPrior::Equal => vec![1.0 / k as f64; k],
            RootPrior::Fixed(v) => {
                let s: f64 = v.iter().sum();
                v.iter().map(|x| x / s).collect()
            }
            RootPrior::FitzJohn => {
                let s: f64 = root_partial.iter().sum();
                if s > 0.0 {
                    root_partial.iter().map(|x| x / s).collect()
                } else {
                    vec![1.0 / k as f64; k]
                }
            }
        }
    }
}

/// exp(Q t) for a row-major k×k rate matrix. Closed form for k = 2, Padé
/// scaling-and-squaring (nalgebra) otherwise, on a fixed-size matrix for the
/// sizes the models here have (a dynamic one spends most of its time packing
/// tiny operands for a general matrix product); tiny negative round-off is
/// clamped.
pub fn transition_matrix(q: &[f64], k: usize, t: f64) -> Vec<f64> {
    if t == 0.0 {
        let mut p = vec![0.0; k * k];
        for i in 0..k {
            p[i * k + i] = 1.0;
        }
        return p;
    }
    if k == 2 {
        let a = q[1];
        let b = q[2];
        let s = a + b;
        if s <= 0.0 {
            return vec![1.0, 0.0, 0.0, 1.0];
        }
        let e = (-s * t).exp();
        let em1 = -(-s * t).exp_m1(); // 1 - e, accurate for small s t
        return vec![(b + a * e) / s, a * em1 / s, b * em1 / s, (a + b * e) / s];
    }
    // (nalgebra's exp needs a concrete size, hence one arm per size)
    macro_rules! fixed {
        ($n:literal) => {
            clamped(
                &(nalgebra::SMatrix::<f64, $n, $n>::from_row_slice(q) * t).exp(),
                $n,
            )
        };
    }
    match k {
        3 => fixed!(3),
        4 => fixed!(4),
        5 => fixed!(5),
        6 => fixed!(6),
        8 => fixed!(8),
        _ => clamped(&(nalgebra::DMatrix::from_row_slice(k, k, q) * t).exp(), k),
    }
}

/// Row-major entries of a transition matrix, negative round-off set to 0.
fn clamped<S: nalgebra::RawStorage<f64, R, C>, R: nalgebra::Dim, C: nalgebra::Dim>(
    e: &nalgebra::Matrix<f64, R, C, S>,
    k: usize,
) -> Vec<f64> {
    (0..k * k).map(|i| e[(i / k, i % k)].max(0.0)).collect()
}

/// A tree with per-node observation vectors: the likelihood engine.
///
/// `obs[v*k + i]` multiplies the conditional likelihood of node `v` in state `i`:
/// the tip data for tips, 1 for free internal nodes, an indicator for internal
/// nodes whose state is fixed.
#[derive(Debug, Clone)]
pub struct Problem<'a> {
    pub tree: &'a Tree,
    pub k: usize,
    pub states: Vec<String>,
    pub obs: Vec<f64>,
    pub(crate) post: Vec<NodeId>,
    pub(crate) pre: Vec<NodeId>,
    pub(crate) lengths: Vec<f64>,
}

/// Output of the pruning pass.
#[derive(Debug, Clone)]
pub(crate) struct Pruned {
    /// Conditional likelihoods per node (scaled so each node's max is 1).
    pub partial: Vec<f64>,
    /// Message of each node to its parent: `sum_j P(i,j) partial(j)`, scaled.
    pub msg: Vec<f64>,
    /// Sum of all log scale factors (−∞ if the data are impossible).
    pub log_scale: f64,
}

impl<'a> Problem<'a> {
    /// Build from tip likelihood vectors (ape tip order) and optional fixed
    /// internal-node observation vectors.
    pub fn new(
        tree: &'a Tree,
        states: Vec<String>,
        tip_liks: &[Vec<f64>],
        fixed: &[(NodeId, Vec<f64>)],
    ) -> Result<Problem<'a>> {
        let k = states.len();
        if k < 2 {
            return Err(PhyloError::Model("need at least two states".into()));
        }
        if tip_liks.len() != tree.n_tips || tip_liks.iter().any(|v| v.len() != k) {
            return Err(PhyloError::Model(format!(
                "tip data must have {} rows of {k} values",
                tree.n_tips
            )));
        }
        tree.require_lengths()?;
        if tree.n_nodes() < 2 {
            return Err(PhyloError::Model("tree needs at least two tips".into()));
        }
        let n = tree.n_nodes();
        let mut obs = vec![1.0; n * k];
        for (i, v) in tip_liks.iter().enumerate() {
            obs[i * k..(i + 1) * k].copy_from_slice(v);
        }
        for (node, v) in fixed {
            if *node >= n || v.len() != k {
                return Err(PhyloError::Model(format!(
                    "bad constraint on node {}",
                    node + 1
                )));
            }
            for i in 0..k {
                obs[node * k + i] *= v[i];
            }
        }
        let lengths = (0..n)
            .map(|v| tree.length(v))
            .collect::<std::result::Result<_, _>>()?;
        let pre = tree.preorder();
        let mut post = pre.clone();
        post.reverse();
        Ok(Problem {
            tree,
            k,
            states,
            obs,
            post,
            pre,
            lengths,
        })
    }

    /// Same problem with extra node constraints (indicator of `state` at `node`).
    pub fn with_fixed(&self, fixed: &[(NodeId, usize)]) -> Problem<'a> {
        let mut p = self.clone();
        for &(v, s) in fixed {
            for i in 0..self.k {
                if i != s {
                    p.obs[v * self.k + i] = 0.0;
                }
            }
        }
        p
    }

    /// Transition matrices of every branch (the root gets the identity).
    ///
    /// For k > 2 and a symmetric Q (ER, SYM) one symmetric eigendecomposition
    /// serves every branch, `P(t) = V exp(Λt) Vᵀ`; otherwise (ARD, hidden-rates)
    /// each branch gets a Padé scaling-and-squaring exponential.
    pub fn pmats(&self, q: &[f64]) -> Vec<f64> {
        let k = self.k;
        let mut out = vec![0.0; self.tree.n_nodes() * k * k];
        let scale = q.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let symmetric = k > 2
            && (0..k).all(|i| (0..i).all(|j| (q[i * k + j] - q[j * k + i]).abs() <= 1e-14 * scale));
        if symmetric {
            let eig = nalgebra::SymmetricEigen::new(nalgebra::DMatrix::from_row_slice(k, k, q));
            let vecs = &eig.eigenvectors;
            let mut e = vec![0.0; k];
            for v in 0..self.tree.n_nodes() {
                let t = self.lengths[v];
                let o = &mut out[v * k * k..(v + 1) * k * k];
                if t == 0.0 {
                    for i in 0..k {
                        o[i * k + i] = 1.0;
                    }
                    continue;
                }
                for (m, x) in e.iter_mut().enumerate() {
                    *x = (eig.eigenvalues[m] * t).exp();
                }
                for i in 0..k {
                    for j in 0..k {
                        let mut acc = 0.0;
                        for m in 0..k {
                            acc += vecs[(i, m)] * e[m] * vecs[(j, m)];
                        }
                        o[i * k + j] = acc.max(0.0);
                    }
                }
            }
            return out;
        }
        for v in 0..self.tree.n_nodes() {
            let p = transition_matrix(q, k, self.lengths[v]);
            out[v * k * k..(v + 1) * k * k].copy_from_slice(&p);
        }
        out
    }

    pub(crate) fn prune(&self, pm: &[f64]) -> Pruned {
        let k = self.k;
        let n = self.tree.n_nodes();
        let mut partial = vec![0.0; n * k];
        let mut msg = vec![0.0; n * k];
        let mut log_scale = 0.0;
        let mut buf = vec![0.0; k];
        for &v in &self.post {
            buf.copy_from_slice(&self.obs[v * k..(v + 1) * k]);
            for &c in &self.tree.nodes[v].children {
                for i in 0..k {
                    buf[i] *= msg[c * k + i];
                }
            }
            let mx = buf.iter().cloned().fold(0.0, f64::max);
            if mx > 0.0 && mx.is_finite() {
                for x in buf.iter_mut() {
                    *x /= mx;
                }
                log_scale += mx.ln();
            } else {
                log_scale = f64::NEG_INFINITY;
            }
            partial[v * k..(v + 1) * k].copy_from_slice(&buf);
            if self.tree.nodes[v].parent.is_some() {
                let p = &pm[v * k * k..(v + 1) * k * k];
                let mut mmax: f64 = 0.0;
                for i in 0..k {
                    let mut s = 0.0;
                    for j in 0..k {
                        s += p[i * k + j] * buf[j];
                    }
                    msg[v * k + i] = s;
                    mmax = mmax.max(s);
                }
                if mmax > 0.0 {
                    for i in 0..k {
                        msg[v * k + i] /= mmax;
                    }
                    log_scale += mmax.ln();
                } else {
                    log_scale = f64::NEG_INFINITY;
                }
            }
        }
        Pruned {
            partial,
            msg,
            log_scale,
        }
    }

    pub(crate) fn root_loglik(&self, pr: &Pruned, prior: &RootPrior) -> f64 {
        let k = self.k;
        let r = self.tree.root();
        let l = &pr.partial[r * k..(r + 1) * k];
        let w = prior.weights(l);
        let s: f64 = w.iter().zip(l).map(|(a, b)| a * b).sum();
        if s > 0.0 && pr.log_scale.is_finite() {
            s.ln() + pr.log_scale
        } else {
            f64::NEG_INFINITY
        }
    }

    /// Log-likelihood for a rate matrix (flat-root convention with `RootPrior::Equal`).
    pub fn log_likelihood(&self, q: &[f64], prior: &RootPrior) -> f64 {
        let pm = self.pmats(q);
        let pr = self.prune(&pm);
        self.root_loglik(&pr, prior)
    }

    /// Rate bounds used by the optimizer.
    pub fn rate_bounds(&self) -> (f64, f64) {
        let total: f64 = self.lengths.iter().sum();
        let total = if total > 0.0 { total } else { 1.0 };
        let edges = (self.tree.n_nodes() - 1).max(1) as f64;
        (1e-10 / total, 1e4 * edges / total)
    }

    /// Maximum-likelihood fit of a rate model.
    pub fn fit(&self, model: &RateModel, prior: &RootPrior) -> Result<MkFit> {
        self.fit_with_starts(model, prior, &[])
    }

    /// Maximum-likelihood fit with extra starting points (rate vectors, one
    /// entry per parameter) besides the default multi-start scheme.
    pub fn fit_with_starts(
        &self,
        model: &RateModel,
        prior: &RootPrior,
        extra_starts: &[Vec<f64>],
    ) -> Result<MkFit> {
        if model.k != self.k {
            return Err(PhyloError::Model(format!(
                "model has {} states, data {}",
                model.k, self.k
            )));
        }
        let (lo, hi) = self.rate_bounds();
        let (llo, lhi) = (lo.ln(), hi.ln());
        let np = model.n_params;
        let evals = std::sync::atomic::AtomicUsize::new(0);
        let nll = |theta: &[f64]| -> f64 {
            evals.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            let rates: Vec<f64> = theta.iter().map(|t| t.clamp(llo, lhi).exp()).collect();
            let ll = self.log_likelihood(&model.q_matrix(&rates), prior);
            if ll.is_finite() { -ll } else { 1e300 }
        };
        let mut best_theta: Vec<f64>;
        if np == 0 {
            best_theta = vec![];
        } else {
            // 1) common-rate search: grid then Brent
            let ng = 41;
            let grid: Vec<f64> = (0..ng)
                .map(|i| llo + (lhi - llo) * i as f64 / (ng - 1) as f64)
                .collect();
            let vals: Vec<f64> = grid.iter().map(|&g| nll(&vec![g; np])).collect();
            let ib = (0..ng)
                .min_by(|&a, &b| vals[a].total_cmp(&vals[b]))
                .expect("grid");
            let a = grid[ib.saturating_sub(1)];
            let b = grid[(ib + 1).min(ng - 1)];
            let s = brent_min(|x| nll(&vec![x; np]), a, b)?;
            let s = if nll(&vec![s; np]) <= vals[ib] {
                s
            } else {
                grid[ib]
            };
            best_theta = vec![s; np];
            if np > 1 {
                let mut best = nll(&best_theta);
                let mut starts = vec![best_theta.clone()];
                let deltas: &[f64] = if np <= 3 { &[1.5, -1.5] } else { &[1.5] };
                // many parameters: two spread starts instead of one per parameter
                let n_each = if np <= 6 { np } else { 2 };
                for &d in deltas {
                    for p in 0..n_each {
                        let mut t = best_theta.clone();
                        if n_each == np {
                            t[p] += d;
                            for (q, x) in t.iter_mut().enumerate() {
                                if q != p {
                                    *x -= d / np as f64;
                                }
                            }
                        } else {
                            // alternate signs across parameters (two patterns)
                            for (q, x) in t.iter_mut().enumerate() {
                                *x += if (q + p) % 2 == 0 { d } else { -d };
                            }
                        }
                        starts.push(t);
                    }
                }
                for r in extra_starts {
                    if r.len() == np {
                        starts.push(r.iter().map(|x| x.max(lo).ln()).collect());
                    }
                }
                // the starts are independent: search from each in parallel,
                // then take the best in start order (the same pick as in turn)
                let found = starts
                    .par_iter()
                    .map(|st| nelder_mead_restarts(&nll, st, llo, lhi))
                    .collect::<Result<Vec<_>>>()?;
                for (t, v) in found {
                    if v < best {
                        best = v;
                        best_theta = t;
                    }
                }
            }
        }
        let rates: Vec<f64> = best_theta.iter().map(|t| t.clamp(llo, lhi).exp()).collect();
        Ok(self.make_fit(model, prior, rates, evals.into_inner()))
    }

    /// Package a rate vector as an [`MkFit`] (no optimization).
    pub fn make_fit(
        &self,
        model: &RateModel,
        prior: &RootPrior,
        rates: Vec<f64>,
        n_evaluations: usize,
    ) -> MkFit {
        let q = model.q_matrix(&rates);
        let ll = self.log_likelihood(&q, prior);
        let k = self.k;
        let (lo, hi) = self.rate_bounds();
        // within a factor e of a bound: the likelihood is flat there (rate 0 or unbounded)
        let at_bound = rates
            .iter()
            .any(|&r| r <= lo * std::f64::consts::E || r >= hi / std::f64::consts::E);
        MkFit {
            model: model.name.clone(),
            states: self.states.clone(),
            k,
            n_params: model.n_params,
            rates,
            q: (0..k).map(|i| q[i * k..(i + 1) * k].to_vec()).collect(),
            log_likelihood: ll,
            log_likelihood_ape: ll + (k as f64).ln(),
            aic: 2.0 * model.n_params as f64 - 2.0 * ll,
            aicc: aicc(ll, model.n_params, self.tree.n_tips),
            root_prior: prior.describe(),
            rate_at_bound: at_bound,
            n_evaluations,
        }
    }
}

/// Small-sample AIC (n = number of tips); `None` when undefined.
pub fn aicc(ll: f64, p: usize, n: usize) -> Option<f64> {
    let (p, n) = (p as f64, n as f64);
    (n - p - 1.0 > 0.0).then(|| 2.0 * p - 2.0 * ll + 2.0 * p * (p + 1.0) / (n - p - 1.0))
}

/// Result of fitting a rate model.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MkFit {
    pub model: String,
    pub states: Vec<String>,
    pub k: usize,
    pub n_params: usize,
    /// Free rates in parameter order of the model's index matrix.
    pub rates: Vec<f64>,
    /// Rate matrix Q, `q[i][j]` = rate from state i to state j.
    pub q: Vec<Vec<f64>>,
    /// Log-likelihood with the fit's root prior (flat root for `Equal`).
    pub log_likelihood: f64,
    /// ape `ace` convention: `log_likelihood + ln k`.
    pub log_likelihood_ape: f64,
    pub aic: f64,
    pub aicc: Option<f64>,
    pub root_prior: String,
    /// True if some rate sits at the optimizer's bound (ML rate 0 or unbounded).
    pub rate_at_bound: bool,
    pub n_evaluations: usize,
}

impl MkFit {
    /// Flat row-major Q.
    pub fn q_flat(&self) -> Vec<f64> {
        self.q.concat()
    }
}

struct Fn1<F: Fn(f64) -> f64>(F);
impl<F: Fn(f64) -> f64> CostFunction for Fn1<F> {
    type Param = f64;
    type Output = f64;
    fn cost(&self, p: &f64) -> std::result::Result<f64, ArgminError> {
        Ok((self.0)(*p))
    }
}

struct FnN<'f, F: Fn(&[f64]) -> f64>(&'f F);
impl<F: Fn(&[f64]) -> f64> CostFunction for FnN<'_, F> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, p: &Vec<f64>) -> std::result::Result<f64, ArgminError> {
        Ok((self.0)(p))
    }
}

fn opt_err(e: ArgminError) -> PhyloError {
    PhyloError::Optimizer(e.to_string())
}

/// Brent minimization on [a, b].
pub(crate) fn brent_min(f: impl Fn(f64) -> f64, a: f64, b: f64) -> Result<f64> {
    if (b - a).abs() < 1e-14 {
        return Ok(a);
    }
    let solver = BrentOpt::new(a, b).set_tolerance(1e-10, 1e-12);
    let res = Executor::new(Fn1(f), solver)
        .configure(|s| s.max_iters(500))
        .run()
        .map_err(opt_err)?;
    Ok(*res.state().get_best_param().unwrap_or(&a))
}

/// Nelder–Mead from `x0`, restarted from its best point until no improvement.
pub(crate) fn nelder_mead_restarts<F: Fn(&[f64]) -> f64>(
    f: &F,
    x0: &[f64],
    lo: f64,
    hi: f64,
) -> Result<(Vec<f64>, f64)> {
    let n = x0.len();
    let mut x: Vec<f64> = x0.iter().map(|v| v.clamp(lo, hi)).collect();
    let mut fx = f(&x);
    let mut step = 1.0;
    let rounds = if n <= 4 { 6 } else { 4 };
    for _round in 0..rounds {
        let mut simplex = vec![x.clone()];
        for i in 0..n {
            let mut v = x.clone();
            v[i] += if v[i] + step > hi { -step } else { step };
            simplex.push(v);
        }
        let solver = NelderMead::new(simplex)
            .with_sd_tolerance(1e-11)
            .map_err(opt_err)?;
        let res = Executor::new(FnN(f), solver)
            .configure(|s| s.max_iters(200 * n as u64 + 200))
            .run()
            .map_err(opt_err)?;
        let st = res.state();
        let (Some(bx), fb) = (st.get_best_param(), st.get_best_cost()) else {
            break;
        };
        let improved = fx - fb;
        if fb <= fx {
            x = bx.iter().map(|v| v.clamp(lo, hi)).collect();
            fx = fb;
        }
        if improved.abs() < 1e-9 {
            if step < 0.05 {
                break;
            }
            step *= 0.1;
        } else {
            step = (step * 0.5).max(0.05);
        }
    }
    Ok((x, fx))
}
